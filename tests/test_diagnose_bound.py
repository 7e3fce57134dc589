"""The torque diagnosis is an upper bound: the step plans at the stated torque, and (for
the nominal robot's first step) below it too, so the message must not claim a need."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, nominal_robot, plan_traverse
from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.robot.editing import edit_robot

LIMIT = 0.5  # [N m] the shoulder limit of the failing step


def _plan(cap: float):
    robot = edit_robot(nominal_robot(), efforts={"shoulder_joint": cap})
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 2)))


@pytest.fixture(scope="module")
def failure() -> PlanningFailed:
    with pytest.raises(PlanningFailed) as info:
        _plan(LIMIT)
    return info.value


@pytest.mark.slow
def test_stated_torque_suffices_and_is_worded_as_a_bound(failure) -> None:
    stated = failure.stats["diagnosis"]["needed_torque"][0]
    text = str(failure)
    assert failure.reason == "torque" and stated > LIMIT
    assert f"at most {stated:.1f} N m" in text and "upper bound" in text
    assert "needs" not in text and f"{LIMIT:.1f} N m at joint 'shoulder_joint'" in text
    traj = _plan(stated * (1 + 1e-3))  # at the stated torque: planned and verified
    assert np.abs(traj.tau).max() <= stated * (1 + 1e-3) + 1e-6
    assert traj.verification["max_state_error"] < 1e-2


@pytest.mark.slow
def test_a_plan_below_the_stated_torque_exists(failure) -> None:
    """0.72 x the stated torque (3.0 of 4.2 N m) also plans: the bound is not the least."""
    stated = failure.stats["diagnosis"]["needed_torque"][0]
    below = 0.72 * stated
    traj = _plan(below)
    assert np.abs(traj.tau).max() <= below + 1e-6
    assert traj.verification["max_state_error"] < 1e-2
