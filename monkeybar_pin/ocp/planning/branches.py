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

from monkeybar_pin.ocp.planning.guess import goal_configurations
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec

HANGING = 0
"""Index of the hanging catch pose (lowest shoulder) among a target's catch poses."""


def _wrapped(q: ArrayLike) -> np.ndarray:
    return (np.asarray(q, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def catch_pose_count(spec: PhaseSpec) -> int:
    """Number of distinct catch poses of the phase's target."""
    return len(goal_configurations(spec.robot, spec.target))


def branch_index(spec: PhaseSpec, q_end: ArrayLike) -> int:
    """Index of the catch pose nearest to the end angles ``q_end`` [rad] (0: hanging).

    Angles are compared modulo 2 pi (a swing over the bar ends in the same pose).
    """
    poses = goal_configurations(spec.robot, spec.target)
    q = _wrapped(q_end)
    dist = [float(np.max(np.abs(_wrapped(q - pose)))) for pose in poses]
    return int(np.argmin(dist))
