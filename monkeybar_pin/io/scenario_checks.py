"""Scenario checks that need the robot's physics: a time step a swing fits in."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from monkeybar_pin._fields import field_table
from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.ocp.graph import TraverseSpec
from monkeybar_pin.ocp.horizon import pendulum_period
from monkeybar_pin.ocp.problem import Transcription
from monkeybar_pin.robot.model import Robot

SHORTEST_HORIZON = 0.1
"""Shortest largest-duration of a swing, in pendulum periods of the hanging robot."""


def horizon_reaches(robot: Robot, tr: Transcription, plan: Mapping[str, Any]) -> None:
    """Refuse a time step so short that no swing fits in its knots.

    A phase of N knots lasts at most ``2 dt_goal (N - 1)``; below
    :data:`SHORTEST_HORIZON` of the pendulum period the retry ladder would have to
    widen it more than thirtyfold (a huge NLP) before a swing could fit.

    Raises:
        ScenarioError: Naming dt_goal, the knots, the longest phase and the period.
    """
    fields = field_table(TraverseSpec)
    knots = [plan.get(k, fields[k].default) for k in ("swing_up_knots", "swing_knots")]
    if not all(isinstance(k, int) and k >= 3 for k in knots):
        return  # refused with its own message by the planner
    if tr.dt_goal is None:
        return  # from the robot's own scales: 54 steps per period, always a swing's room
    try:
        period = pendulum_period(robot)
    except InvalidParameter:
        return
    longest = 2 * tr.dt_goal * (min(knots) - 1)
    if longest < SHORTEST_HORIZON * period:
        raise ScenarioError(
            f"transcription.dt_goal = {tr.dt_goal:g} s: a phase of {min(knots)} knots lasts at "
            f"most {longest:.3g} s, under a tenth of the robot's pendulum period ({period:.3g} s), "
            "so no swing fits; give a longer dt_goal or more knots")
