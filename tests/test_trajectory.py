"""Tests of monkeybar_pin.ocp.result.trajectory: validation, interpolants, file round trips."""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest
from synthetic_trajectory import (
    ALPHA,
    BETA,
    DAMAGE_REASONS,
    DURATIONS,
    SPACING,
    damaged_files,
    make_trajectory,
)

from monkeybar_pin._files import package_versions
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import FORMAT_VERSION, Trajectory


def _cubic(t, T, q0, q1):
    s = t / T
    return np.asarray(q0) + (np.asarray(q1) - np.asarray(q0)) * (3 * s**2 - 2 * s**3)


def test_shapes_phases_and_duration() -> None:
    """Phase slices are contiguous, share the catch time, and duration sums the phases."""
    tr = make_trajectory()
    assert tr.n_phases == 2
    s0, s1 = tr.phase_slice(0), tr.phase_slice(1)
    assert (s0.start, s0.stop, s1.start, s1.stop) == (0, 11, 11, 22)
    assert tr.time[s0.stop - 1] == tr.time[s1.start]
    assert not np.allclose(tr.q[s0.stop - 1], tr.q[s1.start])
    assert tr.duration == pytest.approx(sum(DURATIONS))
    with pytest.raises(InvalidParameter, match="out of range"):
        tr.phase_slice(2)


@pytest.mark.parametrize("scheme", ["hermite_simpson", "lobatto5"])
def test_sampling_reproduces_cubic_exactly(scheme: str) -> None:
    """Sampling returns the cubic q(t), its derivative and the quadratic torque exactly:
    Hermite-Simpson's cubic from the knots, Lobatto's quintic from the knots and the
    interior node states."""
    tr = make_trajectory(scheme)
    assert tr.stages.shape == (22, 3 if scheme == "lobatto5" else 0, 6)
    for t in np.linspace(0.0, DURATIONS[0] - 1e-9, 37):
        q, v, tau, p = tr.sample(t)
        assert p == 0
        np.testing.assert_allclose(q, _cubic(t, DURATIONS[0], (0, 0), (ALPHA, BETA)), atol=1e-12)
        np.testing.assert_allclose(tau, [3.0 - 4.0 * t + 2.5 * t**2], atol=1e-12)
        s = t / DURATIONS[0]
        np.testing.assert_allclose(v, np.array([ALPHA, BETA]) * (6 * s - 6 * s**2) / DURATIONS[0],
                                   atol=1e-12)


def test_stage_validation() -> None:
    """Interior node states must match the scheme, be finite inside a phase and NaN
    at each phase's last knot."""
    tr = make_trajectory("lobatto5")
    with pytest.raises(InvalidParameter, match="stages has shape"):
        dataclasses.replace(tr, stages=tr.stages[:, :2])
    bad = tr.stages.copy()
    bad[3, 1, 0] = np.nan
    with pytest.raises(InvalidParameter, match="stages must be finite"):
        dataclasses.replace(tr, stages=bad)
    assert make_trajectory("hermite_simpson").stages.shape == (22, 0, 6)


def test_reads_version_1_files(tmp_path) -> None:
    """A file of format version 1 (no interior node states) still loads."""
    tr = make_trajectory()
    payload = tr._payload()
    del payload["stages"]
    payload["format_version"] = np.array(1)
    np.savez(tmp_path / "old.npz", **payload)
    _assert_same(tr, Trajectory.load(tmp_path / "old.npz"))


def test_reads_version_2_files_with_the_old_frame_names(tmp_path) -> None:
    """A version 2 file (no roles, no robot options) loads with the roles hand1, hand2,
    shoulder and rebuilds its robot from the URDF alone."""
    tr = make_trajectory()
    payload = tr._payload()
    del payload["roles"], payload["robot_options"]
    payload["format_version"] = np.array(2)
    np.savez(tmp_path / "old.npz", **payload)
    old = Trajectory.load(tmp_path / "old.npz")
    assert old.roles == {"grip_hand": "hand1", "free_hand": "hand2", "shoulder": "shoulder"}
    assert old.robot_options == {} and old.robot().grip_frame == "hand1"
    assert old.free_hands == ("hand2", "hand1")


def test_roles_name_recorded_frames() -> None:
    """Roles must cover grip hand, free hand and shoulder, each a recorded frame."""
    tr = make_trajectory()
    with pytest.raises(InvalidParameter, match="roles must name"):
        dataclasses.replace(tr, roles={"grip_hand": "hand1"})
    with pytest.raises(InvalidParameter, match="lacks"):
        dataclasses.replace(tr, roles={**tr.roles, "shoulder": "elbow"})


def test_sample_at_catch_uses_later_phase_and_knots_are_hit() -> None:
    """At the catch time sample() gives phase 1's first knot; at every knot, the knot values."""
    tr = make_trajectory()
    q, v, tau, p = tr.sample(DURATIONS[0])
    assert p == 1
    np.testing.assert_array_equal(q, tr.q[11])
    for k in range(len(tr.time)):
        if k == 10:  # phase 0's last knot is shadowed by the catch
            continue
        q, v, tau, _ = tr.sample(tr.time[k])
        np.testing.assert_allclose(q, tr.q[k], atol=1e-13)
        np.testing.assert_allclose(tau, tr.tau[k], atol=1e-13)


def test_trapezoidal_interpolant() -> None:
    """Trapezoidal: q quadratic with q' = linear v, torque linear between knots."""
    tr = make_trajectory("trapezoidal")
    assert np.isnan(tr.tau_mid).all()
    k, h = 3, tr.time[4] - tr.time[3]
    t = tr.time[k] + 0.3 * h
    q, v, tau, _ = tr.sample(t)
    d = 0.3 * h
    np.testing.assert_allclose(q, tr.q[k] + tr.v[k] * d + (tr.v[k + 1] - tr.v[k]) * d**2 / (2 * h))
    np.testing.assert_allclose(v, 0.7 * tr.v[k] + 0.3 * tr.v[k + 1])
    np.testing.assert_allclose(tau, 0.7 * tr.tau[k] + 0.3 * tr.tau[k + 1])


def test_sample_outside_raises() -> None:
    """Times outside [0, duration] raise InvalidParameter."""
    tr = make_trajectory()
    for t in (-1e-6, tr.duration + 1e-6):
        with pytest.raises(InvalidParameter, match="outside"):
            tr.sample(t)
        with pytest.raises(InvalidParameter, match="outside"):
            tr.sample_world(t)


def test_sample_world_interpolates_and_keeps_grip_on_bar() -> None:
    """sample_world hits q_world at knots; mid-interval the grip hand stays within 5 mm."""
    tr = make_trajectory()
    np.testing.assert_array_equal(tr.sample_world(tr.time[5]), tr.q_world[5])
    qw = tr.sample_world(DURATIONS[0] + 0.5 * (tr.time[12] - tr.time[11]))
    th1, th2 = qw[2], qw[3]
    hand2 = qw[:2] + [np.sin(th1), -np.cos(th1)] + [np.sin(th1 + th2), -np.cos(th1 + th2)]
    assert np.linalg.norm(hand2 - [SPACING, 0.0]) < 5e-3


@pytest.mark.parametrize(
    ("change", "match"),
    [({"q": np.zeros((5, 2))}, "q has shape"),
     ({"scheme": "euler"}, "scheme"),
     ({"phase": np.r_[np.zeros(11), np.full(11, 2)]}, "contiguous"),
     ({"grip_hand": ("hand1",)}, "grip_hand"),
     ({"phase_bars": np.array([[0, 1], [1, 7]])}, "not in bars"),
     ({"frames": {"hand1": np.zeros((22, 3))}}, "lacks"),
     ({"stats": {"f": object()}}, "JSON"),
     ({"tau_mid": np.zeros((22, 1))}, "NaN")],
)
def test_validation_errors(change, match) -> None:
    """Inconsistent fields raise InvalidParameter with a message naming the problem."""
    with pytest.raises(InvalidParameter, match=match):
        dataclasses.replace(make_trajectory(), **change)


def test_catch_time_mismatch_raises() -> None:
    """Phase p+1 must start at the time phase p ends."""
    tr = make_trajectory()
    time = tr.time.copy()
    time[11:] += 0.1
    with pytest.raises(InvalidParameter, match="catch time"):
        dataclasses.replace(tr, time=time)


def _assert_same(a: Trajectory, b: Trajectory) -> None:
    for f in dataclasses.fields(Trajectory):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype
            np.testing.assert_array_equal(x, y)
        elif f.name == "frames":
            assert x.keys() == y.keys()
            for k in x:
                np.testing.assert_array_equal(x[k], y[k])
        else:
            assert x == y, f.name


@pytest.mark.parametrize("scheme", ["hermite_simpson", "trapezoidal", "lobatto5"])
def test_npz_round_trip_is_exact(tmp_path, scheme) -> None:
    """save() then load() returns identical arrays, strings and dicts."""
    tr = make_trajectory(scheme)
    path = tr.save(tmp_path / "plan.npz")
    back = Trajectory.load(path)
    _assert_same(tr, back)
    with np.load(path) as z:
        assert int(z["format_version"]) == FORMAT_VERSION
        assert str(z["format"]) == "monkeybar_pin.trajectory"


def test_load_rejects_foreign_npz(tmp_path) -> None:
    """A .npz that is not a trajectory raises InvalidParameter."""
    np.savez(tmp_path / "x.npz", a=np.zeros(3))
    with pytest.raises(InvalidParameter, match="not a"):
        Trajectory.load(tmp_path / "x.npz")


def test_versions_filled() -> None:
    """package_versions names the four packages and the trajectory carries them."""
    v = package_versions()
    assert set(v) == {"monkeybar_pin", "pinocchio", "casadi", "numpy"}
    assert make_trajectory().versions == v
    assert v["numpy"] == np.__version__


def test_csv_columns_and_values(tmp_path) -> None:
    """to_csv writes a header with units and one row per knot with exact values."""
    tr = make_trajectory()
    path = tr.to_csv(tmp_path / "plan.csv")
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["time [s]", "phase", "grip_hand", "q_grip [rad]", "q_shoulder_joint [rad]",
                       "v_grip [rad/s]", "v_shoulder_joint [rad/s]", "tau_shoulder_joint [N m]"]
    assert len(rows) == 1 + len(tr.time)
    assert rows[15][1:3] == ["1", "hand2"]
    data = np.array([r[3:] for r in rows[1:]], float)
    # source angles in both phases (q_world), phase-local ones mapped back in phase 1
    np.testing.assert_allclose(data[:, :2], tr.q_world[:, 2:], rtol=0, atol=1e-12)
    s0, s1 = tr.phase_slice(0), tr.phase_slice(1)
    np.testing.assert_array_equal(data[s0, :2], tr.q[s0])
    np.testing.assert_array_equal(data[s0, 2:], np.c_[tr.v[s0], tr.tau[s0]])
    # hand2-rooted phase: theta2 = -phi2, so the shoulder rate and torque change sign
    np.testing.assert_allclose(data[s1, 3], -tr.v[s1, 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(data[s1, 4], -tr.tau[s1, 0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(np.array([r[0] for r in rows[1:]], float), tr.time)


def test_failed_writes_leave_old_file_intact(tmp_path, monkeypatch) -> None:
    """A write that fails mid-way keeps the previous file and leaves no temp file."""
    tr = make_trajectory()
    npz, csv_path = tr.save(tmp_path / "plan.npz"), tr.to_csv(tmp_path / "plan.csv")
    before = npz.read_bytes(), csv_path.read_bytes()

    def broken_savez(fh, **kw):
        fh.write(b"PK\x03\x04 half a zip")
        raise OSError("disk full")

    def broken_rows(self):
        yield ["0.0", "0", "hand1", "1", "2", "3", "4", "5"]
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken_savez)
    monkeypatch.setattr(Trajectory, "_csv_rows", broken_rows)
    with pytest.raises(OSError, match="disk full"):
        tr.save(npz)
    with pytest.raises(OSError, match="disk full"):
        tr.to_csv(csv_path)
    assert (npz.read_bytes(), csv_path.read_bytes()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.csv", "plan.npz"]
    monkeypatch.undo()
    _assert_same(tr, Trajectory.load(npz))


def test_load_refuses_damaged_files(tmp_path) -> None:
    """Truncated, empty, CSV, incomplete, NaN/inf and bare .npy files raise
    InvalidParameter "not a valid trajectory file" with the reason, never a zip, pickle or
    KeyError message; a missing file stays FileNotFoundError."""
    for kind, path in damaged_files(tmp_path).items():
        with pytest.raises(InvalidParameter) as err:
            Trajectory.load(path)
        assert str(err.value).startswith(
            f"not a valid trajectory file: {str(path)!r} ({DAMAGE_REASONS[kind]}"), kind
    with pytest.raises(FileNotFoundError):
        Trajectory.load(tmp_path / "missing.npz")
