r"""Time-varying LQR tracking of a planned traverse, phase by phase.

Each phase of a :class:`~monkeybar_pin.ocp.result.trajectory.Trajectory` becomes a
:class:`PhaseReference` (the scheme's own interpolant of the knots, as exact
polynomial pieces) on the planning model rooted at that phase's grip hand. The
dynamics ``xdot = f(x, u) = [v; aba(q, v, S u - D v)]`` are linearised along the
reference with Pinocchio's analytic ABA derivatives (:func:`linearize`), and the
continuous Riccati equation

.. math:: -\dot P = Q + A^T P + P A - P B R^{-1} B^T P, \qquad P(T) = Q_f

is integrated backward over each phase. The control is
``u = u_ff(s) - K(s) (x - x_ref(s))`` with ``K = R^{-1} B^T P`` and ``s`` the time
since the phase began (the controller's clock is re-indexed at every catch).
After the scheduled end ``T`` the reference and the gain are held at their final
values. With ``open_loop=True`` the controller is the feedforward alone.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.schemes import SCHEMES
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import rooted_at


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Angles [rad] wrapped to ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)


def damping_vector(robot: Robot, damping: dict[str, float] | None) -> NDArray[np.float64]:
    """Viscous damping per velocity coordinate [N m s/rad] from a joint-name mapping.

    Raises:
        InvalidParameter: A name is not a moving joint of ``robot``, or a value is < 0.
    """
    out = np.zeros(robot.nv)
    names = [robot.model.names[i] for i in range(1, robot.model.njoints)]
    for name, value in (damping or {}).items():
        if name not in names:
            raise InvalidParameter(f"damping names joint {name!r}; joints are {names}")
        if not float(value) >= 0.0:
            raise InvalidParameter(f"damping of {name!r} must be >= 0 N m s/rad, got {value}")
        out[robot.model.joints[robot.model.getJointId(name)].idx_v] = float(value)
    return out


def dynamics(robot: Robot, x: ArrayLike, u: ArrayLike,
             damping: NDArray[np.float64] | None = None,
             data: pin.Data | None = None) -> NDArray[np.float64]:
    """``xdot = [v; aba(q, v, S u - D v)]`` on numeric Pinocchio.

    Args:
        robot: The rooted model.
        x: State ``[q, v]`` [rad, rad/s].
        u: Actuated torques [N m].
        damping: Viscous damping per velocity coordinate [N m s/rad] (default 0).
        data: Pinocchio data to reuse.

    Returns:
        ``[v, a]`` [rad/s, rad/s^2].
    """
    x = np.asarray(x, dtype=float)
    q, v = x[: robot.nq], x[robot.nq:]
    tau = robot.actuation @ np.asarray(u, dtype=float)
    if damping is not None:
        tau = tau - damping * v
    data = data or robot.model.createData()
    return np.concatenate([v, pin.aba(robot.model, data, q, v, tau)])


def linearize(robot: Robot, x: ArrayLike, u: ArrayLike,
              damping: NDArray[np.float64] | None = None,
              data: pin.Data | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Jacobians ``A = df/dx``, ``B = df/du`` of :func:`dynamics` at ``(x, u)``.

    From ``pinocchio.computeABADerivatives``: ``A = [[0, I], [da/dq, da/dv - M^-1 D]]``,
    ``B = [[0], [M^-1 S]]``.

    Returns:
        ``(A, B)``, shapes ``(2 nv, 2 nv)`` and ``(2 nv, nu)``.
    """
    x = np.asarray(x, dtype=float)
    nq, nv = robot.nq, robot.nv
    q, v = x[:nq], x[nq:]
    tau = robot.actuation @ np.asarray(u, dtype=float)
    if damping is not None:
        tau = tau - damping * v
    data = data or robot.model.createData()
    da_dq, da_dv, minv = pin.computeABADerivatives(robot.model, data, q, v, tau)
    if damping is not None:
        da_dv = da_dv - minv * damping[None, :]
    A = np.zeros((2 * nv, 2 * nv))
    A[:nv, nv:] = np.eye(nv)
    A[nv:, :nv], A[nv:, nv:] = da_dq, da_dv
    B = np.vstack([np.zeros((nv, robot.nu)), minv @ robot.actuation])
    return A, B


@dataclass(frozen=True)
class TrackingWeights:
    """Diagonal LQR weights (state ``[q, v]``, torques ``u``).

    The defaults are written for two joints and one motor; a robot with more joints
    repeats the last angle and the last velocity weight of ``q`` and ``qf``, and the
    last torque weight of ``r`` (:meth:`matrices`).

    Attributes:
        q: State weights, one per state coordinate [1/rad^2, s^2/rad^2].
        r: Torque weights [1/(N m)^2].
        qf: Final state weights of each phase (the catch) [1/rad^2, s^2/rad^2].
        hand: Final weight on the free hand's position error [1/m^2]: adds
            ``hand * J^T J`` to ``Qf``, ``J`` the in-plane hand Jacobian at the catch.

    Raises:
        InvalidParameter: Negative state weights or non-positive torque weights.
    """

    q: tuple[float, ...] = (100.0, 100.0, 1.0, 1.0)
    r: tuple[float, ...] = (0.01,)
    qf: tuple[float, ...] = (100.0, 100.0, 100.0, 100.0)
    hand: float = 1e5

    def __post_init__(self) -> None:
        for name in ("q", "r", "qf"):
            object.__setattr__(self, name, tuple(float(w) for w in getattr(self, name)))
        if min(self.q + self.qf, default=0.0) < 0.0 or len(self.q) != len(self.qf):
            raise InvalidParameter("q and qf must be equally long, with weights >= 0")
        if not self.r or min(self.r) <= 0.0:
            raise InvalidParameter("torque weights r must be > 0")
        if not float(self.hand) >= 0.0:
            raise InvalidParameter(f"hand weight must be >= 0 1/m^2, got {self.hand}")

    def matrices(self, nx: int, nu: int) -> tuple[NDArray[np.float64], ...]:
        """``(Q, R, Qf)`` as diagonal matrices for ``nx`` states and ``nu`` torques.

        Weights written for fewer joints are extended: each half of ``q`` and ``qf``
        (angles, velocities) repeats its last entry, ``r`` its last entry.

        Raises:
            InvalidParameter: More weights than states or torques, or an odd ``q``.
        """
        if len(self.q) > nx or len(self.r) > nu or (len(self.q) != nx and len(self.q) % 2):
            raise InvalidParameter(f"weights need {nx} state and {nu} torque entries, got "
                                   f"{len(self.q)} and {len(self.r)}")

        def states(w: tuple[float, ...]) -> NDArray[np.float64]:
            half, n = len(w) // 2, nx // 2
            return np.r_[w[:half], np.full(n - half, w[half - 1]),
                         w[half:], np.full(n - half, w[-1])]

        r = np.r_[self.r, np.full(nu - len(self.r), self.r[-1])]
        return np.diag(states(self.q)), np.diag(r), np.diag(states(self.qf))


LOW_FINAL_WEIGHTS = TrackingWeights(q=(1e3, 1e3, 10.0, 10.0), qf=(10.0,) * 4, hand=1e3)
"""Weights with low final gains. The default final weights make gains of ~2e4 N m/rad
in the last tens of milliseconds of a swing, which saturate the torque when the state
is uncertain (noisy sensors) or the model is wrong (a recovery swing)."""


@dataclass(frozen=True, eq=False)
class PhaseReference:
    """One phase of the plan as piecewise polynomials of the phase time.

    Attributes:
        robot: The planning model rooted at this phase's grip hand.
        knots: Knot times from 0 (N,) [s].
        coeffs: ``(N - 1, D + 1, nx + nu)`` monomial coefficients of ``[q, v, u]`` in
            ``d = s - knots[k]`` on each interval: the scheme's own interpolant,
            exactly (degree D = 3 for Hermite-Simpson and trapezoidal, 5 for Lobatto).
        target: Target bar relative to the grip bar, plane ``(x, z)`` [m].
    """

    robot: Robot
    knots: NDArray[np.float64]
    coeffs: NDArray[np.float64]
    target: NDArray[np.float64]

    @classmethod
    def from_trajectory(cls, traj: Trajectory, p: int, robot: Robot) -> PhaseReference:
        """Phase ``p`` of ``traj`` on ``robot`` (its rooting of that phase).

        A flight phase is referenced on the floating robot
        (:func:`~monkeybar_pin.tracking.flight_track.floating`), ``x = [q_f, v_f]``.
        """
        from monkeybar_pin.tracking.flight_track import flight_sampler, floating, kinds

        s = traj.phase_slice(p)
        t = traj.time[s]
        grip, target = (int(i) for i in traj.phase_bars[p])
        fly = bool(traj.flight_root.size) and kinds(traj)[p] == "flight"
        return cls.fit(floating(robot) if fly else robot, t, flight_sampler(traj, p) if fly
                       else lambda tk: np.concatenate(traj.sample(tk)[:3]),
                       SCHEMES[traj.scheme].reference_degree,
                       traj.bars[target] - traj.bars[grip])

    @classmethod
    def fit(cls, robot: Robot, t: NDArray[np.float64],
            sample: Callable[[float], NDArray[np.float64]], degree: int,
            target: ArrayLike) -> PhaseReference:
        """Pieces of degree ``degree`` through ``sample(t) = [q, v, u]`` on each knot interval.

        Exact when ``sample`` is itself a polynomial of that degree on each interval.
        """
        fractions = np.arange(1, degree + 2) / (degree + 2)  # interior points fix each piece
        coeffs = []
        for k in range(len(t) - 1):
            d = fractions * (t[k + 1] - t[k])
            vals = [sample(t[k] + dk) for dk in d]
            coeffs.append(np.linalg.solve(np.vander(d, degree + 1, increasing=True),
                                          np.array(vals)))
        return cls(robot, t - t[0], np.array(coeffs), np.asarray(target, dtype=float))

    @property
    def duration(self) -> float:
        """Scheduled phase duration T [s]."""
        return float(self.knots[-1])

    def __call__(self, s: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(x_ref, u_ff)`` at phase time ``s`` [s], held at the ends outside ``[0, T]``."""
        s = min(max(float(s), 0.0), self.duration)
        k = min(int(np.searchsorted(self.knots, s, "right")) - 1, len(self.knots) - 2)
        d = s - self.knots[k]
        y = d ** np.arange(self.coeffs.shape[1]) @ self.coeffs[k]
        nx = self.robot.nq + self.robot.nv
        return y[:nx], y[nx:]


def _riccati(ref: PhaseReference, Q: NDArray[np.float64], R: NDArray[np.float64],
             Qf: NDArray[np.float64], hand: float, dt: float,
             rtol: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Gains ``K`` on a uniform grid of step about ``dt`` over the phase."""
    robot, data, T = ref.robot, ref.robot.model.createData(), ref.duration
    nx = Q.shape[0]
    if hand > 0.0:
        q_end = ref(T)[0][: robot.nq]
        fid = robot.frame_id(robot.free_hand_frame)
        J6 = pin.computeFrameJacobian(robot.model, data, q_end, fid, pin.LOCAL_WORLD_ALIGNED)
        J = np.vstack([robot.plane.horizontal, robot.plane.vertical]) @ J6[:3]
        Qf = Qf.copy()
        Qf[: robot.nq, : robot.nq] += hand * J.T @ J
    Ri = np.linalg.inv(R)

    def ab(s: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        x, u = ref(s)
        return linearize(robot, x, u, data=data)

    def rhs(r: float, p: NDArray[np.float64]) -> NDArray[np.float64]:
        A, B = ab(T - r)  # r = T - s runs forward while s runs backward
        P = p.reshape(nx, nx)
        dP = Q + A.T @ P + P @ A - P @ B @ Ri @ B.T @ P
        return (0.5 * (dP + dP.T)).ravel()

    from scipy.integrate import solve_ivp  # 0.4 s to import: loaded on first use

    sol = solve_ivp(rhs, (0.0, T), Qf.ravel(), method="Radau", rtol=rtol,
                    atol=rtol * max(1.0, float(np.abs(Qf).max())), dense_output=True)
    if not sol.success:
        raise InvalidParameter(f"Riccati sweep failed ({sol.message}); try larger weights r")
    grid = np.linspace(0.0, T, max(2, int(np.ceil(T / dt)) + 1))
    gains = []
    for s in grid:
        _, B = ab(s)
        gains.append(Ri @ B.T @ sol.sol(T - s).reshape(nx, nx))
    return grid, np.array(gains)


@dataclass(frozen=True, eq=False)
class TVLQRController:
    """Phase-by-phase tracking controller of a plan.

    Attributes:
        phases: One :class:`PhaseReference` per phase.
        weights: The LQR weights.
        gain_grids: Per phase, the uniform times [s] of the tabulated gains.
        gains: Per phase, ``K`` at those times ``(n, nu, nx)`` [N m/rad, N m s/rad];
            all zero in open loop.
        open_loop: Feedforward only (``K = 0``).
    """

    phases: tuple[PhaseReference, ...]
    weights: TrackingWeights = field(default_factory=TrackingWeights)
    gain_grids: tuple[NDArray[np.float64], ...] = ()
    gains: tuple[NDArray[np.float64], ...] = ()
    open_loop: bool = False

    @classmethod
    def from_trajectory(cls, traj: Trajectory, weights: TrackingWeights | None = None, *,
                        model: Robot | None = None, open_loop: bool = False,
                        gain_dt: float = 2e-3, rtol: float = 1e-8) -> TVLQRController:
        """Build the references and (unless ``open_loop``) run the Riccati sweeps.

        Args:
            traj: The plan.
            weights: LQR weights (default :class:`TrackingWeights`).
            model: The planning model (source rooting); default ``traj.robot()``.
            open_loop: Feedforward only.
            gain_dt: Spacing of the tabulated gains [s] (linearly interpolated).
            rtol: Relative tolerance of the backward Riccati integration.

        Raises:
            InvalidParameter: Weights of the wrong size, or a failed sweep.
        """
        source = model or traj.robot()
        phases = [PhaseReference.from_trajectory(traj, p, rooted_at(source, traj.grip_hand[p]))
                  for p in range(traj.n_phases)]
        return cls.from_references(tuple(phases), weights, open_loop=open_loop,
                                   gain_dt=gain_dt, rtol=rtol)

    @classmethod
    def from_references(cls, phases: tuple[PhaseReference, ...],
                        weights: TrackingWeights | None = None, *, open_loop: bool = False,
                        gain_dt: float = 2e-3, rtol: float = 1e-8) -> TVLQRController:
        """The controller of given phase references (Riccati sweeps unless ``open_loop``).

        A flight (a floating robot's reference) keeps the running weights but takes the
        final weights of :data:`LOW_FINAL_WEIGHTS` (the catch from flight cannot be
        corrected in its last milliseconds: the default final gains saturate the
        motors), and its free root is weighted only through the catching hand.

        Raises:
            InvalidParameter: Weights of the wrong size, or a failed sweep.
        """
        weights = weights or TrackingWeights()
        grids, gains = [], []
        for ref in phases:  # a flight's states are the floating robot's
            nx, nu = ref.robot.nq + ref.robot.nv, ref.robot.nu
            Q, R, Qf = weights.matrices(nx, nu)
            hand = weights.hand
            if ref.robot.grip_joint not in ref.robot.model.names:  # a flight (floating)
                Qf, hand = LOW_FINAL_WEIGHTS.matrices(nx, nu)[2], LOW_FINAL_WEIGHTS.hand
                root = [0, 1, ref.robot.nq, ref.robot.nq + 1]  # the released hand's x, z:
                Q[root, root] = Qf[root, root] = 0.0          # through the catching hand
            if open_loop:
                grid = np.array([0.0, ref.duration])
                grids.append(grid)
                gains.append(np.zeros((2, nu, nx)))
            else:
                grid, K = _riccati(ref, Q, R, Qf, hand, gain_dt, rtol)
                grids.append(grid)
                gains.append(K)
        return cls(tuple(phases), weights, tuple(grids), tuple(gains), open_loop)

    @property
    def n_phases(self) -> int:
        """Number of phases."""
        return len(self.phases)

    def gain(self, p: int, s: float) -> NDArray[np.float64]:
        """``K`` of phase ``p`` at phase time ``s`` [s] (linear interpolation, held at ends)."""
        grid, K = self.gain_grids[p], self.gains[p]
        pos = min(max(s, 0.0), grid[-1]) / grid[-1] * (len(grid) - 1)
        i = min(int(pos), len(grid) - 2)
        w = pos - i
        return (1.0 - w) * K[i] + w * K[i + 1]

    def control(self, p: int, s: float, x: ArrayLike) -> NDArray[np.float64]:
        """Torque ``u_ff - K (x - x_ref)`` [N m] at phase time ``s`` and measured state ``x``.

        Angle errors are wrapped to ``(-pi, pi]``; the torque is not saturated here
        (the simulator clips it at the plant's limits).
        """
        x_ref, u_ff = self.phases[p](s)
        if self.open_loop:
            return u_ff
        e = np.asarray(x, dtype=float) - x_ref
        robot = self.phases[p].robot
        first = 0 if robot.grip_joint in robot.model.names else 2  # a flight's x, z: metres
        e[first:robot.nq] = wrap_angle(e[first:robot.nq])
        return u_ff - self.gain(p, s) @ e

    def start_state(self, p: int = 0) -> NDArray[np.float64]:
        """Planned state at the start of phase ``p``."""
        return self.phases[p](0.0)[0]


def open_loop_controller(traj: Trajectory, model: Robot | None = None) -> TVLQRController:
    """The plan's feedforward torques alone (no feedback)."""
    return TVLQRController.from_trajectory(traj, model=model, open_loop=True)
