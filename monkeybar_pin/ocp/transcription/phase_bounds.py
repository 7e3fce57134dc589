"""Numeric bounds of a phase's knot states and torques (joint limits, speeds, rest)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.robot.model import Robot

_BOUND_SLACK = 2e-8
"""Torque bounds sit this far (relative, at least this far in N m) inside the limits:
IPOPT may end up to ``bound_relax_factor`` (1e-8) x max(1, |bound|) outside a bound,
so a planned torque could otherwise exceed its limit (by about 2e-7 N m) and show a
negative torque margin."""


def torque_bounds(limits: NDArray[np.float64]) -> NDArray[np.float64]:
    """The NLP's torque bounds [N m]: the limits, tightened by :data:`_BOUND_SLACK`."""
    finite = np.isfinite(limits)
    return np.where(finite, limits - _BOUND_SLACK * np.maximum(1.0, np.where(finite, limits, 1.0)),
                    limits)


def speed_limits(robot: Robot, tr: Transcription) -> NDArray[np.float64]:
    """Bound on each joint speed [rad/s] under ``tr`` (``inf`` where there is none)."""
    speed = np.full(robot.nv, np.inf)
    if tr.velocity_limits:
        urdf = np.asarray(robot.model.velocityLimit, dtype=float)
        speed = np.where(urdf > 0.0, urdf, speed)
    if tr.max_speed is not None:
        speed = np.minimum(speed, float(tr.max_speed))
    return speed


def limit_bounds(robot: Robot, tr: Transcription,
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bounds of one state ``[q, v]`` from the limits alone: joint ranges, speeds.

    They hold at every node of the motion (knots and a scheme's interior nodes).
    """
    nq, nv = robot.nq, robot.nv
    lb = np.full(nq + nv, -np.inf)
    ub = np.full(nq + nv, np.inf)
    if tr.joint_limits:  # where the URDF gives a range (lower = upper = 0 means none)
        lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
        lb[:nq] = np.where(lower < upper, lower, -np.inf)
        ub[:nq] = np.where(lower < upper, upper, np.inf)
    speed = speed_limits(robot, tr)
    lb[nq:], ub[nq:] = -speed, speed
    return lb, ub


def state_bounds(spec: Any, tr: Transcription) -> tuple[NDArray[np.float64], ...]:
    """Bounds and guess of the knot states: joint limits, fixed start, rest at the end."""
    robot, n = spec.robot, spec.knots
    nq, nv = robot.nq, robot.nv
    lb, ub = limit_bounds(robot, tr)
    lbx, ubx = np.tile(lb, (n, 1)), np.tile(ub, (n, 1))
    guess_x = np.zeros((n, nq + nv))
    if spec.start is not None:
        x0 = np.concatenate(spec.start)
        lbx[0] = ubx[0] = guess_x[0] = x0
    if spec.end_at_rest:
        lbx[-1, nq:] = ubx[-1, nq:] = 0.0
    return lbx, ubx, guess_x
