"""Independent check of a planned phase: re-integrate it on numeric Pinocchio.

Each interval is integrated from its knot with the planned torque (the scheme's
own torque interpolant) by a tight adaptive integrator (SciPy's DOP853) on
``pinocchio.aba`` (not the symbolic functions the NLP used), and compared with the
next knot.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.ocp.schemes import get_scheme
from monkeybar_pin.ocp.trajectory import Trajectory
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import rooted_at


@dataclass(frozen=True)
class VerificationReport:
    """Result of re-integrating a phase.

    Attributes:
        interval_errors: Per-interval max-norm state error at the interval end
            [rad or rad/s], length N - 1.
        max_state_error: Largest of them.
        hand_error: Distance of the free hand from the target bar at the end [m].
        torque_margin: Smallest ``limit - |tau|`` over knots and midpoints [N m]
            (negative when a limit is violated).
    """

    interval_errors: tuple[float, ...]
    max_state_error: float
    hand_error: float
    torque_margin: float

    def to_dict(self) -> dict[str, object]:
        """JSON-serialisable form."""
        return asdict(self)


def _rhs(robot: Robot, data: pin.Data, tau_of_s):  # noqa: ANN001, ANN202
    nq = robot.nq

    def f(s: float, x: NDArray[np.float64]) -> NDArray[np.float64]:
        tau = robot.actuation @ tau_of_s(s)
        return np.concatenate([x[nq:], pin.aba(robot.model, data, x[:nq], x[nq:], tau)])

    return f


def verify_phase(robot: Robot, scheme: str, q: ArrayLike, v: ArrayLike, tau: ArrayLike,
                 h: ArrayLike, target: ArrayLike, tau_mid: ArrayLike | None = None,
                 rtol: float = 1e-10, atol: float = 1e-10) -> VerificationReport:
    """Re-integrate one phase interval by interval.

    Args:
        robot: The robot rooted at the gripping hand.
        scheme: Collocation scheme name (its torque interpolant is used).
        q: Knot angles, N x nq [rad].
        v: Knot velocities, N x nv [rad/s].
        tau: Knot torques, N x nu [N m].
        h: Interval durations, N - 1 [s].
        target: Target bar relative to the gripping bar, plane (x, z) [m].
        tau_mid: Midpoint torques, (N - 1) x nu [N m] (Hermite-Simpson).
        rtol: Relative tolerance of the integrator.
        atol: Absolute tolerance of the integrator.

    Returns:
        The verification report.
    """
    from scipy.integrate import solve_ivp  # 0.4 s to import: loaded on first use

    sch = get_scheme(scheme)
    q, v, tau = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, v, tau))
    h = np.asarray(h, dtype=float).ravel()
    um = None if tau_mid is None else np.atleast_2d(np.asarray(tau_mid, dtype=float))
    data = robot.model.createData()
    x = np.hstack([q, v])
    errors = []
    for k in range(len(h)):
        u0, u1 = tau[k], tau[k + 1]
        umk = um[k] if um is not None else None
        def tau_of(s: float, u0=u0, u1=u1, umk=umk, hk=h[k]) -> np.ndarray:  # noqa: ANN001
            return sch.torque(s, hk, u0, u1, umk)

        f = _rhs(robot, data, tau_of)
        sol = solve_ivp(f, (0.0, h[k]), x[k], method="DOP853", rtol=rtol, atol=atol)
        errors.append(float(np.max(np.abs(sol.y[:, -1] - x[k + 1]))))
    pin.framesForwardKinematics(robot.model, data, q[-1])
    hand = data.oMf[robot.frame_id(robot.free_hand_frame)].translation
    hand_xz = robot.plane.to_plane(hand)
    hand_error = float(np.linalg.norm(hand_xz - np.asarray(target, dtype=float)))
    torques = np.vstack([tau] + ([um] if um is not None else []))
    margin = float(np.min(np.asarray(robot.torque_limits)[None, :] - np.abs(torques)))
    return VerificationReport(tuple(errors), float(max(errors, default=0.0)), hand_error, margin)


def verify_trajectory(traj: Trajectory) -> list[VerificationReport]:
    """Re-run :func:`verify_phase` on every phase of a saved ``traj``.

    Phase p uses the source robot (from the trajectory's URDF and load options) rooted at the hand
    that grips in that phase.

    Returns:
        One :class:`VerificationReport` per phase.
    """
    source = traj.robot()
    scheme = get_scheme(traj.scheme)
    reports = []
    for p in range(traj.n_phases):
        robot = rooted_at(source, traj.grip_hand[p])
        s = traj.phase_slice(p)
        grip, target = (int(i) for i in traj.phase_bars[p])
        mid = traj.tau_mid[s][:-1] if scheme.uses_midpoint else None
        reports.append(verify_phase(robot, traj.scheme, traj.q[s], traj.v[s], traj.tau[s],
                                    np.diff(traj.time[s]), traj.bars[target] - traj.bars[grip],
                                    mid))
    return reports
