"""``monkeybar export``: a fixed-rate plan in the source robot's coordinates, CSV and JSON."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from synthetic_trajectory import make_trajectory

from monkeybar_pin import cli
from monkeybar_pin.robot.rerooting import RootSwap, rooted_at
from monkeybar_pin.tracking.tvlqr import TVLQRController, wrap_angle

RATE = 500.0


@pytest.fixture(scope="module")
def traj():
    return make_trajectory()


@pytest.fixture(scope="module")
def exported(traj, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("export")
    plan = folder / "trajectory.npz"
    traj.save(plan)
    paths = folder / "plan.csv", folder / "plan.json"
    for out in paths:
        assert cli.main(["export", str(plan), "--rate", str(RATE), "--out", str(out)]) == 0
    return paths


def _read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_header_names_joints_and_units(exported) -> None:
    header, rows = _read_csv(exported[0])
    assert header[:5] == ["time [s]", "phase", "grip_hand", "grip_bar", "target_bar"]
    assert "q_grip [rad]" in header and "v_shoulder_joint [rad/s]" in header
    assert "tau_shoulder_joint [N m]" in header
    assert "K_shoulder_joint_q_grip [N m/rad]" in header
    assert "K_shoulder_joint_v_shoulder_joint [N m s/rad]" in header
    assert all(len(r) == len(header) for r in rows)


def test_fixed_rate_and_grip_hands(traj, exported) -> None:
    _, rows = _read_csv(exported[0])
    t = np.array([float(r[0]) for r in rows])
    np.testing.assert_allclose(np.diff(t), 1.0 / RATE, rtol=0, atol=1e-12)
    assert t[0] == traj.time[0] and t[-1] <= traj.time[-1] < t[-1] + 1.0 / RATE
    catch = traj.time[traj.phase_slice(1).start]
    for r, ti in zip(rows, t, strict=True):
        p = int(r[1])
        assert p == (0 if ti < catch else 1)
        assert r[2] == traj.grip_hand[p]
        assert [int(r[3]), int(r[4])] == traj.phase_bars[p].tolist()


def test_sampling_the_plan_reproduces_the_export(traj, exported) -> None:
    """traj.sample at every exported time, mapped to the source rooting, to 1e-9."""
    header, rows = _read_csv(exported[0])
    data = np.array([[float(x) for x in r[5:]] for r in rows])
    source = traj.robot()
    back = RootSwap.of(source).inverse()
    nq, nu = source.nq, source.nu
    for r, row in zip(rows, data, strict=True):
        q, v, tau, p = traj.sample(float(r[0]))
        if rooted_at(source, traj.grip_hand[p]) is not source:
            q, v = back.apply(q, v)
            tau = -tau  # the re-rooted shoulder turns the other way (docs/conventions.md)
        np.testing.assert_allclose(row[:nq], q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(row[nq:2 * nq], v, rtol=0, atol=1e-9)
        np.testing.assert_allclose(row[2 * nq:2 * nq + nu], tau, rtol=0, atol=1e-9)


def test_positions_are_the_source_world_angles(traj, exported) -> None:
    """At the knots the export equals ``q_world`` (the source angles), in both phases."""
    _, rows = _read_csv(exported[0])
    t = np.array([float(r[0]) for r in rows])
    q = np.array([[float(x) for x in r[5:7]] for r in rows])
    v = np.array([[float(x) for x in r[7:9]] for r in rows])
    checked = 0
    for k, tk in enumerate(traj.time):
        i = int(np.argmin(np.abs(t - tk)))
        if abs(t[i] - tk) < 1e-12 and (k + 1 == len(traj.time) or traj.time[k + 1] != tk):
            np.testing.assert_allclose(wrap_angle(q[i] - traj.q_world[k, 2:]), 0, atol=1e-9)
            checked += 1
    assert checked >= 15
    # velocities are the rates of the exported angles (within each phase)
    phase = np.array([int(r[1]) for r in rows])
    inner = np.flatnonzero(phase[2:] == phase[:-2])[5:-5] + 1
    fd = (q[inner + 1] - q[inner - 1]) * RATE / 2
    np.testing.assert_allclose(fd, v[inner], atol=2e-3 * max(1.0, np.abs(v).max()))


def test_gains_reproduce_tvlqr_in_source_coordinates(traj, exported) -> None:
    """tau - K dx equals the TVLQR torque of the phase's own model at the same state."""
    _, rows = _read_csv(exported[0])
    source = traj.robot()
    ctl = TVLQRController.from_trajectory(traj, model=source)
    forward = RootSwap.of(source)
    rng = np.random.default_rng(3)
    for i in rng.choice(len(rows), 12, replace=False):
        r = rows[i]
        t, p = float(r[0]), int(r[1])
        vals = np.array([float(x) for x in r[5:]])
        tau, K = vals[4:5], vals[5:].reshape(1, 4)
        dx = rng.normal(0, 0.01, 4)
        s = t - traj.time[traj.phase_slice(p).start]
        x_ref, _ = ctl.phases[p](s)
        if p == 0:
            u = ctl.control(p, s, x_ref + dx)
        else:
            dxp = np.r_[forward.E @ dx[:2], forward.E @ dx[2:]]
            u = -ctl.control(p, s, x_ref + dxp)
        np.testing.assert_allclose(tau - K @ dx, u, rtol=1e-6, atol=1e-6)


def test_json_matches_csv_and_names_conventions(exported) -> None:
    header, rows = _read_csv(exported[0])
    doc = json.loads(exported[1].read_text())
    assert doc["format"] == "monkeybar_pin.export" and doc["rate"] == RATE
    assert doc["joints"] == ["grip", "shoulder_joint"] and doc["actuated"] == ["shoulder_joint"]
    assert "source URDF" in doc["conventions"] and "grip_hand" in doc["conventions"]
    assert len(doc["time"]) == len(rows)
    i = len(rows) - 3
    assert doc["q"][i] == [float(x) for x in rows[i][5:7]]
    assert doc["tau"][i] == [float(rows[i][9])]
    assert np.array(doc["gains"]).shape == (len(rows), 1, 4)
    assert doc["grip_hand"][i] == rows[i][2]


@pytest.mark.parametrize("extra, word", [(["--rate", "0"], "--rate"),
                                         (["--rate", "nan"], "--rate"),
                                         (["--out", "plan.txt"], "--out")])
def test_bad_input_exit_2_one_line(traj, tmp_path: Path, capsys, extra, word) -> None:
    plan = tmp_path / "trajectory.npz"
    traj.save(plan)
    args = ["export", str(plan), "--out", str(tmp_path / "plan.csv"), *extra]
    assert cli.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0]
    assert not (tmp_path / "plan.csv").exists()


def test_no_gains(traj, tmp_path: Path) -> None:
    plan = tmp_path / "trajectory.npz"
    traj.save(plan)
    out = tmp_path / "plan.csv"
    assert cli.main(["export", str(plan), "--rate", "100", "--no-gains", "--out", str(out)]) == 0
    header, rows = _read_csv(out)
    assert not any(h.startswith("K_") for h in header) and len(rows) == 181
