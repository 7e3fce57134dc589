"""Catch poses as choices: the IK branches of a two-bar hang and which one a swing ended in.

At a rest catch the robot hangs from two bars; for a two-link robot the hand
position fixes the pose up to the elbow branch: the hanging pose (shoulder
below the bar line, the natural one) or the flipped one (shoulder above it).
:func:`~monkeybar_pin.ocp.planning.guess.goal_configurations` lists the poses, hanging
first; :func:`branch_index` tells which one a solved phase ended in, so the
planner can prefer the hanging branch and re-solve a phase that landed in the
flipped one, or force the other branch when the next step cannot start from it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from monkeybar_pin.ocp.planning.guess import goal_configurations, shoulder_side
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec

HANGING = 0
"""Index of the hanging catch pose (lowest shoulder) among a target's catch poses."""


def _wrapped(q: ArrayLike) -> np.ndarray:
    return (np.asarray(q, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def catch_pose_count(spec: PhaseSpec) -> int:
    """Number of distinct catch poses of the phase's target."""
    return len(goal_configurations(spec.robot, spec.target))


def branch_index(spec: PhaseSpec, q_end: ArrayLike) -> int:
    """Index of the catch pose ``q_end`` [rad] ended in (0: hanging).

    The pose on the same side of the bar line (the shoulder below or above it:
    :func:`~monkeybar_pin.ocp.planning.guess.shoulder_side`, which tells a two-link
    robot's elbow branches apart and takes a redundant robot's continuum of catch
    poses on one side as one); where no pose or more than one shares that side, the
    nearest one, angles compared modulo 2 pi (a swing over the bar ends in the same
    pose).
    """
    poses = goal_configurations(spec.robot, spec.target)
    side = shoulder_side(spec.robot, spec.target, q_end)
    same = [i for i, pose in enumerate(poses)
            if side != 0 and shoulder_side(spec.robot, spec.target, pose) == side]
    if len(same) == 1:
        return same[0]
    q = _wrapped(q_end)
    dist = [float(np.max(np.abs(_wrapped(q - pose)))) for pose in poses]
    return int(np.argmin(dist))
