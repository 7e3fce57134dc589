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
