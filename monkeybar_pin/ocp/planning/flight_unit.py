"""A ricochetal step as one NLP: the swing that ends in a release, then the flight.

The swing (a :class:`~monkeybar_pin.ocp.transcription.dircol.PhaseSpec` with ``release=True``, its
start fixed) and the flight (:class:`~monkeybar_pin.ocp.transcription.flight.FlightSpec`) are
transcribed together; the :class:`~monkeybar_pin.ocp.transcription.flight_edges.ReleaseEdge`
links the swing's end to the flight's start, the arm tension is kept ``>= 0`` at
every knot of the swing, and the flight ends with the free hand on the target bar
(the catch's impulse optionally bounded). :func:`solve_unit` solves it from a
guess built from the robot's own catch poses and re-plans both phases on refined
meshes until both re-integrate within the tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.guess import WarmStart, goal_configuration, warm_guess
from monkeybar_pin.ocp.planning.phase import PhaseResult, combined, remesh, resample, result_from
from monkeybar_pin.ocp.result.flight_result import FlightResult, flight_result
from monkeybar_pin.ocp.result.flight_verify import free_hand_xz, grip_forces
from monkeybar_pin.ocp.result.verify import reintegrated_samples
from monkeybar_pin.ocp.transcription.dircol import PhaseBlock, PhaseSpec, add_phase, nominal_steps
from monkeybar_pin.ocp.transcription.flight import (
    FlightBlock,
    FlightSpec,
    add_flight,
    flight_nominal_steps,
)
from monkeybar_pin.ocp.transcription.flight_edges import FlightCatch, ReleaseEdge
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.ocp.transcription.solve import SolveReport, solve_nlp
from monkeybar_pin.robot.dynamics import weight

RELEASE_REACHES = (0.9, 0.75, 0.97)
"""The guesses' release poses reach towards the target bar these fractions of the
reach, tried in order until one solve converges."""
TENSION_MARGIN = 1e-2
"""The NLP keeps the arm tension at least this fraction of the robot's weight [N/N] at
every knot and inner node of the swing before a release, so that the re-integrated
motion between them (checked against :data:`TENSION_TOLERANCE`) still pulls."""
TENSION_TOLERANCE = 1e-9
"""Arm tension tolerated below zero on the re-integrated swing, per newton of the
robot's weight [N/N]: round-off only."""


@dataclass(frozen=True, eq=False)
class UnitResult:
    """A solved ricochetal step.

    Attributes:
        swing: The swing that ends in the release.
        flight: The flight.
        report: The solve's report (all solves of the step counted).
        min_tension: Smallest arm tension on the re-integrated swing [N].
        tension_tolerance: The tension tolerated below zero [N].
        impulse: The catch's impulse on the hand (horizontal, vertical) [N s].
        catch: The catch from flight that ends the step.
        rounds: Mesh refinement rounds of the step.
    """

    swing: PhaseResult
    flight: FlightResult
    report: SolveReport
    min_tension: float
    tension_tolerance: float
    impulse: NDArray[np.float64]
    catch: FlightCatch
    rounds: int = 0

    @property
    def pulls(self) -> bool:
        """Whether the hand pulls on the bar (tension >= 0) until the release."""
        return self.min_tension >= -self.tension_tolerance


def link_release(nlp: NLP, sb: PhaseBlock, fb: FlightBlock, name: str = "release") -> None:
    """Start the flight ``fb`` from the end of the swing ``sb``; keep the arm pulling.

    The arm tension over the robot's weight is kept at least :data:`TENSION_MARGIN` at
    every knot and inner collocation node of the swing.
    """
    robot = sb.spec.robot
    release = ReleaseEdge(robot)
    nq = robot.nq
    qf0, vf0 = release.apply(sb.X[-1, :nq].T, sb.X[-1, nq:].T)
    nlp.constrain(name, fb.X[0, :].T - ca.vertcat(qf0, vf0))
    theta = nlp.parameter(f"{name}/theta", release.theta_size, 1, release.link_parameters())
    load = weight(robot)
    points = [(sb.X, sb.A)] + ([(sb.Xm, sb.Am)] if sb.Xm is not None and sb.Am is not None
                               else [])
    points += list(zip(sb.Z, sb.Az, strict=True))
    for j, (Xs, As) in enumerate(points):  # knots, then the scheme's inner nodes
        tension = release.tension_function().map(Xs.shape[0])(Xs[:, :nq].T, Xs[:, nq:].T,
                                                               As.T, theta)
        nlp.constrain(f"{name}/tension{j}", tension.T / load, TENSION_MARGIN, np.inf)


def build_unit(swing: PhaseSpec, flight: FlightSpec, tr: Transcription,
               catch: FlightCatch) -> tuple[NLP, PhaseBlock, FlightBlock]:
    """Transcribe a ricochetal step (no solve)."""
    nlp = NLP()
    sb = add_phase(nlp, swing, tr, "phase0")
    fb = add_flight(nlp, flight, tr, "flight0")
    link_release(nlp, sb, fb)
    if catch.max_impulse is not None:
        nqf = flight.nq
        theta = nlp.parameter("catch/theta", catch.theta_size, 1, catch.link_parameters())
        impulse = catch.casadi_function()(fb.X[-1, :nqf].T, fb.X[-1, nqf:].T, theta)[2]
        nlp.constrain("catch/impulse", catch.max_impulse**2 - ca.sumsqr(impulse), 0.0, np.inf)
    return nlp, sb, fb


def unit_guess(swing: PhaseSpec, flight: FlightSpec, tr: Transcription,
               fraction: float = RELEASE_REACHES[0]) -> tuple[WarmStart, WarmStart]:
    """Straight-line guesses: to a pose reaching towards the target, then a glide to it.

    The swing goes from its start to the catch pose that puts the free hand
    ``fraction`` of the reach towards the target; the flight keeps that
    pose and carries the robot (at constant velocity) until the free hand is on the
    target bar.
    """
    robot = swing.robot
    assert swing.start is not None
    q0 = swing.start[0]
    target = np.asarray(flight.target, dtype=float)
    aim = fraction * robot.reach * target / np.linalg.norm(target)
    q_rel = goal_configuration(robot, aim)
    q_rel = q_rel + 2 * np.pi * np.round((q0 - q_rel) / (2 * np.pi))
    ts = nominal_steps(swing, tr)
    n = swing.knots
    s = np.linspace(0.0, 1.0, n)[:, None]
    qs = q0 + s * (q_rel - q0)
    xs = np.hstack([qs, np.repeat(((q_rel - q0) / ts.sum())[None], n, 0)])
    xs[0] = np.concatenate(swing.start)
    tf = flight_nominal_steps(flight, tr)
    m = flight.knots
    qf_start = np.concatenate([[0.0, 0.0], q_rel])
    shift = target - free_hand_xz(robot, qf_start)
    r = np.linspace(0.0, 1.0, m)[:, None]
    root = r * shift[None, :]
    xf = np.hstack([root, np.repeat(q_rel[None], m, 0),
                    np.repeat(np.concatenate([shift / tf.sum(), np.zeros(robot.nv)])[None], m, 0)])
    zeros = lambda k: np.zeros((k, robot.nu))  # noqa: E731
    return (WarmStart(xs, zeros(n), zeros(n - 1), ts),
            WarmStart(xf, zeros(m), zeros(m - 1), tf))


def _flight_guess(nlp: NLP, block: FlightBlock, warm: WarmStart) -> None:
    p = block.prefix
    nlp.set_guess(f"{p}/x", warm.x)
    nlp.set_guess(f"{p}/u", warm.u)
    if block.Um is not None and warm.um is not None:
        nlp.set_guess(f"{p}/um", warm.um)
    if warm.h is not None:
        nlp.set_guess(f"{p}/h", warm.h)
    x = np.asarray(warm.x, dtype=float)
    st = None if warm.stages is None else np.asarray(warm.stages, dtype=float)
    for i, c in enumerate(block.scheme.interior):
        if st is not None and st.shape[:2] == (block.spec.knots - 1, len(block.Z)):
            nlp.set_guess(f"{p}/z{i}", st[:, i, :x.shape[1]])
        else:
            nlp.set_guess(f"{p}/z{i}", (1 - c) * x[:-1] + c * x[1:])


def _solve_once(swing: PhaseSpec, flight: FlightSpec, tr: Transcription, solver: SolverOptions,
                catch: FlightCatch, warm: tuple[WarmStart, WarmStart],
                ) -> tuple[PhaseResult, FlightResult, SolveReport]:
    nlp, sb, fb = build_unit(swing, flight, tr, catch)
    warm_guess(nlp, sb, warm[0])
    _flight_guess(nlp, fb, warm[1])
    w, report = solve_nlp(nlp, solver, name="ricochetal")
    sres = result_from(nlp, sb, w, report, solver.verify)
    if sres.verification is not None:  # a release has no catch: no hand error
        sres = replace(sres, verification=replace(sres.verification, hand_error=0.0))
    return sres, flight_result(nlp, fb, w, report, solver.verify), report


def _flight_warm(res: FlightResult, times: NDArray[np.float64]) -> WarmStart:
    return resample(res, times)  # type: ignore[arg-type]  # same arrays as a PhaseResult


def _over(res: Any, tolerance: float) -> bool:
    ver = res.verification
    return ver is not None and not ver.max_state_error <= tolerance


def solve_unit(swing: PhaseSpec, flight: FlightSpec, tr: Transcription, solver: SolverOptions,
               catch: FlightCatch, tolerance: float, refinements: int,
               warm: tuple[WarmStart, WarmStart] | None = None) -> UnitResult:
    """Solve a ricochetal step, refining both meshes until both phases verify.

    Without ``warm`` the guesses of :data:`RELEASE_REACHES` are tried in order.

    Raises:
        PlanningFailed: If IPOPT fails from every guess.
    """
    guesses = ([warm] if warm is not None else
               [unit_guess(swing, flight, tr, f) for f in RELEASE_REACHES])
    failure: PlanningFailed | None = None
    for guess in guesses:
        try:
            sres, fres, report = _solve_once(swing, flight, tr, solver, catch, guess)
            break
        except PlanningFailed as err:
            failure = err
    else:
        assert failure is not None
        raise PlanningFailed(failure.status, failure.stats, failure.best_iterate,
                             step=swing.index, tried=tuple(
                                 f"release pose reaching {f:g} of the reach: {failure.status}"
                                 for f in RELEASE_REACHES[:len(guesses)]), phase=swing)
    rounds = 0
    while rounds < refinements and (_over(sres, tolerance) or _over(fres, tolerance)):
        rounds += 1
        earlier = report
        st, sn = remesh(sres, tolerance, nominal_steps(sres.spec, tr))
        ft, fn = remesh(fres, tolerance, flight_nominal_steps(fres.spec, tr))  # type: ignore[arg-type]
        swing = replace(sres.spec, knots=len(st), steps=tuple(sn),
                        dt_goal=sres.spec.dt_goal or tr.step)
        flight = replace(fres.spec, knots=len(ft), steps=tuple(fn),
                         dt_goal=fres.spec.dt_goal or tr.step)
        warm = (resample(sres, st), _flight_warm(fres, ft))
        try:
            sres, fres, report = _solve_once(swing, flight, tr, solver, catch, warm)
        except PlanningFailed:
            break  # the last solution stands (and is refused if it does not verify)
        report = combined(report, earlier)
    return replace(finish_unit(sres, fres, report, catch), rounds=rounds)


def finish_unit(sres: PhaseResult, fres: FlightResult, report: SolveReport,
                catch: FlightCatch) -> UnitResult:
    """The step's record: the arm tension on the re-integrated swing, the catch impulse."""
    robot = sres.spec.robot
    t, q, v, tau, _ = reintegrated_samples(robot, sres.scheme, sres.q, sres.v, sres.tau,
                                           sres.h, sres.tau_mid)
    import pinocchio as pin

    data = robot.model.createData()
    a = np.array([pin.aba(robot.model, data, qk, vk, robot.actuation @ uk)
                  for qk, vk, uk in zip(q, v, tau, strict=True)])
    tension = grip_forces(robot, q, v, a)
    load = weight(robot)
    impulse = catch.impulse(fres.q[-1], fres.v[-1])
    return UnitResult(sres, fres, report, float(tension.min()), TENSION_TOLERANCE * load,
                      impulse, catch)


@dataclass(frozen=True, eq=False)
class FlightPlan:
    """The solved steps of a traverse with flight phases, in time order.

    Attributes:
        phases: Solved phases: swings (``PhaseResult``) and flights (``FlightResult``).
        kinds: ``"swing"``, ``"release"`` (a swing ending in a release) or ``"flight"``.
        grip_bars: The bar each phase starts from (gripped, or released for a flight).
        units: The ricochetal steps' records (arm tension, catch impulse).
        refinements: Refinement rounds per step.
        reports: The step-by-step solves, one per step (a ricochetal step's covers its
            swing and its flight).
        graph_report: The whole-traverse NLP's solve, when its result is the plan.
    """

    phases: tuple[Any, ...]
    kinds: tuple[str, ...]
    grip_bars: tuple[int, ...]
    units: tuple[UnitResult, ...]
    refinements: tuple[int, ...]
    reports: tuple[SolveReport, ...] = ()
    graph_report: SolveReport | None = None
