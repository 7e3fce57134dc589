"""Table values of the studies, computed from saved results alone.

All metrics of a traverse come from the saved :class:`Trajectory` (:func:`traverse_metrics`)
and those of the cost study from its records (:func:`summarize_costs`), so a table can be
checked against the ``.npz`` files and ``cost_study.json``.
"""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import Robot

STRAIGHT_ARMS = 0.35
"""|theta2| below which the arms count as straight (single-pendulum-like) [rad] (20 deg)."""

BEST_BASIN = 0.01
"""Relative objective gap within which a converged solve counts as the best one found."""


def _phase_effort(t: NDArray[np.float64], tau: NDArray[np.float64],
                  tau_mid: NDArray[np.float64], scheme: str) -> float:
    h = np.diff(t)
    sq = np.sum(tau**2, axis=1)
    if scheme != "trapezoidal":  # Simpson's rule on the quadratic torque
        mid = np.sum(tau_mid[:-1] ** 2, axis=1)
        return float(np.sum(h / 6 * (sq[:-1] + 4 * mid + sq[1:])))
    return float(np.sum(h / 2 * (sq[:-1] + sq[1:])))


def _time_fraction(t: NDArray[np.float64], flag: NDArray[np.float64]) -> float:
    """Trapezoidal time average of ``flag`` (0/1 or any value) over the knots ``t``."""
    h = np.diff(t)
    return float(np.sum(h * 0.5 * (flag[:-1] + flag[1:])) / np.sum(h))


def traverse_metrics(traj: Trajectory) -> dict[str, float]:
    """Table values of one traverse, from the trajectory's arrays and stats only.

    Returns:
        ``peak_theta1``, ``peak_theta2``: largest |angle| over the knots of every
        phase, in each phase's own rooting (theta1 the gripping arm from the
        downward vertical, theta2 the shoulder) [rad]; ``turn_theta1``: largest
        |theta1| at a knot where theta1 turns back (a swing amplitude, not a catch
        pose; nan if theta1 never turns) [rad]; ``mean_theta1``,
        ``mean_theta2``: time means of |angle| (trapezoidal) [rad]; ``theta2_travel``: total
        variation of theta2 within phases [rad]; ``peak_torque``: largest |tau|
        at knots and Hermite-Simpson midpoints [N m]; ``effort``: the scheme's
        quadrature of int tau^2 dt [N^2 m^2 s]; ``duration`` [s];
        ``swingup_straight``: fraction of the first phase's time with
        |theta2| < :data:`STRAIGHT_ARMS`; ``swingup_mean_theta2``: time mean of
        |theta2| over the first phase [rad]; ``ipopt_time``: IPOPT wall time of
        every solve (including graph-mode seeding) [s]; ``wall_time``: the whole
        :func:`plan_traverse` call [s]; ``iterations``; ``state_error``: largest
        re-integration state error.
    """
    effort, travel, abs_int, turn_peak = 0.0, 0.0, np.zeros(2), float("nan")
    for p in range(traj.n_phases):
        s = traj.phase_slice(p)
        th1 = traj.q[s, 0]
        d = np.diff(th1)
        turns = np.flatnonzero(d[:-1] * d[1:] < 0) + 1
        if turns.size:
            turn_peak = float(np.nanmax([turn_peak, *np.abs(th1[turns])]))
        effort += _phase_effort(traj.time[s], traj.tau[s], traj.tau_mid[s], traj.scheme)
        travel += float(np.sum(np.abs(np.diff(traj.q[s, 1]))))
        for j in range(2):
            abs_int[j] += _time_fraction(traj.time[s], np.abs(traj.q[s, j])) * (
                traj.time[s.stop - 1] - traj.time[s.start])
    s0 = traj.phase_slice(0)
    t0, th2 = traj.time[s0], np.abs(traj.q[s0, 1])
    peak_tau = float(np.nanmax(np.abs(np.concatenate([traj.tau.ravel(), traj.tau_mid.ravel()]))))
    st = traj.stats
    return {"peak_theta1": float(np.max(np.abs(traj.q[:, 0]))),
            "peak_theta2": float(np.max(np.abs(traj.q[:, 1]))),
            "turn_theta1": turn_peak,
            "mean_theta1": float(abs_int[0] / traj.duration),
            "mean_theta2": float(abs_int[1] / traj.duration),
            "theta2_travel": travel, "peak_torque": peak_tau, "effort": effort,
            "duration": traj.duration,
            "swingup_straight": _time_fraction(t0, (th2 < STRAIGHT_ARMS).astype(float)),
            "swingup_mean_theta2": _time_fraction(t0, th2),
            "ipopt_time": float(st["solve_time"] + st.get("seed_solve_time", 0.0)),
            "wall_time": float(st["wall_time"]), "iterations": float(st["iterations"]),
            "state_error": float(traj.verification["max_state_error"])}


def summarize_costs(records: Sequence[dict[str, Any]], by: Sequence[str]) -> list[dict[str, Any]]:
    """Aggregate cost-study records grouped by the keys ``by`` (first-seen order).

    Per group: ``seeds``, ``converged``, ``rate``, ``median_iterations`` and
    ``median_solve_ms`` over converged solves, ``median_build_ms`` over all,
    ``best_rate``: converged solves within :data:`BEST_BASIN` of the best objective
    of their (cost, scheme, case), over all seeds; ``failures``: status counts.
    """
    best: dict[tuple[str, str, str], float] = {}
    for r in records:
        if r["converged"]:
            k = (r["cost"], r["scheme"], r["case"])
            best[k] = min(best.get(k, np.inf), r["objective"])
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault(tuple(r[b] for b in by), []).append(r)
    out = []
    for key, rs in groups.items():
        ok = [r for r in rs if r["converged"]]
        near = [r for r in ok if r["objective"] - best[(r["cost"], r["scheme"], r["case"])]
                <= BEST_BASIN * max(abs(best[(r["cost"], r["scheme"], r["case"])]), 1e-12)]
        fails = Counter(r["status"] for r in rs if not r["converged"])
        out.append(dict(zip(by, key, strict=True)) | {
            "seeds": len(rs), "converged": len(ok), "rate": len(ok) / len(rs),
            "median_iterations": statistics.median(r["iterations"] for r in ok) if ok else None,
            "median_solve_ms": 1e3 * statistics.median(r["solve_time"] for r in ok) if ok else None,
            "median_build_ms": 1e3 * statistics.median(r["build_time"] for r in rs),
            "best_rate": len(near) / len(rs),
            "failures": ", ".join(f"{s} x{n}" for s, n in sorted(fails.items())) or "none"})
    return out


def locked_pendulum_period(robot: Robot) -> float:
    r"""Small-oscillation period of the robot with straight arms (theta2 locked at 0) [s].

    ``T = 2 pi sqrt(M_11(0) / k)``, with ``M_11`` the grip-axis inertia from
    Pinocchio's CRBA and ``k = d g_1 / d theta1`` at the dead hang (central difference).
    """
    import pinocchio as pin

    model, data = robot.model, robot.model.createData()
    q0 = np.zeros(robot.nq)
    m11 = float(pin.crba(model, data, q0)[0, 0])
    eps = 1e-6
    dq = np.zeros(robot.nq)
    dq[0] = eps
    k = float((pin.computeGeneralizedGravity(model, data, q0 + dq)[0]
               - pin.computeGeneralizedGravity(model, data, q0 - dq)[0]) / (2 * eps))
    return float(2 * np.pi * np.sqrt(m11 / k))


def swingup_half_periods(traj: Trajectory) -> list[float]:
    """Times between successive extremes of theta1 in the swing-up (first phase) [s].

    Extremes are knots where theta1 changes direction (knot resolution, 25-100 ms).
    """
    s = traj.phase_slice(0)
    t, th = traj.time[s], traj.q[s, 0]
    d = np.diff(th)
    turns = [k + 1 for k in range(len(d) - 1) if d[k] * d[k + 1] < 0]
    return [float(b - a) for a, b in zip(t[turns][:-1], t[turns][1:], strict=True)]
