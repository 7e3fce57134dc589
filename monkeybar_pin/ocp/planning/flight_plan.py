"""Traverses with flight phases: a gap beyond the reach is crossed by a ricochetal step.

With :attr:`TraverseSpec.allow_flight`, every step whose bar lies beyond the robot's
reach (:func:`flight_gaps`) becomes a swing that ends in a release, a flight, and
a catch from flight (:mod:`~monkeybar_pin.ocp.planning.flight_unit`); every other step stays
a swing with the traverse's own catch. The steps are solved in order, each from the
end of the previous one through its edge (the catch map of a swing, the inelastic
impact of :class:`~monkeybar_pin.ocp.transcription.flight_edges.FlightCatch` after a flight):
swings through the retry ladder and its verified refinement, as in sequential
mode, a ricochetal step as one NLP over its swing and flight. In graph mode the steps
then start one NLP over the whole traverse (:mod:`~monkeybar_pin.ocp.planning.flight_graph`).
Every phase is re-integrated, and the plan is returned only if all of them verify.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.flight_assemble import assemble_flight
from monkeybar_pin.ocp.planning.flight_graph import solve_graph
from monkeybar_pin.ocp.planning.flight_unit import FlightPlan, UnitResult, solve_unit
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.guess import goal_configuration, wrap_centre
from monkeybar_pin.ocp.planning.phase import PhaseResult
from monkeybar_pin.ocp.planning.retry import solve_step
from monkeybar_pin.ocp.planning.sequential import Progress, refined
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.dircol import _REACH_MARGIN, PhaseSpec
from monkeybar_pin.ocp.transcription.edges import catch_edge
from monkeybar_pin.ocp.transcription.flight import FlightSpec, flight_knots
from monkeybar_pin.ocp.transcription.flight_edges import FlightCatch
from monkeybar_pin.ocp.transcription.problem import SolverOptions
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import RootSwap, reroot


def flight_gaps(spec: TraverseSpec) -> tuple[int, ...]:
    """Steps (indices of their gripped bar) whose next bar lies beyond the robot's reach.

    Empty unless :attr:`TraverseSpec.allow_flight`; the first step of a
    ``"two_bars"`` start is bar 1's.
    """
    if not spec.allow_flight:
        return ()
    bars = spec.layout.array
    first = 0 if spec.start == "dead_hang" else 1
    reach = spec.robot.reach - _REACH_MARGIN
    return tuple(i for i in range(first, len(bars) - 1)
                 if float(np.linalg.norm(bars[i + 1] - bars[i])) > reach)


def _phase_spec(spec: TraverseSpec, robot: Robot, i: int, p: int, start: tuple[Any, Any],
                rest: bool, release: bool) -> PhaseSpec:
    """The swing from bar ``i`` of step ``p``.

    As :func:`~monkeybar_pin.ocp.planning.graph.build_graph`.
    """
    bars = spec.layout.array
    first = 0 if spec.start == "dead_hang" else 1
    knots = spec.swing_up_knots if (p == 0 and first == 0) else spec.swing_knots
    others = tuple(tuple(bars[j] - bars[i]) for j in range(len(bars))
                   if j not in (i - 1, i, i + 1))
    return PhaseSpec(robot, tuple(bars[i + 1] - bars[i]), knots, start, end_at_rest=rest,
                     other_bars=others, index=p,
                     terms=tuple(t for t in spec.terms if t.applies(p)), origin=tuple(bars[i]),
                     bars=tuple(tuple(bars[j] - bars[i]) for j in range(len(bars))
                                if j not in (i, i + 1)),
                     release=release)


def _wrapped(q: NDArray[np.float64], robot: Robot) -> NDArray[np.float64]:
    centre = wrap_centre(robot)
    return q - 2 * np.pi * np.round((q - centre) / (2 * np.pi))


def _swing(spec: TraverseSpec, ph: PhaseSpec, p: int, progress: Progress | None,
           ) -> tuple[PhaseResult, int]:
    outcome = solve_step(ph, spec.transcription, spec.solver, guess=spec.guess,
                         seed=spec.seed + p, budget=spec.retry_budget,
                         finish=lambda r: refined(spec, r), tolerance=spec.max_state_error)
    if outcome.result is None:
        assert outcome.error is not None
        raise outcome.error
    res = outcome.result
    if progress is not None:
        ver = res.verification
        err = "" if ver is None else f", verified error {ver.max_state_error:.1e}"
        progress(f"solved step {p} (swing): {res.report.status}, {res.spec.knots} knots{err}")
    return res, outcome.refinements


def solve_flight_step(spec: TraverseSpec, ph: PhaseSpec, p: int, i: int, catch: FlightCatch,
                      progress: Progress | None = None) -> UnitResult:
    """The ricochetal step ``p`` from bar ``i``, solved as one NLP and verified.

    The swing ``ph`` into a release, the flight and the catch from flight
    (:func:`solve_unit`).

    Raises:
        PlanningFailed: The step fails or does not verify (``step`` and ``bars`` set).
    """
    tr = spec.transcription
    knots = spec.flight_knots or flight_knots(ph.robot, tr.step)
    flight = FlightSpec(ph.robot, ph.target, knots, index=p, origin=ph.origin)
    try:
        unit = solve_unit(ph, flight, tr, spec.solver, catch, spec.max_state_error,
                          spec.refinements)
    except PlanningFailed as err:
        if err.reason is not None:
            raise
        raise PlanningFailed(err.status, err.stats, err.best_iterate, step=p, bars=(i, i + 1),
                             tried=err.tried, phase=err.phase) from err
    if progress is not None:
        errs = [r.verification.max_state_error for r in (unit.swing, unit.flight)
                if r.verification is not None]
        progress(f"solved step {p} (release, flight, catch): {unit.report.status}, "
                 f"{unit.swing.spec.knots} + {unit.flight.spec.knots} knots, verified error "
                 f"{max(errs, default=float('nan')):.1e}, least arm tension "
                 f"{unit.min_tension:.3g} N")
    return unit


def plan_flight_steps(spec: TraverseSpec, progress: Progress | None = None,
                      gaps: Sequence[int] | None = None) -> FlightPlan:
    """Solve every step of ``spec`` in order, flights across :func:`flight_gaps`.

    ``gaps``: the steps (their gripped bar) to cross in flight instead, e.g. a gap
    within reach, to compare a ricochetal step with a swing (``scripts/flight_study.py``).

    Raises:
        PlanningFailed: The first step that fails.
        UnreachableBar: A bar too close to be gripped.
    """
    leaps = set(flight_gaps(spec) if gaps is None else gaps)
    bars = spec.layout.array
    first = 0 if spec.start == "dead_hang" else 1
    a = spec.robot
    b = reroot(a)
    forward = RootSwap.between(a, b)
    swaps = (forward, forward.inverse())
    edge_cls = catch_edge(spec.catch)
    edges = (edge_cls.build(a, b, swaps[0], spec.max_impulse),
             edge_cls.build(b, a, swaps[1], spec.max_impulse))
    q0 = np.zeros(a.nq) if first == 0 else goal_configuration(a, bars[0] - bars[1])
    start = (q0, np.zeros(a.nv))
    phases: list[Any] = []
    kinds: list[str] = []
    grips: list[int] = []
    units: list[UnitResult] = []
    rounds: list[int] = []
    reports: list[Any] = []
    n_steps = len(bars) - 1 - first
    for p in range(n_steps):
        i, k = first + p, p % 2
        robot, other = (a, b) if k == 0 else (b, a)
        last = p == n_steps - 1
        if i in leaps:
            ph = _phase_spec(spec, robot, i, p, start, False, True)
            catch = FlightCatch(robot, other, swaps[k], spec.max_impulse)
            unit = solve_flight_step(spec, ph, p, i, catch, progress)
            phases += [unit.swing, unit.flight]
            kinds += ["release", "flight"]
            grips += [i, i]
            units.append(unit)
            rounds.append(unit.rounds)
            reports.append(unit.report)
            q_next, v_next = catch.apply(unit.flight.q[-1], unit.flight.v[-1])
        else:
            ph = _phase_spec(spec, robot, i, p, start, edge_cls.rest_required or last, False)
            res, done = _swing(spec, ph, p, progress)
            phases.append(res)
            kinds.append("swing")
            grips.append(i)
            rounds.append(done)
            reports.append(res.report)
            x = edges[k].apply(np.concatenate([res.q[-1], res.v[-1]]))
            q_next, v_next = x[:a.nq], x[a.nq:]
        start = (_wrapped(np.asarray(q_next, dtype=float), other), np.asarray(v_next, dtype=float))
    return FlightPlan(tuple(phases), tuple(kinds), tuple(grips), tuple(units), tuple(rounds),
                      tuple(reports))


def _verified(spec: TraverseSpec, plan: FlightPlan) -> bool:
    """Whether every phase of ``plan`` re-integrates within the tolerance and pulls."""
    return (all(r.verification is not None
                and r.verification.max_state_error <= spec.max_state_error
                for r in plan.phases) and all(u.pulls for u in plan.units))


def _steps_cost(plan: FlightPlan) -> float:
    """The objective of the step-by-step plan: each step's own NLP objective, summed."""
    swings = [r.report.cost for r, k in zip(plan.phases, plan.kinds, strict=True)
              if k == "swing"]
    return float(sum(swings) + sum(u.report.cost for u in plan.units))


def _graph(spec: TraverseSpec, plan: FlightPlan, solver: SolverOptions,
           progress: Progress | None) -> tuple[FlightPlan, str]:
    """The plan as one NLP from its steps (graph mode).

    Kept only if it converges, every phase verifies and its objective is at most
    the steps' (the same cost terms on the same meshes), else the steps are kept.
    """
    a = spec.robot
    b = reroot(a)
    forward = RootSwap.between(a, b)
    edge_cls = catch_edge(spec.catch)
    edges = (edge_cls.build(a, b, forward, spec.max_impulse),
             edge_cls.build(b, a, forward.inverse(), spec.max_impulse))
    out = solve_graph(spec, plan, edges, solver)
    if out is None:
        verdict = "steps (the whole-traverse NLP failed)"
    elif not out[1].success or not _verified(spec, out[0]):
        verdict = "steps (the whole-traverse NLP does not verify)"
    elif out[1].cost > _steps_cost(plan) + 1e-9 * abs(_steps_cost(plan)):
        verdict = "steps (the whole-traverse NLP ends costlier)"
    else:
        verdict = "one NLP"
    if progress is not None:
        progress(f"whole-traverse NLP over {len(plan.phases)} phases: kept {verdict}")
    return (out[0], verdict) if out is not None and verdict == "one NLP" else (plan, verdict)


def plan_flight(spec: TraverseSpec, progress: Progress | None = None,
                gaps: Sequence[int] | None = None,
                graph_solver: SolverOptions | None = None) -> Trajectory:
    """Plan a traverse with flight phases and return the verified trajectory.

    In graph mode (``spec.mode``) the steps solved one by one start one NLP over the
    whole traverse (:func:`~monkeybar_pin.ocp.planning.flight_graph.solve_graph`), kept if every
    phase still verifies; sequential mode keeps the steps.

    Args:
        spec: The traverse.
        progress: Called with one line per step.
        gaps: As :func:`plan_flight_steps` (default: :func:`flight_gaps`).
        graph_solver: IPOPT options of the whole-traverse NLP (default: the spec's).

    Raises:
        PlanningFailed: A step fails, or the plan does not verify (the plan attached).
    """
    t0 = time.perf_counter()
    plan = plan_flight_steps(spec, progress, gaps)
    how = "steps"
    if spec.mode == "graph":
        plan, how = _graph(spec, plan, graph_solver or spec.solver, progress)
    traj = assemble_flight(spec, plan, time.perf_counter() - t0, how)
    if not traj.stats["success"]:
        ver = traj.verification
        raise PlanningFailed("Unverified", {"verification": {k: v for k, v in ver.items()
                                                              if k != "phases"}}, None,
                             step=ver.get("worst_phase"), reason="verification",
                             diagnosis=ver.get("message"), tried=("flight plan", how),
                             trajectory=traj)
    return traj
