"""A plan above its tolerance is not a success: in the API, the CLI and sweeps.

The constructed case: the nominal robot's short traverse held to a tolerance its
knots cannot reach (1e-6 rad with no refinement; the plan re-integrates at about
5e-4). The same plan held to a tolerance above its error is a success, so the
tolerance, and nothing else, decides. The retry ladder is off (``retry_budget=0``):
every rung would converge to a plan above so tight a tolerance, and the ladder's own
outcomes are tested in ``test_retry.py`` and ``test_fallbacks.py``.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, cli, plan_traverse
from monkeybar_pin.cli._common import EXIT_FAILED, EXIT_OK, EXIT_UNVERIFIED
from monkeybar_pin.design.table import read_results
from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import verify_trajectory
from monkeybar_pin.robot.model import nominal_robot

TIGHT = 1e-6
"""A tolerance [rad, rad/s] the unrefined plan cannot meet."""


def _tight(mode: str, tolerance: float = TIGHT, bars: int = 3) -> TraverseSpec:
    return TraverseSpec(nominal_robot(), BarLayout.equal(1.5, bars), mode=mode, refinements=0,
                        max_state_error=tolerance, retry_budget=0.0)


@pytest.fixture(scope="module", params=["graph", "sequential"])
def refused(request: pytest.FixtureRequest) -> tuple[str, PlanningFailed]:
    """The tight plan's failure, in each mode."""
    with pytest.raises(PlanningFailed) as err:
        plan_traverse(_tight(request.param))
    return request.param, err.value


def test_plan_above_tolerance_raises_with_the_plan(refused) -> None:  # noqa: ANN001
    """plan_traverse raises PlanningFailed(reason="verification") with the converged
    plan attached; the plan's own record says not a success and "Unverified", and its
    recorded error is the one a fresh re-integration of the plan finds."""
    _, err = refused
    assert err.reason == "verification" and err.status == "Unverified"
    traj = err.trajectory
    assert isinstance(traj, Trajectory)
    assert traj.stats["success"] is False and traj.stats["status"] == "Unverified"
    ver = traj.verification
    assert ver["verified"] is False and ver["tolerance"] == TIGHT
    again = [r.max_state_error for r in verify_trajectory(traj)]
    assert max(again) == pytest.approx(ver["max_state_error"], rel=1e-9)
    assert ver["max_state_error"] > TIGHT
    assert ver["worst_phase"] == int(np.argmax(again))


def test_refusal_names_phase_interval_error_and_tolerance(refused) -> None:  # noqa: ANN001
    """The message names the worst phase (and its bars), its worst interval, the error
    and the tolerance, all as re-integrated from the attached plan."""
    _, err = refused
    traj = err.trajectory
    reports = verify_trajectory(traj)
    p = int(np.argmax([r.max_state_error for r in reports]))
    k = int(np.argmax(reports[p].interval_errors))
    grip, target = (int(b) for b in traj.phase_bars[p])
    text = str(err)
    assert f"phase {p} (bar {grip} -> {target})" in text
    assert f"at interval {k}," in text
    assert f"state error of {reports[p].max_state_error:.3g}" in text
    assert f"above the tolerance {TIGHT:g}" in text
    assert err.step == p and err.bars == (grip, target)


def test_the_tolerance_alone_decides(refused) -> None:  # noqa: ANN001
    """The same traverse held to a tolerance just above the refused plan's error is a
    success, "Verified", with the tolerance recorded."""
    mode, err = refused
    error = err.trajectory.verification["max_state_error"]
    traj = plan_traverse(_tight(mode, tolerance=1.5 * error))
    assert traj.stats["success"] is True and traj.stats["status"] == "Verified"
    assert traj.verification["verified"] is True
    assert traj.verification["tolerance"] == pytest.approx(1.5 * error)
    assert traj.verification["max_state_error"] == pytest.approx(error, rel=1e-3)


def test_cli_plan_and_verify_agree_on_an_unverified_plan(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """monkeybar plan exits 3 for the tight plan, writes OUT.failed/trajectory.npz and
    summary.json ("success": false, "Unverified", the tolerance) and leaves OUT as it
    was; monkeybar verify on that file says NOT verified and exits 1."""
    out = tmp_path / "out"
    out.mkdir()
    earlier = {"summary.json": '{"an earlier plan": true}', "trajectory.csv": "time\n0.0\n"}
    for name, text in earlier.items():  # plan outputs: a success would replace them
        (out / name).write_text(text)
    rc = cli.main(["plan", "--bars", "1.5,1.5", "--max-state-error", str(TIGHT),
                   "--refinements", "0", "--retry-budget", "0", "--no-html", "--quiet",
                   "--out", str(out)])
    assert rc == EXIT_FAILED
    assert {p.name: p.read_text() for p in out.iterdir()} == earlier
    failed = tmp_path / "out.failed"
    summary = json.loads((failed / "summary.json").read_text())
    assert summary["success"] is False and summary["status"] == "Unverified"
    assert summary["verification"]["tolerance"] == TIGHT
    assert summary["verification"]["max_state_error"] > TIGHT
    err = capsys.readouterr().err
    assert "not verified" in err and f"tolerance {TIGHT:g}" in err
    assert cli.main(["verify", str(failed / "trajectory.npz")]) == EXIT_UNVERIFIED
    text = capsys.readouterr().out
    assert "NOT verified" in text and "FAILED" in text
    assert re.search(rf"above the tolerance {TIGHT:g}", text)


def test_cli_verify_holds_a_file_to_its_recorded_tolerance(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A plan that passed at a loose tolerance verifies (exit 0); the same arrays with
    a tolerance below their error recorded do not (exit 1): verify reads the file's
    tolerance, not one of its own."""
    err_value = _error_of_unrefined()
    traj = plan_traverse(_tight("sequential", tolerance=2 * err_value, bars=2))
    good = traj.save(tmp_path / "good.npz")
    assert cli.main(["verify", str(good)]) == EXIT_OK
    assert "verified (state error <=" in capsys.readouterr().out
    strict = dataclasses.replace(
        traj, verification={**traj.verification, "tolerance": err_value / 2})
    path = strict.save(tmp_path / "strict.npz")
    assert cli.main(["verify", str(path)]) == EXIT_UNVERIFIED
    assert "NOT verified" in capsys.readouterr().out


def _error_of_unrefined() -> float:
    """The re-integrated error of the unrefined swing-up of the nominal robot."""
    with pytest.raises(PlanningFailed) as err:
        plan_traverse(_tight("sequential", bars=2))
    return float(err.value.trajectory.verification["max_state_error"])


def test_sweep_marks_an_unverified_case_and_exits_non_zero(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """monkeybar sweep held to the tight tolerance writes every row, each "unverified"
    (never "ok") with the plan's error above the tolerance and its trajectory, and
    exits 1."""
    path = tmp_path / "tight.toml"
    path.write_text(f"[bars]\nspacing = 1.5\ncount = 2\n[plan]\nmode = \"sequential\"\n"
                    f"max_state_error = {TIGHT}\nrefinements = 0\nretry_budget = 0\n"
                    "[sweep]\nkind = \"grid\"\n"
                    "[sweep.parameters]\n\"shoulder.mass\" = [3.0, 3.5]\n")
    out = tmp_path / "cli"
    assert cli.main(["sweep", str(path), "--out", str(out)]) == EXIT_UNVERIFIED
    assert "2 cases: 2 unverified" in capsys.readouterr().out
    rows = read_results(out / "results.csv")
    assert [r["status"] for r in rows] == ["unverified"] * 2
    assert all(float(r["verified_error"]) > TIGHT for r in rows)
    assert len(list((out / "cases").glob("*.json"))) == 2

