"""Scenario checks that need the built robot or the plan as a whole.

A scenario is refused when one of its options would change nothing (an impulse bound
without an impact catch, a graph seed in sequential mode, joint or speed limits on a
robot without any, an edit of a link welded to the bar) or when its time step is too
short for any swing. Each check raises :class:`~monkeybar_pin.errors.ScenarioError`
naming the key.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from monkeybar_pin._fields import field_table
from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.horizon import pendulum_period
from monkeybar_pin.ocp.transcription.edges import CATCH_EDGES, CatchEdge
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.robot.model import Robot


def check_moving(robot: Robot, edits: Mapping[str, Mapping[str, float]]) -> None:
    """Refuse a mass or inertia edit of a link welded to the bar: it would change nothing.

    Raises:
        ScenarioError: Naming the table and the link.
    """
    from monkeybar_pin.robot.identify import fixed_to_root
    from monkeybar_pin.robot.urdf import parse_urdf

    tree = parse_urdf(robot.urdf)
    for table in ("masses", "inertias"):
        for link in edits.get(table, {}):
            if link in tree.links and fixed_to_root(tree, link):
                raise ScenarioError(f"robot.{table}.{link}: link {link!r} is welded to the bar "
                                    "the robot hangs from, so its mass and inertia move nothing; "
                                    "edit a moving link")


SHORTEST_HORIZON = 0.1
"""Shortest largest-duration of a swing, in pendulum periods of the hanging robot."""


def check_horizon(robot: Robot, tr: Transcription, plan: Mapping[str, Any]) -> None:
    """Refuse a time step so short that no swing fits in its knots.

    A phase of N knots lasts at most ``2 dt_goal (N - 1)``; below
    :data:`SHORTEST_HORIZON` of the pendulum period the retry ladder would have to
    widen it more than thirtyfold (a huge NLP) before a swing could fit.

    Raises:
        ScenarioError: Naming dt_goal, the knots, the longest phase and the period.
    """
    fields = field_table(TraverseSpec)
    knots = [plan.get(k, fields[k].default) for k in ("swing_up_knots", "swing_knots")]
    if not all(isinstance(k, int) and k >= 3 for k in knots) or tr.dt_goal is None:
        return  # refused by the planner, or a step from the robot's own scales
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


def check_limits_exist(robot: Robot, tr: Transcription) -> None:
    """Refuse ``joint_limits`` or ``velocity_limits`` on a robot that has none to enforce.

    Raises:
        ScenarioError: No joint has a position range (``lower < upper``), or none a
            ``<limit velocity>`` > 0, so the option would change nothing.
    """
    model = robot.model
    if tr.joint_limits and not (model.lowerPositionLimit < model.upperPositionLimit).any():
        raise ScenarioError("transcription.joint_limits: no joint of the robot has a position "
                            "range (lower < upper) to enforce; give robot.position_limits "
                            "(--position-limits J=LO,HI) or drop joint_limits")
    if tr.velocity_limits and not (model.velocityLimit > 0).any():
        raise ScenarioError("transcription.velocity_limits: no joint of the robot has a "
                            "<limit velocity> > 0 to enforce; use max_speed (--max-speed) or "
                            "drop velocity_limits")


def check_unused(plan: Mapping[str, Any], catches: tuple[str, ...]) -> None:
    """Refuse plan options that the plan would ignore (given, but without effect).

    Raises:
        ScenarioError: ``max_impulse`` with catch kinds that bound no impulse, or
            ``graph_seed`` in sequential mode.
    """
    edges = [CATCH_EDGES[c] for c in catches if c in CATCH_EDGES]
    if "max_impulse" in plan and edges and all(
            e.max_impulse_bound is CatchEdge.max_impulse_bound for e in edges):
        raise ScenarioError(f"plan.max_impulse bounds the impulse of an impact catch, and "
                            f"catch {' and '.join(map(repr, catches))} has none; drop it or "
                            "catch with an impact")
    if "graph_seed" in plan and plan.get("mode") == "sequential":
        raise ScenarioError("plan.graph_seed sets how the graph NLP starts, and mode = "
                            "'sequential' builds none; drop it or plan in graph mode")
