"""Catch poses as choices: both IK branches, hanging first, and which one a pose is."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from monkeybar_pin.ocp.planning.branches import HANGING, branch_index, catch_pose_count
from monkeybar_pin.ocp.planning.guess import (
    goal_configuration,
    goal_configurations,
    shoulder_side,
    wrap_centre,
)
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.robot.model import load_robot


def _world(robot, q, frame):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return robot.plane.to_plane(data.oMf[robot.frame_id(frame)].translation)


def test_two_link_robot_has_two_catch_poses_hanging_first(robot) -> None:
    """A bar inside the reach has two catch poses (elbow branches), both putting the hand
    on the bar; the first has the lower shoulder and is goal_configuration's pose."""
    target = (1.2, 0.3)
    poses = goal_configurations(robot, target)
    assert len(poses) == 2
    for q in poses:
        np.testing.assert_allclose(_world(robot, q, robot.free_hand_frame), target, atol=1e-8)
    heights = [_world(robot, q, robot.shoulder_frame)[1] for q in poses]
    assert heights[0] < heights[1]
    np.testing.assert_allclose(goal_configuration(robot, target), poses[0])
    assert np.sign(poses[0][1]) == -np.sign(poses[1][1])  # the elbow flips


def test_branch_index_names_the_pose_modulo_two_pi(robot) -> None:
    """Each catch pose (also shifted by 2 pi) is recognised as its own branch."""
    spec = PhaseSpec(robot, (1.5, 0.0), 20, (np.zeros(2), np.zeros(2)))
    poses = goal_configurations(robot, spec.target)
    assert catch_pose_count(spec) == 2
    assert branch_index(spec, poses[0]) == HANGING
    assert branch_index(spec, poses[1] + np.array([2 * np.pi, 0.0])) == 1


@pytest.mark.filterwarnings("ignore:robot '2dof_planar'")  # its tip link (tests/test_tip.py)
def test_upright_robot_finds_both_poses_wrapped_round_the_hanging_angle(robot) -> None:
    """example-robot-data's double_pendulum is drawn standing on its grip (q = 0 upright):
    its catch poses are wrapped round grip angle pi, so both branches are found (the
    hanging one below the bar line) and two hanging poses lie within pi of each other;
    a robot hanging at q = 0 keeps the wrap round 0."""
    pendulum = load_robot(Path(pin.__file__).parents[4] / "share/example-robot-data/robots/"
                          "double_pendulum_description/urdf/double_pendulum.urdf",
                          actuated=("joint2",))
    np.testing.assert_array_equal(wrap_centre(pendulum), [np.pi, 0.0])
    np.testing.assert_array_equal(wrap_centre(robot), [0.0, 0.0])
    ahead, behind = (goal_configurations(pendulum, (s, 0.0)) for s in (0.2, -0.2))
    assert len(ahead) == len(behind) == 2
    elbow = [_world(pendulum, q, pendulum.shoulder_frame)[1] for q in ahead]
    assert elbow[0] == pytest.approx(-0.1, abs=1e-3) and elbow[1] == pytest.approx(0.1, abs=1e-3)
    assert all(0.0 < q[0] <= 2 * np.pi for q in (*ahead, *behind))
    assert abs(ahead[HANGING][0] - behind[HANGING][0]) < np.pi


def _nearest(spec, q_end) -> int:
    """The nearest catch pose, angles modulo 2 pi (the rule before branches were sides)."""
    poses = goal_configurations(spec.robot, spec.target)
    wrap = lambda q: (np.asarray(q) + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    return int(np.argmin([np.max(np.abs(wrap(q_end - p))) for p in poses]))


def test_a_two_link_robots_branches_are_the_sides_of_the_bar_line(robot) -> None:
    """For a two-link robot the two elbow branches lie on either side of the line from
    the grip to the target bar, so telling them apart by side names the same pose as
    the nearest-angle rule, for targets ahead, behind, above and below."""
    rng = np.random.default_rng(7)
    both = 0
    for _ in range(12):
        r, a = rng.uniform(0.6, 1.9), rng.uniform(-2.8, 2.8)
        spec = PhaseSpec(robot, (r * np.cos(a), r * np.sin(a)), 20, (np.zeros(2), np.zeros(2)))
        poses = goal_configurations(robot, spec.target)
        sides = [shoulder_side(robot, spec.target, q) for q in poses]
        assert len(set(sides)) == len(sides) and set(sides) <= {-1, 1}
        both += len(poses) == 2
        for k, q in enumerate(poses):
            shifted = q + np.array([2 * np.pi, 0.0])
            assert branch_index(spec, q) == branch_index(spec, shifted) == k == _nearest(spec, q)
    assert both >= 8  # the IK starts find both branches of most targets


def test_a_redundant_robots_catch_poses_on_one_side_are_one_branch() -> None:
    """RicMonk (arm-tail-arm) reaches a bar with a continuum of poses (the tail angle is
    free): the IK starts find several, all with the shoulder below the bar line. They
    are one branch, the hanging one, so a swing that ends anywhere on it is hanging and
    the retry ladder does not climb for a 'flipped' pose that is not one."""
    from monkeybar_pin import ricmonk_robot
    from monkeybar_pin.robot.rerooting import rooted_at

    base = ricmonk_robot()
    robot = rooted_at(base, base.free_hand_frame)
    spec = PhaseSpec(robot, (0.34, 0.0), 20, (np.zeros(3), np.zeros(3)))
    poses = goal_configurations(robot, spec.target)
    assert len(poses) == catch_pose_count(spec) == 1
    assert shoulder_side(robot, spec.target, poses[0]) == -1
    # another member of the continuum: the arm and tail angles traded, the hand still on
    # the bar and the shoulder where it was (a swing of RicMonk ended here)
    other = np.array([poses[0][0], 1.1, 0.9])
    np.testing.assert_allclose(_world(robot, other, robot.free_hand_frame), spec.target,
                               atol=2e-3)
    assert np.max(np.abs(other - poses[0])) > 0.5
    assert branch_index(spec, other) == HANGING
