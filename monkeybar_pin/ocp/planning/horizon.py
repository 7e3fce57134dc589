"""Phase horizons from the physics: the robot's pendulum period and a ladder of durations.

A DIRCOL phase of ``N`` knots with nominal step ``dt`` lasts between
``(N - 1) dt / 2`` and ``(N - 1) 2 dt`` (:func:`~monkeybar_pin.ocp.transcription.dircol.add_phase`).
The retry ladder (:mod:`monkeybar_pin.ocp.planning.retry`) widens that window when a phase
fails, by scaling its knots with the nominal step kept (so the accuracy stays
that of the given phase), up to a few pendulum periods of the hanging robot.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pinocchio as pin

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.planning.guess import wrap_centre
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import MAX_NLP_VARIABLES
from monkeybar_pin.robot.model import Robot

AT_BOUND = 0.99
"""A phase whose duration is at least this fraction of its largest one sits at its bound."""


@lru_cache(maxsize=64)
def pendulum_period(robot: Robot) -> float:
    """Small-oscillation period of the robot hanging straight down, joints locked [s].

    The rigid body turning about the grip (only the grip joint moves, the relative
    joints locked): ``2 pi sqrt(M_gg / K_gg)`` with the grip's entry of the
    joint-space inertia ``M`` (Pinocchio's CRBA) and of the gravity stiffness
    ``K`` (derivative of the generalized gravity, Pinocchio) at the dead hang
    (:func:`~monkeybar_pin.ocp.planning.guess.wrap_centre`: turned over for a robot drawn
    standing up).

    Raises:
        InvalidParameter: If the robot has no restoring gravity torque when hanging.
    """
    model, data = robot.model, robot.model.createData()
    q0 = np.array(wrap_centre(robot))
    g = model.joints[model.getJointId(robot.grip_joint)].idx_v
    inertia = float(pin.crba(model, data, q0)[g, g])
    stiffness = float(np.asarray(pin.computeGeneralizedGravityDerivatives(model, data, q0))[g, g])
    if not stiffness > 0:
        raise InvalidParameter(f"robot {robot.name!r} has no restoring gravity when hanging")
    return 2 * math.pi * math.sqrt(inertia / stiffness)


def max_duration(spec: PhaseSpec, dt_goal: float) -> float:
    """Largest duration of ``spec`` at the nominal step ``dt_goal`` [s] (or its own steps)."""
    if spec.steps is not None:
        return 2 * float(sum(spec.steps))
    return 2 * dt_goal * (spec.knots - 1)


def at_bound(duration: float, spec: PhaseSpec, dt_goal: float) -> bool:
    """Whether a phase of ``duration`` [s] uses (all but 1% of) its largest duration."""
    return duration >= AT_BOUND * max_duration(spec, dt_goal)


def horizon_scales(spec: PhaseSpec, dt_goal: float, periods: float,
                   factor: float = 2.0) -> tuple[float, ...]:
    """Factors by which to widen the horizon of ``spec`` (1 excluded).

    Each is ``factor`` times the last, until the largest duration
    (:func:`max_duration`) reaches ``periods`` pendulum periods of the robot; the
    last one is clipped to exactly that.
    """
    limit = periods * pendulum_period(spec.robot) / max_duration(spec, dt_goal)
    scales: list[float] = []
    scale = 1.0
    while scale < limit * (1 - 1e-9):
        scale = min(scale * factor, limit)
        scales.append(scale)
    return tuple(scales)


def widened(spec: PhaseSpec, dt_goal: float, scale: float) -> PhaseSpec:
    """``spec`` with its horizon ``scale`` times longer: the knots scaled, the step kept.

    Keeping the nominal step ``dt_goal`` [s] keeps the accuracy of the widened phase
    that of the given one; where that would take the phase's NLP past the plan's size
    limit (``graph.MAX_NLP_VARIABLES``), the knots stop there and the step grows.
    """
    if scale == 1.0:
        return spec
    if spec.steps is not None:  # a refined mesh widens as its mean step
        dt_goal = float(np.mean(spec.steps))
    robot = spec.robot  # a knot costs at most its state and torque five times over
    most = max(spec.knots, MAX_NLP_VARIABLES // (5 * (robot.nq + robot.nv + robot.nu)))
    intervals = min(int(np.ceil(scale * (spec.knots - 1))), most - 1)
    return replace(spec, knots=intervals + 1, steps=None,
                   dt_goal=dt_goal * scale * (spec.knots - 1) / intervals)


def swing_count(grip_velocity: np.ndarray) -> int:
    """Swings of a phase: the sign changes of the grip joint's velocity, plus one."""
    v = np.asarray(grip_velocity, dtype=float)
    v = v[np.abs(v) > 1e-3 * max(float(np.max(np.abs(v), initial=0.0)), 1e-12)]
    return int(np.count_nonzero(np.diff(np.sign(v)) != 0)) + 1
