"""The torque diagnosis is an upper bound: the step plans at the stated torque, and (for
the nominal robot's swing from two bars) below it too, so the message must not claim a
need.

The failing plan runs its first rung only (``retry_budget=0``): the diagnosis is what is
tested here, not the ladder (``test_retry.py``, ``test_fallbacks.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, nominal_robot, plan_traverse
from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.robot.editing import edit_robot

LIMIT = 0.5  # [N m] the shoulder limit of the failing step


def _plan(cap: float, retry_budget: float = 30.0):
    robot = edit_robot(nominal_robot(), efforts={"shoulder_joint": cap})
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3), start="two_bars",
                                      retry_budget=retry_budget))


@pytest.fixture(scope="module")
def failure() -> PlanningFailed:
    with pytest.raises(PlanningFailed) as info:
        _plan(LIMIT, retry_budget=0.0)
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
    assert traj.stats["success"]
    assert traj.verification["max_state_error"] <= traj.verification["tolerance"]


@pytest.mark.slow
def test_a_plan_below_the_stated_torque_exists(failure) -> None:
    """0.72 x the stated torque (11.7 of 16.3 N m) also plans: the bound is not the least."""
    stated = failure.stats["diagnosis"]["needed_torque"][0]
    below = 0.72 * stated
    traj = _plan(below)
    assert np.abs(traj.tau).max() <= below + 1e-6
    assert traj.stats["success"]
    assert traj.verification["max_state_error"] <= traj.verification["tolerance"]
