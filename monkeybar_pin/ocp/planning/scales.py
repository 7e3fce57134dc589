"""Defaults from the robot's own scales: the step, the cost weights and the scheme.

A plan's time step, cost weights and collocation scheme are not absolute numbers
but follow from the robot (``docs/scales.md`` states the rules):

* **Time.** The nominal step is the robot's pendulum period (hanging, joints
  locked: :func:`~monkeybar_pin.ocp.planning.horizon.pendulum_period`) over
  :data:`STEPS_PER_PERIOD`, shortened to resolve the fastest motion its torques
  allow (:attr:`RobotScales.motion_time`, at least :data:`STEPS_PER_MOTION` steps),
  then rounded down-or-up to the 1-2-5 series (:func:`preferred`), so that robots
  of one size class share one step and a small change of a link parameter does not
  move it.
* **Weights.** The default weights are written for the reference scales
  :data:`REFERENCE_STEP` and :data:`REFERENCE_TORQUE` and rescaled to the robot's
  step and torque scale (its smallest finite torque limit, else the gravity torque
  its first motor holds): a weight then means the same for a 0.3 m, 3 N m robot as
  for a 1 m, 25 N m one.
* **Scheme.** Hermite-Simpson, unless even the rounded step leaves fewer than
  :data:`STEPS_PER_MOTION` steps over the fastest motion; then the five-node
  Lobatto scheme (order 8 instead of 4) resolves it without a finer mesh.

The nominal 1 m robot (period 2.69 s, 25 N m) gets exactly the historical
defaults: 50 ms, ``CostWeights(q=1, v=0.1, tau=0.01, dt=100)``, Hermite-Simpson.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import pinocchio as pin

from monkeybar_pin.ocp.planning.guess import wrap_centre
from monkeybar_pin.ocp.planning.horizon import pendulum_period
from monkeybar_pin.ocp.transcription.problem import CostWeights, Transcription
from monkeybar_pin.robot.model import Robot

STEPS_PER_PERIOD = 54.0
"""Nominal steps per pendulum period (before rounding to :func:`preferred`)."""
STEPS_PER_MOTION = 4.0
"""Fewest steps over the fastest motion the torques allow (:attr:`RobotScales.motion_time`)."""
REFERENCE_STEP = 0.05
"""Step [s] the default velocity and step-drift weights are written for."""
REFERENCE_TORQUE = 25.0
"""Torque scale [N m] the default torque weight is written for."""
DEFAULT_WEIGHTS = CostWeights(q=1.0, v=0.1, tau=0.01, dt=100.0, qf=0.0, vf=0.0)
"""The weights at the reference scales (the paper's robot)."""
_SERIES = (1.0, 2.0, 5.0)


def preferred(x: float) -> float:
    """``x`` > 0 rounded to the nearest of the 1-2-5 series (in ratio: geometric midpoints).

    E.g. 0.0498 -> 0.05, 0.026 -> 0.02, 0.0834 -> 0.1.
    """
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"preferred() needs a positive finite number, got {x!r}")
    decade = math.floor(math.log10(x))
    candidates = [m * 10.0**d for d in (decade - 1, decade, decade + 1) for m in _SERIES]
    return min(candidates, key=lambda c: abs(math.log(x / c)))


@dataclass(frozen=True)
class RobotScales:
    """The time and torque scales of a robot, and the defaults derived from them.

    Attributes:
        period: Pendulum period hanging still, joints locked [s].
        torque: Torque scale [N m]: the smallest finite torque limit of the motors,
            else :attr:`gravity_torque`.
        gravity_torque: Largest gravity torque on a motor with the links beyond it
            turned a quarter turn from the dead hang [N m].
        motion_time: Fastest motion the torques allow: the smallest
            ``sqrt(2 rad x I_j / tau_j)`` over the motors (``I_j``: inertia the
            motor turns at dead hang, ``tau_j`` its limit or the torque scale) [s].
        step: The derived nominal step [s].
        scheme: The derived collocation scheme.
    """

    period: float
    torque: float
    gravity_torque: float
    motion_time: float
    step: float
    scheme: str

    def weights(self) -> CostWeights:
        """:data:`DEFAULT_WEIGHTS` rescaled to this robot's step and torque scale."""
        ratio = self.step / REFERENCE_STEP
        q, v, tau, dt, qf, vf = DEFAULT_WEIGHTS.values()
        return CostWeights(q=q, v=v * ratio**2, tau=tau * (REFERENCE_TORQUE / self.torque)**2,
                           dt=dt / ratio**2, qf=qf, vf=vf * ratio**2)


def _motors(robot: Robot) -> list[int]:
    """Velocity indices of the actuated joints."""
    s = np.asarray(robot.actuation)
    return [j for j in range(robot.nv) if np.any(s[j] != 0)]


@lru_cache(maxsize=64)
def robot_scales(robot: Robot) -> RobotScales:
    """The scales of ``robot`` and the defaults they give (rules in the module docstring)."""
    model, data = robot.model, robot.model.createData()
    q0 = np.array(wrap_centre(robot))
    motors = _motors(robot)
    limits = np.asarray(robot.torque_limits, dtype=float)
    gravity = 0.0
    for j in motors:
        q = q0.copy()
        q[j] += math.pi / 2
        g = np.asarray(pin.computeGeneralizedGravity(model, data, q))
        gravity = max(gravity, abs(float(g[j])))
    finite = limits[np.isfinite(limits) & (limits > 0)]
    torque = float(finite.min()) if finite.size else gravity
    if not torque > 0:
        torque = 1.0  # no limit and no gravity load on a motor: 1 N m as the unit
    inertia = np.asarray(pin.crba(model, data, q0))
    drive = np.where(np.isfinite(limits) & (limits > 0), limits, torque)
    times = [math.sqrt(2.0 * float(inertia[j, j]) / float(drive[i]))
             for i, j in enumerate(motors) if inertia[j, j] > 0]
    motion = min(times, default=math.inf)
    period = pendulum_period(robot)
    raw = min(period / STEPS_PER_PERIOD, motion / STEPS_PER_MOTION)
    step = preferred(raw)
    scheme = "lobatto5" if motion / step < STEPS_PER_MOTION else "hermite_simpson"
    return RobotScales(period, torque, gravity, motion, step, scheme)


def resolved(tr: Transcription, robot: Robot) -> Transcription:
    """``tr`` with every field left ``None`` filled from the scales of ``robot``.

    The step, the scheme and each unset cost weight come from :func:`robot_scales`
    (the weights from the robot's own step, also when ``tr`` sets another one);
    fields given explicitly are kept as given. A fully set ``tr`` is returned as is.
    """
    w = tr.weights
    unset = [name for name in ("q", "v", "tau", "dt", "qf", "vf") if getattr(w, name) is None]
    if tr.dt_goal is not None and tr.scheme is not None and not unset:
        return tr
    scales = robot_scales(robot)
    derived = scales.weights()  # the robot's time scale, whatever step the plan uses
    weights = replace(w, **{name: getattr(derived, name) for name in unset})
    return replace(tr, dt_goal=scales.step if tr.dt_goal is None else tr.dt_goal,
                   scheme=scales.scheme if tr.scheme is None else tr.scheme, weights=weights)
