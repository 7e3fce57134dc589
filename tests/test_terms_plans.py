"""Plans with user terms, checked independently on the re-integrated motion (1 ms)."""

from __future__ import annotations

import pytest
from motion_checks import (
    lowest_point,
    mechanical_work,
    min_disc_distance,
    min_segment_distance,
    peak_power,
)

from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.transcription import builtin_terms as bt
from monkeybar_pin.robot.model import load_robot, robots_dir

DISC = ((2.25, -1.4), 0.1)


@pytest.fixture(scope="module")
def default_plan(robot):
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 6)))


@pytest.mark.slow
def test_an_obstacle_disc_is_avoided_by_every_link(robot) -> None:
    layout = BarLayout.equal(1.5, 4)
    (center, radius) = DISC
    default = plan_traverse(TraverseSpec(robot, layout))
    assert min_disc_distance(default, center) < radius  # the default plan passes through it
    plan = plan_traverse(TraverseSpec(robot, layout,
                                      terms=(bt.obstacle_circle(center, radius, 0.02),)))
    assert plan.stats["success"] and plan.verification["path_verified"]
    assert min_disc_distance(plan, center) > radius


@pytest.mark.slow
def test_a_power_cap_holds_on_the_reintegrated_motion(robot, default_plan) -> None:
    cap = 0.6 * peak_power(default_plan)
    plan = plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 6),
                                      terms=(bt.power_cap(cap),)))
    assert plan.stats["success"]
    assert peak_power(plan) <= cap * (1 + 1e-3)  # the verifier's tolerance


@pytest.mark.slow
def test_minimum_work_uses_less_work_than_the_default_plan(robot, default_plan) -> None:
    work = bt.mechanical_work(bt.work_smoothing(robot), weight=10.0)
    plan = plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 6), terms=(work,)))
    assert plan.stats["success"]
    assert mechanical_work(plan) < 0.5 * mechanical_work(default_plan)


@pytest.mark.slow
def test_terms_on_a_robot_of_another_size() -> None:
    """A power cap and a floor on the zoo's 0.6 m robot: verified, holding on the motion."""
    robot = load_robot(robots_dir() / "zoo" / "small.urdf")
    layout = BarLayout.equal(0.75 * robot.reach, 3)  # one swing, from two bars
    default = plan_traverse(TraverseSpec(robot, layout, start="two_bars"))
    cap = 0.7 * peak_power(default)
    floor = lowest_point(default) + 0.05 * robot.reach  # the default plan goes below it
    plan = plan_traverse(TraverseSpec(robot, layout, start="two_bars", terms=(
        bt.power_cap(cap), bt.floor(floor, margin=0.01 * robot.reach))))
    assert plan.stats["success"] and plan.verification["path_verified"]
    assert peak_power(plan) <= cap * (1 + 1e-3)
    assert lowest_point(plan) >= floor


@pytest.mark.slow
def test_a_post_is_not_crossed_by_any_link(robot) -> None:
    """A post below the middle of the swing from bar 1 to bar 2 (started from two bars),
    kept clear by points 0.1 m apart on the 1 m links with a 0.1 m margin (so no link
    can slip through)."""
    post = ((2.25, -2.5), (2.25, -1.6))
    layout = BarLayout.equal(1.5, 3)
    default = plan_traverse(TraverseSpec(robot, layout, start="two_bars"))
    assert min_segment_distance(default, *post) == 0.0  # the default plan crosses it
    wall = bt.obstacle_segment(*post, margin=0.1, samples=11, between=2)
    plan = plan_traverse(TraverseSpec(robot, layout, start="two_bars", terms=(wall,)))
    assert plan.stats["success"] and plan.verification["path_verified"]
    assert min_segment_distance(plan, *post) > 0.0
