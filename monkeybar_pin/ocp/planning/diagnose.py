"""Why a step cannot be planned: reach, torque, time or joint limits.

When every rung of a phase's retry ladder (:mod:`monkeybar_pin.ocp.planning.retry`) fails,
:func:`relaxed_step` solves the same phase over the widest horizon of the ladder
with the torque limit as a variable: ``|tau_j| <= c_j`` [N m], ``sum_j c_j``
minimised (a large weight over the phase's own cost; the robot's own limits play
no part, so the answer does not depend on them). If a ``c_j`` exceeds its limit,
the diagnosis is torque: the limit was not enough in any attempt, and ``c_j`` is a
torque that suffices (a local optimum of the relaxed problem: an upper bound on the
torque the step needs, not the least; a plan below it may exist, the ladder did not
find one at the limit). If
it does not, the relaxed solution satisfies the real limits and seeds a last
solve of the real phase (a rescue); should that fail too, the active bounds of
the relaxed solution name the reason (the duration window: time; joint limits).
Reach is geometric (:func:`reach_problem`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.guess import goal_configurations, seed_guess, warm_guess
from monkeybar_pin.ocp.planning.horizon import at_bound, max_duration, pendulum_period, widened
from monkeybar_pin.ocp.planning.phase import PhaseResult, build_phase, result_from
from monkeybar_pin.ocp.planning.retry import HORIZON_PERIODS, Attempt
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.ocp.transcription.solve import solve_nlp

RELAXED_WEIGHT = 1e3
"""Weight [1/(N m)] of the torque caps ``sum_j c_j`` in the relaxed problem."""
TORQUE_SLACK = 1e-3
"""A relaxed cap above ``(1 + TORQUE_SLACK)`` times the limit is a torque diagnosis."""


@dataclass(frozen=True)
class Diagnosis:
    """The physical reason a step failed, where one was found.

    Attributes:
        reason: ``"torque"``, ``"reach"``, ``"time"``, ``"joint_limits"`` or ``None``.
        text: One line for the error message.
        needed_torque: Torque per actuated joint with which the relaxed problem found
            a motion [N m]: enough, an upper bound on what the step needs (not the
            least); ``None`` if not solved.
        torque_limits: The robot's limits [N m].
        horizon: Largest duration of the relaxed problem [s], or ``None``.
    """

    reason: str | None
    text: str
    needed_torque: tuple[float, ...] | None = None
    torque_limits: tuple[float, ...] | None = None
    horizon: float | None = None


def widest(spec: PhaseSpec, tr: Transcription) -> PhaseSpec:
    """``spec`` widened to last up to ``HORIZON_PERIODS`` pendulum periods."""
    tr = resolved(tr, spec.robot)
    dt = tr.step if spec.dt_goal is None else spec.dt_goal
    scale = HORIZON_PERIODS * pendulum_period(spec.robot) / max_duration(spec, dt)
    return widened(spec, dt, max(scale, 1.0))


def reach_problem(spec: PhaseSpec, tr: Transcription) -> str | None:
    """Why no catch pose can be held (geometry, joint limits), or ``None``."""
    robot = spec.robot
    try:
        poses = goal_configurations(robot, spec.target)
    except Exception:  # noqa: BLE001  (no IK solution: the bar is not reachable)
        return (f"no arm pose reaches the bar at {spec.target} m from the gripping hand "
                f"(reach {robot.reach:.3f} m)")
    if tr.joint_limits:
        lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
        if not any(np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9) for q in poses):
            return "every catch pose of the bar violates the joint limits"
    return None


def relaxed_step(spec: PhaseSpec, tr: Transcription, solver: SolverOptions,
                 ) -> tuple[NDArray[np.float64], PhaseResult] | None:
    """Solve ``spec`` over the widest horizon with the torque limits as variables.

    Returns:
        The torque each actuated joint needed [N m] and the relaxed solution, or
        ``None`` if the relaxed problem did not converge from any guess.
    """
    ph = widest(spec, tr)
    for kind in ("linear", "noise", "pump"):
        nlp, block = build_phase(ph, tr)
        nu = spec.robot.nu
        caps = nlp.variable("phase0/torque_cap", nu, 1, 0.0, np.inf, 1.0)
        torques = [block.U] + ([block.Um] if block.Um is not None else [])
        for name in ("phase0/u", "phase0/um")[: len(torques)]:
            nlp.set_bounds(name, -np.inf, np.inf)
        for i, u in enumerate(torques):
            cap = ca.repmat(caps.T, u.shape[0], 1)
            nlp.constrain(f"phase0/torque_cap{i}", ca.vec(ca.vertcat(cap - u, cap + u)),
                          0.0, np.inf)
        nlp.minimize(RELAXED_WEIGHT * ca.sum1(caps))
        nlp.structure.append(("relaxed_torque", nu))
        seed_guess(nlp, block, kind, spec.index, goal=goal_configurations(
            spec.robot, spec.target)[0], swings=2)
        try:
            w, report = solve_nlp(nlp, solver, name="relaxed")
        except PlanningFailed:
            continue
        needed = np.asarray(ca.Function("caps", [nlp.problem()["x"]], [caps])(w)).ravel()
        return needed, result_from(nlp, block, w, report, verify=False)
    return None


def rescue(spec: PhaseSpec, tr: Transcription, solver: SolverOptions,
           relaxed: PhaseResult) -> PhaseResult | None:
    """The real phase solved from a relaxed solution that keeps the torque limits."""
    nlp, block = build_phase(relaxed.spec, tr)
    warm_guess(nlp, block, relaxed.warm_start())
    try:
        w, report = solve_nlp(nlp, solver)
    except PlanningFailed:
        return None
    return result_from(nlp, block, w, report, solver.verify)


def diagnose(spec: PhaseSpec, tr: Transcription, solver: SolverOptions,
             relaxed: tuple[NDArray[np.float64], PhaseResult] | None) -> Diagnosis:
    """The reason ``spec`` failed, from geometry and the relaxed solve (see the module)."""
    tr = resolved(tr, spec.robot)
    reach = reach_problem(spec, tr)
    limits = tuple(float(x) for x in spec.robot.torque_limits)
    if reach is not None:
        return Diagnosis("reach", reach, torque_limits=limits)
    if relaxed is None:
        return Diagnosis(None, "even with the torque limit free over "
                         f"{HORIZON_PERIODS:g} pendulum periods the solver found no motion",
                         torque_limits=limits)
    needed, res = relaxed
    horizon = 2 * (res.spec.knots - 1) * float(res.spec.dt_goal or tr.step)
    joints = spec.robot.actuated_joints
    if np.any(needed > np.asarray(limits) * (1 + TORQUE_SLACK)):
        j = int(np.argmax(needed / np.asarray(limits)))
        return Diagnosis("torque", f"the torque limit {limits[j]:.1f} N m at joint "
                         f"{joints[j]!r} was not enough; a motion with at most "
                         f"{needed[j]:.1f} N m there exists (over up to {horizon:.1f} s, "
                         f"{HORIZON_PERIODS:g} pendulum periods): enough, an upper bound "
                         "on the torque needed, not the least",
                         tuple(float(x) for x in needed), limits, horizon)
    if at_bound(res.duration, res.spec, float(res.spec.dt_goal or tr.step)):
        return Diagnosis("time", f"the motion needs more than {horizon:.1f} s "
                         f"({HORIZON_PERIODS:g} pendulum periods)", tuple(needed), limits,
                         horizon)
    lo, hi = spec.robot.model.lowerPositionLimit, spec.robot.model.upperPositionLimit
    if tr.joint_limits and np.any((res.q <= lo + 1e-6) | (res.q >= hi - 1e-6)):
        return Diagnosis("joint_limits", "the motion presses against the joint limits",
                         tuple(needed), limits, horizon)
    return Diagnosis(None, f"a motion within the limits exists (at most {max(needed):.1f} "
                     "N m) but the solver did not converge to it", tuple(needed), limits,
                     horizon)


def diagnosed_failure(spec: PhaseSpec, tr: Transcription, solver: SolverOptions,
                      bars: tuple[int, int], attempts: tuple[Attempt, ...],
                      error: PlanningFailed | None,
                      relaxed: tuple[NDArray[np.float64], PhaseResult] | None,
                      ) -> PlanningFailed:
    """The :class:`PlanningFailed` of a step: its bars, what was tried and the diagnosis."""
    found = diagnose(spec, tr, solver, relaxed)
    status = error.status if error is not None else (
        "Not_Solved" if found.reason == "reach" else "No_Acceptable_Solution")
    stats = dict(error.stats) if error is not None else {}
    stats["diagnosis"] = {"reason": found.reason, "text": found.text,
                          "needed_torque": found.needed_torque,
                          "torque_limits": found.torque_limits, "horizon": found.horizon}
    stats["attempts"] = [a.to_dict() for a in attempts]
    iterate = error.best_iterate if error is not None else None
    return PlanningFailed(status, stats, iterate, step=spec.index, bars=bars,
                          reason=found.reason, diagnosis=found.text,
                          tried=tuple(a.label() for a in attempts), phase=spec)
