r"""State estimation for sampled control: an extended Kalman filter on the hybrid model.

The robot measures ``y = [q, v] + n`` (encoders and noisy rates) at every control
sample. :class:`EKF` predicts with the planning model of the phase (``xdot = f(x, u)``,
one RK4 step over the sample period with the torque it commanded, saturated at the
limits) and corrects with the measurement:

.. math:: F = I + A\,dt + \tfrac12 (A\,dt)^2, \qquad
          P^- = F P F^T + Q_d, \qquad K = P^- (P^- + R)^{-1}

with ``A`` from :func:`~monkeybar_pin.tracking.tvlqr.linearize`, white acceleration
process noise (``Q_d`` its exact discretisation, standing for the model error) and
``R`` the measurement noise. Angle residuals are wrapped. With
``measure_velocity=False`` only the angles are used (``H = [I, 0]``): the encoders are
accurate, the rates noisy, and the model infers the velocity from the angles. At every
catch (a new phase, or the phase clock starting again) the filter is reset: its prior is the
controller's start state of the phase with :attr:`FilterOptions.initial_std`.
:class:`Filtered` puts the filter in front of any controller, and tells a controller
that is :class:`~monkeybar_pin.tracking.protocols.UncertaintyAware` the estimate's
covariance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin._checks import check_fields, check_nonneg, check_positive
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.tracking.protocols import Controller, UncertaintyAware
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
        disturbance_std: Intensity of the random walk of the acceleration
            disturbance states [rad/s^2/sqrt(s)]; 0: no disturbance states.
        disturbance_prior: Standard deviation of the disturbance at a reset [rad/s^2].
        measure_velocity: Correct with the measured velocities too; False: angles only
            (the velocity is inferred through the model).
    """

    period: float = 0.005
    angle_std: float = float(np.deg2rad(1.0))
    velocity_std: float = 0.2
    accel_std: float = 5.0
    initial_std: tuple[float, float] = (float(np.deg2rad(5.0)), 0.1)
    disturbance_std: float = 0.0
    disturbance_prior: float = 1.0
    measure_velocity: bool = True

    def __post_init__(self) -> None:
        check_fields(self, ("period", "angle_std", "velocity_std"), check_positive)
        check_fields(self, ("accel_std", "disturbance_std", "disturbance_prior"), check_nonneg)
        object.__setattr__(self, "initial_std", tuple(float(v) for v in self.initial_std))
        for v in self.initial_std:
            check_positive("FilterOptions", "initial_std", v)


class EKF:
    """Extended Kalman filter of one rooted model, optionally with disturbance states.

    With ``options.disturbance_std > 0`` the state is augmented with one constant
    acceleration disturbance per joint (a random walk), ``vdot = aba(...) + d``,
    which absorbs a systematic model error so that the white process noise can stay
    small.

    Args:
        robot: The planning model rooted at the phase's grip hand.
        options: Noise model.
    """

    def __init__(self, robot: Robot, options: FilterOptions) -> None:
        self.robot, self.opt = robot, options
        self.data = robot.model.createData()
        nq, nv = robot.nq, robot.nv
        self.nx, self.nd = nq + nv, (nv if options.disturbance_std > 0 else 0)
        self.ny = nq + nv if options.measure_velocity else nq
        self.R = np.diag([options.angle_std**2] * nq + [options.velocity_std**2] * nv)[
            : self.ny, : self.ny]
        dt, sa2 = options.period, options.accel_std**2
        n = self.nx + self.nd
        self.Qd = np.zeros((n, n))
        self.Qd[: self.nx, : self.nx] = np.kron(
            np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]) * sa2, np.eye(nv))
        self.Qd[self.nx:, self.nx:] = np.eye(self.nd) * options.disturbance_std**2 * dt
        self.G = np.vstack([0.5 * dt**2 * np.eye(nv), dt * np.eye(nv)])[:, : self.nd]
        self.limits = np.asarray(robot.torque_limits, dtype=float)
        self.z = np.zeros(n)
        self.P = np.eye(n)

    @property
    def x(self) -> NDArray[np.float64]:
        """The state estimate ``[q, v]``."""
        return self.z[: self.nx]

    @property
    def covariance(self) -> NDArray[np.float64]:
        """The covariance of the estimate ``[q, v]`` [rad^2, (rad/s)^2]."""
        return self.P[: self.nx, : self.nx].copy()

    def reset(self, prior: ArrayLike) -> None:
        """Restart from ``prior`` ``[q, v]`` (no disturbance) with the initial deviations."""
        nq, nv = self.robot.nq, self.robot.nv
        sq, sv = self.opt.initial_std
        self.z = np.concatenate([np.asarray(prior, dtype=float), np.zeros(self.nd)])
        self.P = np.diag([sq**2] * nq + [sv**2] * nv
                         + [self.opt.disturbance_prior**2] * self.nd)

    def _f(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        xdot = dynamics(self.robot, x, u, data=self.data)
        if self.nd:
            xdot[self.robot.nq:] += self.z[self.nx:]
        return xdot

    def predict(self, u: ArrayLike) -> None:
        """Propagate over one period under the torque ``u`` [N m] (saturated here)."""
        dt, nx = self.opt.period, self.nx
        uc: NDArray[np.float64] = np.clip(np.asarray(u, dtype=float), -self.limits, self.limits)
        x = self.z[:nx].copy()
        k1 = self._f(x, uc)
        k2 = self._f(x + 0.5 * dt * k1, uc)
        k3 = self._f(x + 0.5 * dt * k2, uc)
        k4 = self._f(x + dt * k3, uc)
        A, _ = linearize(self.robot, x, uc, data=self.data)
        Ad = A * dt
        F = np.eye(nx + self.nd)
        F[:nx, :nx] += Ad + 0.5 * Ad @ Ad
        F[:nx, nx:] = self.G
        self.z[:nx] = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.P = F @ self.P @ F.T + self.Qd

    def update(self, y: ArrayLike) -> NDArray[np.float64]:
        """Correct with the measurement ``y = [q, v]``; returns the estimate ``[q, v]``.

        Without ``measure_velocity`` the velocities of ``y`` are ignored.
        """
        nq, ny = self.robot.nq, self.ny
        r = (np.asarray(y, dtype=float) - self.z[: self.nx])[:ny]
        r[:nq] = wrap_angle(r[:nq])
        S = self.P[:ny, :ny] + self.R
        K = np.linalg.solve(S, self.P[:ny, :]).T
        self.z = self.z + K @ r
        self.z[:nq] = wrap_angle(self.z[:nq])
        IK = np.eye(len(self.z))
        IK[:, :ny] -= K
        self.P = IK @ self.P @ IK.T + K @ self.R @ K.T
        return self.z[: self.nx].copy()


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
        self._aware: UncertaintyAware | None = (
            controller if isinstance(controller, UncertaintyAware) else None)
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
        if self._aware is not None:
            self._aware.observe_covariance(ekf.covariance)
        self._u = np.asarray(self.inner.control(p, s, est), dtype=float)
        return self._u
