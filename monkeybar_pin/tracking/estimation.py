r"""State estimation for sampled control: an extended Kalman filter on the hybrid model.

The robot measures ``y = [q, v] + n`` (encoders and noisy rates) at every control
sample. :class:`EKF` predicts with the planning model of the phase (``xdot = f(x, u)``,
one RK4 step over the sample period with the torque it commanded, saturated at the
limits) and corrects with the measurement:

.. math:: F = I + A\,dt + \tfrac12 (A\,dt)^2, \qquad
          P^- = F P F^T + Q_d, \qquad K = P^- (P^- + R)^{-1}

with ``A`` from :func:`~monkeybar_pin.tracking.tvlqr.linearize`, white acceleration
process noise (``Q_d`` its exact discretisation, standing for the model error) and
``R`` the measurement noise. Angle residuals are wrapped. At every catch (a new phase,
or the phase clock starting again) the filter is reset: its prior is the
controller's start state of the phase with :attr:`FilterOptions.initial_std`.
:class:`Filtered` puts the filter in front of any controller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin._checks import check_fields, check_nonneg, check_positive
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.tracking.protocols import Controller
from monkeybar_pin.tracking.tvlqr import dynamics, linearize, wrap_angle


@dataclass(frozen=True)
class FilterOptions:
    """Noise model of the extended Kalman filter.

    Attributes:
        period: Sample period [s] (the simulator's ``control_dt``).
        angle_std: Standard deviation of the measured angles [rad].
        velocity_std: Standard deviation of the measured velocities [rad/s].
        accel_std: Standard deviation of the white acceleration process noise
            [rad/s^2] (model error).
        initial_std: ``(angle [rad], velocity [rad/s])`` standard deviations of the
            prior at the start of a phase.
    """

    period: float = 0.005
    angle_std: float = float(np.deg2rad(1.0))
    velocity_std: float = 0.2
    accel_std: float = 5.0
    initial_std: tuple[float, float] = (float(np.deg2rad(5.0)), 0.1)

    def __post_init__(self) -> None:
        check_fields(self, ("period", "angle_std", "velocity_std"), check_positive)
        check_fields(self, ("accel_std",), check_nonneg)
        object.__setattr__(self, "initial_std", tuple(float(v) for v in self.initial_std))
        for v in self.initial_std:
            check_positive("FilterOptions", "initial_std", v)


class EKF:
    """Extended Kalman filter of one rooted model.

    Args:
        robot: The planning model rooted at the phase's grip hand.
        options: Noise model.
    """

    def __init__(self, robot: Robot, options: FilterOptions) -> None:
        self.robot, self.opt = robot, options
        self.data = robot.model.createData()
        nq, nv = robot.nq, robot.nv
        self.R = np.diag([options.angle_std**2] * nq + [options.velocity_std**2] * nv)
        dt, sa2 = options.period, options.accel_std**2
        self.Qd = np.kron(np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]) * sa2,
                          np.eye(nv))
        self.limits = np.asarray(robot.torque_limits, dtype=float)
        self.x = np.zeros(nq + nv)
        self.P = np.eye(nq + nv)

    def reset(self, prior: ArrayLike) -> None:
        """Restart from ``prior`` ``[q, v]`` with the options' initial deviations."""
        nq, nv = self.robot.nq, self.robot.nv
        sq, sv = self.opt.initial_std
        self.x = np.asarray(prior, dtype=float).copy()
        self.P = np.diag([sq**2] * nq + [sv**2] * nv)

    def predict(self, u: ArrayLike) -> None:
        """Propagate over one period under the torque ``u`` [N m] (saturated here)."""
        dt = self.opt.period
        u = np.clip(np.asarray(u, dtype=float), -self.limits, self.limits)
        x, data = self.x, self.data
        k1 = dynamics(self.robot, x, u, data=data)
        k2 = dynamics(self.robot, x + 0.5 * dt * k1, u, data=data)
        k3 = dynamics(self.robot, x + 0.5 * dt * k2, u, data=data)
        k4 = dynamics(self.robot, x + dt * k3, u, data=data)
        A, _ = linearize(self.robot, x, u, data=data)
        Ad = A * dt
        F = np.eye(len(x)) + Ad + 0.5 * Ad @ Ad
        self.x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.P = F @ self.P @ F.T + self.Qd

    def update(self, y: ArrayLike) -> NDArray[np.float64]:
        """Correct with the measurement ``y = [q, v]``; returns the estimate."""
        nq = self.robot.nq
        r = np.asarray(y, dtype=float) - self.x
        r[:nq] = wrap_angle(r[:nq])
        S = self.P + self.R
        K = np.linalg.solve(S.T, self.P.T).T
        self.x = self.x + K @ r
        self.x[:nq] = wrap_angle(self.x[:nq])
        IK = np.eye(len(r)) - K
        self.P = IK @ self.P @ IK.T + K @ self.R @ K.T
        return self.x.copy()


class Filtered:
    """A controller fed by an :class:`EKF` of each phase instead of the raw measurement.

    Needs sampled control (``SimOptions.control_dt`` equal to ``options.period``): it
    predicts one period between calls.

    Args:
        controller: The controller behind the filter.
        robots: The planning model of each phase (rooted at its grip hand).
        options: Noise model and period.
    """

    def __init__(self, controller: Controller, robots: tuple[Robot, ...],
                 options: FilterOptions) -> None:
        self.inner, self.options = controller, options
        self.filters = [EKF(r, options) for r in robots]
        self._phase, self._s = -1, np.inf
        self._u: NDArray[np.float64] | None = None

    @property
    def n_phases(self) -> int:
        """Number of phases (the inner controller's)."""
        return self.inner.n_phases

    def start_state(self, p: int = 0) -> NDArray[np.float64]:
        """The inner controller's start state of phase ``p``."""
        return self.inner.start_state(p)

    def control(self, p: int, s: float, x: ArrayLike) -> NDArray[np.float64]:
        """Torque [N m] of the inner controller at the filtered estimate of ``x``."""
        ekf = self.filters[p]
        if p != self._phase or s <= self._s:
            ekf.reset(self.inner.start_state(p))
        elif self._u is not None:
            ekf.predict(self._u)
        est = ekf.update(x)
        self._phase, self._s = p, s
        self._u = np.asarray(self.inner.control(p, s, est), dtype=float)
        return self._u
