"""Independent check of a planned phase: re-integrate it on numeric Pinocchio.

Each interval is integrated from its knot with the planned torque (the scheme's
own torque interpolant) by a tight adaptive integrator (Dormand-Prince 5(4),
:mod:`~monkeybar_pin.ocp.result.ode`) on
``pinocchio.aba`` (not the symbolic functions the NLP used), and compared with the
next knot (:func:`~monkeybar_pin.ocp.result.reintegrate.reintegrate`, every interval
of a phase in one run).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin.ocp.result.flight_verify import free_hand_xz, reintegrate_flight
from monkeybar_pin.ocp.result.path_check import (  # noqa: F401 - re-exported
    PATH_SAMPLE,
    PathReport,
    catch_offset,
    hand_target,
    path_ratios,
    phase_arrays,
    reintegrated_samples,
    verify_path,
)
from monkeybar_pin.ocp.result.reintegrate import reintegrate
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.schemes import get_scheme
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import rooted_at

DEFAULT_TOLERANCE = 1e-3
"""Default verification tolerance on the per-interval state error [rad, rad/s]
(:attr:`~monkeybar_pin.ocp.planning.graph.TraverseSpec.max_state_error`); the one bound the
planner, ``monkeybar verify``, sweeps, co-design and the study scripts hold a plan to."""

HAND_TOLERANCE = 1e-6
"""Largest distance of the free hand from its target bar at a catch, per metre of
the robot's reach [m/m]: the catch is an equality constraint of the NLP, met to the
solver's tolerance."""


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
        path_ratios: Per interval, the worst signed violation of the phase's path
            terms on the re-integrated motion over its tolerance (negative inside the
            bounds; above 1 the phase is refined, :func:`path_ratios`); empty without
            path terms.
    """

    interval_errors: tuple[float, ...]
    max_state_error: float
    hand_error: float
    torque_margin: float
    path_ratios: tuple[float, ...] = ()

    @property
    def path_violated(self) -> bool:
        """Whether a path term is violated (beyond its tolerance) in some interval."""
        return max(self.path_ratios, default=0.0) > 1.0

    def to_dict(self) -> dict[str, object]:
        """JSON-serialisable form (``path_ratios`` only when there are path terms)."""
        out = asdict(self)
        if not self.path_ratios:
            del out["path_ratios"]
        return out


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
    q, v, tau, h, um = phase_arrays(q, v, tau, h, tau_mid)
    x = np.hstack([q, v])
    errors = reintegrate(robot.model, np.asarray(robot.actuation, dtype=float), get_scheme(scheme),
                         x, tau, h, um, rtol, atol).errors(x)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q[-1])
    hand = data.oMf[robot.frame_id(robot.free_hand_frame)].translation
    hand_xz = robot.plane.to_plane(hand)
    hand_error = float(np.linalg.norm(hand_xz - np.asarray(target, dtype=float)))
    torques = np.vstack([tau] + ([um] if um is not None else []))
    margin = float(np.min(np.asarray(robot.torque_limits)[None, :] - np.abs(torques)))
    return VerificationReport(tuple(errors), float(max(errors, default=0.0)), hand_error, margin)


def with_path_ratios(report: VerificationReport, spec: Any, scheme: str,
                     arr: dict[str, Any]) -> VerificationReport:
    """``report`` with the per-interval path-term violations of the phase (:func:`path_ratios`).

    Unchanged for a phase without path terms.
    """
    ratios = path_ratios(spec, scheme, arr["q"], arr["v"], arr["tau"], arr["h"], arr["tau_mid"])
    return replace(report, path_ratios=ratios) if ratios else report


def path_excess(report: VerificationReport) -> NDArray[np.float64]:
    """Per interval, the path terms' share of the refinement error, in units of its target.

    Mesh refinement reads ``target * excess`` as an interval error. When a path term
    is violated somewhere in the phase (a ratio above 1), the violated intervals get
    their ratio (split by their own violation) and every other interval where a path
    term comes within its tolerance of its bound (active, ratio >= -1) just above 1
    (split in two): a bound held only at the nodes is exceeded between them along the
    whole active stretch, not only where it was seen. Without a violation: 0 (the
    mesh is refined by the state error alone, as without path terms).
    """
    r = np.asarray(report.path_ratios or np.full(len(report.interval_errors), -np.inf),
                   dtype=float)
    if not np.any(r > 1.0):
        return np.zeros(len(r))
    return np.where(r > 1.0, r, np.where(r >= -1.0, 1.0 + 1e-9, 0.0))


def verify_flight(robot: Robot, scheme: str, q: ArrayLike, v: ArrayLike, tau: ArrayLike,
                  h: ArrayLike, target: ArrayLike, tau_mid: ArrayLike | None = None,
                  ) -> VerificationReport:
    """Re-integrate a flight interval by interval on the free planar root model.

    Args:
        robot: The robot rooted at the hand that released.
        scheme: Collocation scheme name.
        q: Free-root knot configurations ``[x, z, angles]``, N x (nq + 2).
        v: Free-root knot velocities, N x (nv + 2).
        tau: Knot torques, N x nu [N m].
        h: Steps, N - 1 [s].
        target: Target bar relative to the release bar (x, z) [m].
        tau_mid: Midpoint torques or ``None``.

    Returns:
        The report; ``hand_error`` is the free hand's distance from the target at
        the end [m].
    """
    errors, _ = reintegrate_flight(robot, scheme, q, v, tau, h, tau_mid)
    end = np.atleast_2d(np.asarray(q, dtype=float))[-1]
    hand_error = float(np.linalg.norm(free_hand_xz(robot, end) - np.asarray(target, dtype=float)))
    torques = np.vstack([np.atleast_2d(tau)] + ([np.atleast_2d(tau_mid)]
                                                 if tau_mid is not None else []))
    margin = float(np.min(np.asarray(robot.torque_limits)[None, :] - np.abs(torques)))
    return VerificationReport(tuple(errors), float(max(errors, default=0.0)), hand_error, margin)


def verify_trajectory(traj: Trajectory) -> list[VerificationReport]:
    """Re-run :func:`verify_phase` on every phase of a saved ``traj``.

    Phase p uses the source robot (from the trajectory's URDF and load options) rooted at the hand
    that grips in that phase. A flight phase (finite :attr:`Trajectory.flight_root`) is
    re-integrated on the free planar root model (:func:`verify_flight`); the swing
    before it ends in a release, not a catch, so its hand error is 0.

    Returns:
        One :class:`VerificationReport` per phase.
    """
    source = traj.robot()
    scheme = get_scheme(traj.scheme)
    boxed = _boxed_phases(traj)
    root = traj.flight_root
    fly = [bool(root.size) and bool(np.isfinite(root[traj.phase_slice(p), 0]).all())
           for p in range(traj.n_phases)]
    reports = []
    for p in range(traj.n_phases):
        robot = rooted_at(source, traj.grip_hand[p])
        s = traj.phase_slice(p)
        grip, target = (int(i) for i in traj.phase_bars[p])
        mid = traj.tau_mid[s][:-1] if scheme.uses_midpoint else None
        if fly[p]:
            offset = traj.bars[target] - traj.bars[grip]
            reports.append(verify_flight(robot, traj.scheme, np.hstack([root[s, :2], traj.q[s]]),
                                         np.hstack([root[s, 2:4], traj.v[s]]), traj.tau[s],
                                         np.diff(traj.time[s]), offset, mid))
            continue
        # After a catch box on position the phase grips where the hand caught.
        grip_xz = (source.plane.to_plane(traj.frames[traj.grip_hand[p]][s][0])
                   if p - 1 in boxed else traj.bars[grip])
        rep = verify_phase(robot, traj.scheme, traj.q[s], traj.v[s], traj.tau[s],
                           np.diff(traj.time[s]), traj.bars[target] - grip_xz, mid)
        if p in boxed or (p + 1 < len(fly) and fly[p + 1]):
            # a catch box on position (the hand need not end on the bar), or a release
            rep = replace(rep, hand_error=0.0)
        reports.append(rep)
    return reports


def _boxed_phases(traj: Trajectory) -> set[int]:
    """Phases whose catch a ``"grip"`` term (a box on position) replaced, from the record."""
    out: set[int] = set()
    for t in (traj.scenario or {}).get("terms") or []:
        if isinstance(t, dict) and t.get("kind") == "grip":
            phases = t.get("phases")
            out |= set(range(traj.n_phases)) if phases is None else {int(p) for p in phases}
    return out


@dataclass(frozen=True)
class Verdict:
    """Whether a plan's re-integration passes its tolerances, and where it is worst.

    Attributes:
        verified: Every phase's state error is at most ``tolerance`` and its hand
            error at most ``hand_tolerance``.
        tolerance: State-error tolerance [rad, rad/s].
        hand_tolerance: Hand-error tolerance [m].
        worst_phase: Phase with the largest state error (``None`` without phases).
        worst_interval: Its worst interval.
        worst_error: That interval's error [rad, rad/s].
        message: One line: what failed and where ("" when verified).
    """

    verified: bool
    tolerance: float
    hand_tolerance: float
    worst_phase: int | None
    worst_interval: int | None
    worst_error: float
    message: str

    def to_dict(self) -> dict[str, object]:
        """JSON-serialisable form."""
        return asdict(self)


def hand_tolerance(reach: float) -> float:
    """Hand-error tolerance [m] of a robot of ``reach`` [m] (:data:`HAND_TOLERANCE`)."""
    return HAND_TOLERANCE * reach


def judge(reports: Sequence[VerificationReport], tolerance: float, reach: float,
          phase_bars: Sequence[tuple[int, int]] | None = None) -> Verdict:
    """The verdict on a plan's phases against ``tolerance`` [rad, rad/s].

    Args:
        reports: One report per phase.
        tolerance: Largest allowed per-interval state error.
        reach: The robot's reach [m] (scales the hand tolerance).
        phase_bars: ``(grip, target)`` bars per phase, for the message.

    Returns:
        The verdict; a plan with no phase is not verified.
    """
    hand_tol = hand_tolerance(reach)
    if not reports:
        return Verdict(False, tolerance, hand_tol, None, None, float("nan"), "no phase")
    worst = max(range(len(reports)), key=lambda p: reports[p].max_state_error)
    errs = reports[worst].interval_errors
    k = int(np.argmax(errs)) if errs else None
    err = reports[worst].max_state_error
    bad_state = [p for p, r in enumerate(reports) if not r.max_state_error <= tolerance]
    bad_hand = [p for p, r in enumerate(reports) if not r.hand_error <= hand_tol]
    parts = []
    if bad_state:
        bars = "" if phase_bars is None else \
            f" (bar {phase_bars[worst][0]} -> {phase_bars[worst][1]})"
        parts.append(f"phase {worst}{bars} re-integrates with a state error of {err:.3g} "
                     f"at interval {k}, above the tolerance {tolerance:g}"
                     + (f" ({len(bad_state)} of {len(reports)} phases above it)"
                        if len(bad_state) > 1 else ""))
    if bad_hand:
        h = max(bad_hand, key=lambda p: reports[p].hand_error)
        parts.append(f"phase {h} ends {reports[h].hand_error:.3g} m from its bar "
                     f"(tolerance {hand_tol:.3g} m)")
    return Verdict(not parts, tolerance, hand_tol, worst, k, err, "; ".join(parts))
