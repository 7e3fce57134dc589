"""Diagnosis of a step that cannot be planned: torque, reach, and the failure message."""

from __future__ import annotations

import time
from argparse import Namespace

import numpy as np
import pytest

from monkeybar_pin.cli import plan as cli_plan
from monkeybar_pin.errors import FAILED_ITERATE_FILE, PlanningFailed
from monkeybar_pin.io.outputs import failure_dir
from monkeybar_pin.ocp.planning.diagnose import relaxed_step, rescue
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import load_robot

STARVED = 1.0
"""Shoulder torque limit [N m] far below what a swing-up needs."""


@pytest.fixture(scope="module")
def starved_failure(robot) -> PlanningFailed:
    """The failure of a one-step traverse with a torque-starved shoulder."""
    weak = edit_robot(robot, efforts={"shoulder_joint": STARVED})
    with pytest.raises(PlanningFailed) as info:
        plan_traverse(TraverseSpec(weak, BarLayout.equal(1.5, 2), retry_budget=1.0))
    return info.value


@pytest.mark.slow
def test_torque_starved_step_gets_the_torque_diagnosis(starved_failure) -> None:
    """The failure names the step and its bars, says the torque is the reason and how
    much the step needs (more than the limit), and points at the saved iterate."""
    err = starved_failure
    assert err.reason == "torque" and err.step == 0 and err.bars == (0, 1)
    needed = err.stats["diagnosis"]["needed_torque"][0]
    assert needed > 2 * STARVED
    text = str(err)
    assert "bar 0 -> 1" in text and f"at most {needed:.1f} N m" in text
    assert f"limit {STARVED:.1f} N m" in text and FAILED_ITERATE_FILE in text
    assert "upper bound" in text and "needs" not in text
    assert err.tried and err.stats["attempts"]


@pytest.mark.slow
def test_needed_torque_suffices(robot, starved_failure) -> None:
    """With the limit raised to 1.1 x the diagnosed torque the same step, under the same
    cost (the starved plan's weights: default weights follow the torque limit), is
    solved (relaxed scale at most one, real problem solved from it, limit kept)."""
    needed = starved_failure.stats["diagnosis"]["needed_torque"][0]
    weak = edit_robot(robot, efforts={"shoulder_joint": STARVED})
    tr = resolved(Transcription(), weak)
    enough = edit_robot(robot, efforts={"shoulder_joint": 1.1 * needed})
    spec = PhaseSpec(enough, (1.5, 0.0), 30, (np.zeros(2), np.zeros(2)))
    relaxed = relaxed_step(spec, tr, SolverOptions())
    assert relaxed is not None and relaxed[0][0] <= 1.1 * needed * (1 + 1e-3)
    res = rescue(spec, tr, SolverOptions(), relaxed[1])
    assert res is not None and res.verification is not None
    assert res.verification.torque_margin > -1e-6 and res.verification.hand_error < 1e-6


def test_out_of_reach_step_gets_the_reach_diagnosis(robot) -> None:
    """With the elbow held nearly straight by its joint limits, no catch pose of a bar
    1.5 m away can be held: the plan fails at once with the reach diagnosis, naming the
    step and its bars, and without claiming a saved iterate."""
    urdf = robot.urdf.replace('lower="-31.4" upper="31.4"', 'lower="-0.1" upper="0.1"')
    urdf = urdf.replace('lower="-0.1" upper="0.1"', 'lower="-31.4" upper="31.4"', 1)
    stiff = load_robot(urdf)
    assert stiff.model.upperPositionLimit[1] == pytest.approx(0.1)
    spec = TraverseSpec(stiff, BarLayout.equal(1.5, 3),
                        transcription=Transcription(joint_limits=True))
    t0 = time.perf_counter()
    with pytest.raises(PlanningFailed) as info:
        plan_traverse(spec)
    err = info.value
    assert err.reason == "reach" and err.bars == (0, 1) and not err.tried
    assert "joint limits" in str(err) and FAILED_ITERATE_FILE not in str(err)
    assert time.perf_counter() - t0 < 5.0  # no solve was tried


def test_failure_message_names_the_file_the_cli_writes(tmp_path) -> None:
    """The command line saves the last iterate under the name the error message gives."""
    err = PlanningFailed("Infeasible_Problem_Detected", {"iter_count": 3}, np.arange(4.0),
                         step=2, bars=(2, 3))
    spec = Namespace(mode="graph", to_dict=lambda: {})
    stage, out = tmp_path / "stage", tmp_path / "out"
    stage.mkdir()
    assert cli_plan._failed(stage, out, spec, err, time.perf_counter(), print) == 3
    assert f"OUT.failed/{FAILED_ITERATE_FILE}" in str(err) and "step 2 (bar 2 -> 3)" in str(err)
    saved = failure_dir(out) / FAILED_ITERATE_FILE
    np.testing.assert_array_equal(np.load(saved), np.arange(4.0))
