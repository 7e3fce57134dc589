"""Phase-by-phase solving, and the catch poses chosen by cost over the whole traverse."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import nominal_robot


@pytest.mark.slow
def test_cheapest_catch_poses_find_the_cheaper_swing_up() -> None:
    """A light shoulder and heavy hands (the paper's 1:2 robot): solving the swing-up
    into every catch pose keeps the cheapest of them, so it is never costlier than
    the default (which solves into the hanging pose only: where that is a poor local
    optimum, it is cheaper);
    it verifies and ends with the hand on the bar; every pose was tried (more solves
    than the default)."""
    robot = edit_robot(nominal_robot(), masses={"shoulder": 1.0, "hand1": 2.0, "hand2": 2.0})
    layout = BarLayout.equal(1.5, 2)
    default = plan_traverse(TraverseSpec(robot, layout, mode="sequential"))
    cheapest = plan_traverse(TraverseSpec(robot, layout, mode="sequential",
                                          catch_poses="cheapest"))
    assert cheapest.stats["total_effort"] <= default.stats["total_effort"] * (1 + 1e-9)
    assert cheapest.stats["success"] and cheapest.verification["verified"]
    assert cheapest.verification["max_state_error"] <= cheapest.verification["tolerance"]
    assert cheapest.verification["max_hand_error"] < 1e-6
    tried = [len(p) for p in cheapest.stats["phase_attempts"]]
    assert tried[0] >= 3 > len(default.stats["phase_attempts"][0])


def test_a_uniformly_refined_phase_passes_its_step_to_the_next(robot) -> None:
    """After a phase refined uniformly (its step 1.5 times finer or more), the next
    phase starts on that step with its duration window kept (knots up by the ratio);
    after one on the robot's own step, on a local mesh, after a swing-up from the dead
    hang, or for a phase with its own step, nothing changes."""
    from dataclasses import replace
    from types import SimpleNamespace

    from monkeybar_pin.ocp.planning.sequential import carried_step
    from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
    from monkeybar_pin.ocp.transcription.problem import Transcription

    tr = Transcription(dt_goal=0.05)
    ph = PhaseSpec(robot, (1.5, 0.0), 20)
    done = lambda spec: [SimpleNamespace(spec=spec)]  # noqa: E731
    fine = PhaseSpec(robot, (1.5, 0.0), 67, dt_goal=0.05 * 29 / 66)
    out = carried_step(ph, done(fine), tr)
    assert out.knots == 1 + int(np.ceil(19 * 66 / 29)) and out.steps is None
    assert (out.knots - 1) * out.dt_goal == pytest.approx(19 * 0.05)
    assert carried_step(ph, [], tr) is ph
    assert carried_step(ph, done(PhaseSpec(robot, (1.5, 0.0), 30)), tr) is ph
    widened = PhaseSpec(robot, (1.5, 0.0), 60, dt_goal=0.05 * 0.99)  # a wider horizon
    assert carried_step(ph, done(widened), tr) is ph
    local = PhaseSpec(robot, (1.5, 0.0), 4, dt_goal=0.02, steps=(0.01, 0.02, 0.03))
    assert carried_step(ph, done(local), tr) is ph
    own = PhaseSpec(robot, (1.5, 0.0), 20, dt_goal=0.04)
    assert carried_step(own, done(fine), tr) is own
    hang = (np.zeros(robot.nq), np.zeros(robot.nv))  # a swing-up is another motion
    assert carried_step(ph, done(replace(fine, start=hang)), tr) is ph
