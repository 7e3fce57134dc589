"""A trajectory's knots in the source robot's own joint coordinates (CSV export)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def source_columns(traj: Any) -> tuple[tuple[str, ...], tuple[str, ...], NDArray[np.float64],
                                       NDArray[np.float64], NDArray[np.float64]]:
    """Joint names, actuated names, and ``q, v, tau`` at the knots in source coordinates.

    Each phase's knots are mapped from its rooted model to the source URDF's
    coordinates (:func:`~monkeybar_pin.robot.rerooting.to_source`): the angles are
    :attr:`~monkeybar_pin.ocp.result.trajectory.Trajectory.q_world` without the root
    position (a flight phase's ``q`` are the joints of the robot rooted at the hand
    that released, so they map the same way).

    Args:
        traj: A :class:`~monkeybar_pin.ocp.result.trajectory.Trajectory`.
    """
    from monkeybar_pin.robot.rerooting import joint_names, rooted_at, to_source

    source = traj.robot()
    q, v, tau = np.zeros_like(traj.q), np.zeros_like(traj.v), np.zeros_like(traj.tau)
    for p in range(traj.n_phases):
        A, a0, T = to_source(source, rooted_at(source, traj.grip_hand[p]))
        s = traj.phase_slice(p)
        q[s], v[s], tau[s] = traj.q[s] @ A.T + a0, traj.v[s] @ A.T, traj.tau[s] @ T.T
    return joint_names(source), tuple(source.actuated_joints), q, v, tau
