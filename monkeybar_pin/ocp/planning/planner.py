"""The phase-graph planner: a whole traverse as one DIRCOL (or phase by phase).

In ``graph`` mode all phases and edges of the :class:`~monkeybar_pin.ocp.planning.graph.PhaseGraph`
form one NLP (:func:`~monkeybar_pin.ocp.planning.graph.build_traverse`); in ``sequential`` mode
(the paper's Algorithm 1) each phase is solved alone, its start taken from the
previous end through the edge. Every phase is re-integrated, and one whose error
exceeds the tolerance is re-planned with more knots.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from monkeybar_pin.errors import InvalidParameter, PlanningFailed
from monkeybar_pin.ocp.planning.assemble import assemble
from monkeybar_pin.ocp.planning.flight_plan import flight_gaps, plan_flight
from monkeybar_pin.ocp.planning.graph import PhaseGraph, TraverseSpec, build_graph, build_traverse
from monkeybar_pin.ocp.planning.guess import WarmStart
from monkeybar_pin.ocp.planning.phase import PhaseResult, refined_spec, result_from
from monkeybar_pin.ocp.planning.sequential import (
    Progress,
    needs_refinement,
    solve_by_cost,
    solve_sequential,
)
from monkeybar_pin.ocp.result.stats import PlanStats, SeedStats
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import verify_phase
from monkeybar_pin.ocp.transcription.solve import SolveReport, solve_nlp

WARM_START_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-6,
                    "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9}
"""IPOPT settings for a start close to the solution (the user's ``ipopt`` options win)."""


def _phases(spec: TraverseSpec, graph: PhaseGraph, warm: list[WarmStart] | None = None,
            progress: Progress | None = None, label: str = "solved",
            ) -> tuple[list[PhaseResult], PlanStats]:
    """Phase by phase: the cheapest catch-pose sequence if ``spec.catch_poses`` asks."""
    if spec.catch_poses == "cheapest" and warm is None:
        return solve_by_cost(spec, graph, progress, label)
    return solve_sequential(spec, graph, warm, progress=progress, label=label)


def _solve_graph(spec: TraverseSpec, graph: PhaseGraph,
                 warm: list[WarmStart] | None = None) -> tuple[list[PhaseResult], SolveReport]:
    nlp, blocks = build_traverse(spec, graph, warm)
    w, report = solve_nlp(nlp, spec.solver, name="traverse")
    return [result_from(nlp, b, w, report, spec.solver.verify) for b in blocks], report


def warm_arrays(spec: TraverseSpec, warm: Trajectory,
                 ) -> tuple[list[int], list[float], list[WarmStart]]:
    """Knots, nominal steps and initial guesses per phase from a previous plan."""
    base = build_graph(spec)
    if warm.n_phases != len(base.phases):
        raise InvalidParameter(
            f"warm start has {warm.n_phases} phases but the traverse has {len(base.phases)}")
    if warm.q.shape[1] != spec.robot.nq:
        raise InvalidParameter("warm start belongs to a robot with another joint count")
    knots, dts, arrays = [], [], []
    for p, ph in enumerate(base.phases):
        sl = warm.phase_slice(p)
        n = sl.stop - sl.start
        knots.append(n)
        dts.append(spec.transcription.step * (ph.knots - 1) / (n - 1))
        mid = warm.tau_mid[sl][:-1]
        arrays.append(WarmStart(np.hstack([warm.q[sl], warm.v[sl]]), warm.tau[sl],
                                None if np.isnan(mid).all() else mid,
                                np.diff(warm.time[sl]), warm.a[sl], warm.stages[sl][:-1]))
    return knots, dts, arrays


def _refine_graph(spec: TraverseSpec, results: list[PhaseResult], stats: PlanStats,
                  progress: Progress | None = None,
                  ) -> tuple[PhaseGraph | None, list[PhaseResult], PlanStats]:
    """Re-solve the whole graph with refined phases until every phase verifies.

    Returns:
        The last graph built (``None`` if no refinement was needed), the results and
        the statistics.
    """
    rounds = 0
    graph = None
    earlier: list[SolveReport] = []
    report = stats.reports[0]
    tr = spec.transcription
    while rounds < spec.refinements and any(needs_refinement(spec, r) for r in results):
        rounds += 1
        earlier.append(report)
        knots: list[int] = []
        dts: list[float] = []
        steps: list[tuple[float, ...] | None] = []
        warm: list[WarmStart] = []
        for r in results:
            ph, guess = (refined_spec(r, spec.max_state_error, tr) if needs_refinement(spec, r)
                         else (r.spec, r.warm_start()))
            knots.append(ph.knots)
            steps.append(ph.steps)
            warm.append(guess)
            dts.append(ph.dt_goal or tr.step)
        if progress is not None:
            changed = [f"phase {p} {r.spec.knots} -> {n} knots" for p, (r, n)
                       in enumerate(zip(results, knots, strict=True)) if r.spec.knots != n]
            progress(f"graph refinement round {rounds}: " + ", ".join(changed))
        graph = build_graph(spec, knots, dts, steps)
        results, report = _solve_graph(spec, graph, warm)
    return graph, results, stats.after_refinement(report, rounds, earlier)


def graph_of(spec: TraverseSpec, results: list[PhaseResult]) -> PhaseGraph:
    """The graph of ``spec`` on the meshes of solved phases (knots, steps)."""
    return build_graph(spec, [r.spec.knots for r in results], [r.spec.dt_goal for r in results],
                       [r.spec.steps for r in results])


def _warm_solver(spec: TraverseSpec) -> TraverseSpec:
    """``spec`` with IPOPT's warm-start settings under the user's own options."""
    return replace(spec, solver=replace(
        spec.solver, ipopt={**WARM_START_IPOPT, **dict(spec.solver.ipopt)}))


def _plan_graph(spec: TraverseSpec, graph: PhaseGraph, arrays: list[WarmStart] | None,
                progress: Progress | None,
                ) -> tuple[PhaseGraph, list[PhaseResult], PlanStats]:
    seeding = None
    tried: dict[str, Any] = {}
    given, given_arrays = spec, arrays
    if arrays is None and spec.graph_seed == "phases":
        # Seeds are verified and refined like a sequential plan, so the graph
        # starts from (and stays in) the sequential plan's basin.
        rest = replace(spec, catch="rest", mode="sequential")
        seeds, seed_stats = _phases(rest, build_graph(rest), progress=progress,
                                              label="seeded")
        seeding = SeedStats(seed_stats.reports, seed_stats.refinements)
        tried = {"attempts": seed_stats.attempts, "ladder_times": seed_stats.ladder_times}
        graph = graph_of(spec, seeds)
        arrays = [r.warm_start() for r in seeds]
        spec = _warm_solver(spec)  # the seeds solve every phase; start IPOPT close to them
    try:
        results, report = _solve_graph(spec, graph, arrays)
        refined, results, stats = _refine_graph(spec, results, PlanStats.graph(report),
                                                progress)
    except PlanningFailed as err:
        if given.retry_budget <= 0 or given_arrays is not None:
            raise
        if progress is not None:
            progress(f"graph NLP failed ({err.status}): re-seeding it phase by phase with "
                     f"{given.catch} catches")
        return _graph_fallback(given, progress)
    _report_graph(progress, results, stats)
    if seeding is not None and given.catch == rest.catch and _keeps_seeds(given, results, seeds):
        if progress is not None:
            progress("graph NLP does not verify: keeping its verified phase-by-phase seeds "
                     "(sequential)")
        return (graph_of(given, seeds), seeds,
                replace(seed_stats, fallback="sequential (graph NLP unverified)", **tried))
    return refined or graph, results, replace(stats, seeding=seeding, **tried)


def _report_graph(progress: Progress | None, results: list[PhaseResult],
                  stats: PlanStats) -> None:
    """One progress line for a whole-graph solve (nothing without ``progress``)."""
    if progress is None:
        return
    rep = results[0].report
    worst = max((r.verification.max_state_error for r in results
                 if r.verification is not None), default=float("nan"))
    progress(f"graph NLP ({rep.n_variables} variables, {len(results)} phases): "
             f"{rep.status}, {rep.iterations} iterations, "
             f"{1e3 * rep.solve_time:.0f} ms, {stats.refinement_rounds} "
             f"refinement rounds, verified error {worst:.1e}")


def _keeps_seeds(spec: TraverseSpec, results: list[PhaseResult],
                 seeds: list[PhaseResult]) -> bool:
    """Whether a graph plan that does not verify gives way to seeds that all do.

    Phase-by-phase seeds with the traverse's own catch are a plan of the same
    traverse; a verified plan is kept over an unverified optimum.
    """
    return (any(needs_refinement(spec, r) for r in results)
            and not any(needs_refinement(spec, r) for r in seeds))


def _graph_fallback(spec: TraverseSpec, progress: Progress | None,
                    ) -> tuple[PhaseGraph, list[PhaseResult], PlanStats]:
    """The plan after a failed whole-graph solve.

    The graph is re-seeded phase by phase with the traverse's own catch (impact
    seeds for impact catches); if it fails again, that phase-by-phase plan is kept.

    Raises:
        PlanningFailed: The diagnosed failure of the phase-by-phase plan.
    """
    seq = replace(spec, mode="sequential")
    base = build_graph(seq)
    seeds, seed_stats = _phases(seq, base, progress=progress, label="re-seeded")
    tried: dict[str, Any] = {"attempts": seed_stats.attempts,
                             "ladder_times": seed_stats.ladder_times}
    graph = graph_of(spec, seeds)
    warm = _warm_solver(spec)
    try:
        results, report = _solve_graph(warm, graph, [r.warm_start() for r in seeds])
        refined, results, stats = _refine_graph(warm, results, PlanStats.graph(report),
                                                progress)
    except PlanningFailed as err:
        if progress is not None:
            progress(f"graph NLP failed again ({err.status}): keeping the phase-by-phase "
                     "plan (sequential)")
        return base, seeds, replace(seed_stats, fallback="sequential", **tried)
    if _keeps_seeds(spec, results, seeds):
        if progress is not None:
            progress("graph NLP does not verify: keeping the verified phase-by-phase plan "
                     "(sequential)")
        return base, seeds, replace(seed_stats, fallback="sequential (graph NLP unverified)",
                                    **tried)
    seeding = SeedStats(seed_stats.reports, seed_stats.refinements)
    return refined or graph, results, replace(stats, seeding=seeding,
                                              fallback=f"{spec.catch} seeds", **tried)


def plan_traverse(spec: TraverseSpec, warm: Trajectory | None = None,
                  progress: Progress | None = None) -> Trajectory:
    """Plan a traverse and return the verified trajectory.

    Args:
        spec: The traverse.
        warm: A previous plan of a similar traverse (same robot and number of
            phases, e.g. after moving a bar) to start from; in graph mode the
            phase-by-phase seeding is then skipped.
        progress: Called with one line per phase as it is solved (and per graph
            solve), e.g. ``print``.

    With ``spec.allow_flight``, a step whose bar lies beyond the reach is planned as
    a release, a flight and a catch (:func:`~monkeybar_pin.ocp.planning.flight_plan.plan_flight`).

    Raises:
        UnreachableBar: Before any solve, if a step's bar is out of reach.
        PlanningFailed: If IPOPT fails (graph mode) or on the first failing phase.
        InvalidParameter: If ``warm`` does not fit the traverse.
    """
    if flight_gaps(spec):  # allow_flight and a bar beyond the reach: ricochetal steps
        if warm is not None:
            raise InvalidParameter("a plan with flight phases does not take a warm start")
        return plan_flight(spec, progress, graph_solver=_warm_solver(spec).solver)
    t0 = time.perf_counter()
    given = spec
    graph = build_graph(spec)
    arrays = None
    if warm is not None:
        knots, dts, arrays = warm_arrays(spec, warm)
        graph = build_graph(spec, knots, dts)
        spec = _warm_solver(spec)
    if spec.mode == "graph":
        graph, results, stats = _plan_graph(spec, graph, arrays, progress)
    else:
        results, stats = _phases(spec, graph, arrays, progress=progress)
    stats = replace(stats, warm_start=warm is not None, wall_time=time.perf_counter() - t0)
    traj = assemble(given, graph, [verified(r) for r in results], stats)
    if not traj.stats["success"]:
        raise unverified(traj, stats)
    return traj


def verified(result: PhaseResult) -> PhaseResult:
    """``result`` with its re-integration report (computed if the solve skipped it)."""
    if result.verification is not None:
        return result
    sp = result.spec
    ver = verify_phase(sp.robot, result.scheme, result.q, result.v, result.tau, result.h,
                       sp.target, result.tau_mid)
    return replace(result, verification=ver)


def unverified(traj: Trajectory, stats: PlanStats) -> PlanningFailed:
    """The failure of a plan whose solves converged but whose re-integration missed.

    Names the worst phase and interval, the error, the tolerance and what was tried;
    the plan is attached as :attr:`PlanningFailed.trajectory`.
    """
    ver = traj.verification
    worst = ver.get("worst_phase")
    tried = [f"{stats.mode} plan"]
    if stats.mode == "graph":
        tried.append(f"{stats.refinement_rounds} whole-graph refinement rounds")
        if stats.fallback is not None:
            tried.append(f"fallback: {stats.fallback}")
    else:
        tried.append("refinement rounds per phase " + "/".join(map(str, stats.refinements)))
    knots = [int(np.count_nonzero(traj.phase == p)) for p in range(traj.n_phases)]
    tried.append("knots " + "/".join(map(str, knots)))
    bars = None if worst is None else (int(traj.phase_bars[worst][0]),
                                       int(traj.phase_bars[worst][1]))
    return PlanningFailed("Unverified", {"verification": {k: v for k, v in ver.items()
                                                          if k != "phases"}}, None,
                          step=worst, bars=bars, reason="verification",
                          diagnosis=ver.get("message"), tried=tuple(tried), trajectory=traj)
