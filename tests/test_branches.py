"""Catch poses as choices: both IK branches, hanging first, and which one a pose is."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from monkeybar_pin.ocp.branches import HANGING, branch_index, catch_pose_count
from monkeybar_pin.ocp.dircol import PhaseSpec
from monkeybar_pin.ocp.guess import goal_configuration, goal_configurations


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
