"""The phase-graph planner: a whole traverse as one DIRCOL (or phase by phase).

In ``graph`` mode all phases and edges of the :class:`~monkeybar_pin.ocp.graph.PhaseGraph`
form one NLP (:func:`~monkeybar_pin.ocp.graph.build_traverse`); in ``sequential`` mode
(the paper's Algorithm 1) each phase is solved alone, its start taken from the
previous end through the edge. Every phase is re-integrated, and one whose error
exceeds the tolerance is re-planned with more knots.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.assemble import assemble
from monkeybar_pin.ocp.graph import PhaseGraph, TraverseSpec, build_graph, build_traverse
from monkeybar_pin.ocp.guess import WarmStart, warm_guess
from monkeybar_pin.ocp.phase import (
    PhaseResult,
    build_phase,
    refine,
    resample,
    result_from,
    solve_phase,
)
from monkeybar_pin.ocp.solve import SolveReport, solve_nlp
from monkeybar_pin.ocp.stats import PlanStats, SeedStats
from monkeybar_pin.ocp.trajectory import Trajectory

Progress = Callable[[str], None]

WARM_START_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-6,
                    "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9}
"""IPOPT settings for a start close to the solution (the user's ``ipopt`` options win)."""


def _solve_graph(spec: TraverseSpec, graph: PhaseGraph,
                 warm: list[WarmStart] | None = None) -> tuple[list[PhaseResult], SolveReport]:
    nlp, blocks = build_traverse(spec, graph, warm)
    w, report = solve_nlp(nlp, spec.solver, name="traverse")
    return [result_from(nlp, b, w, report, spec.solver.verify) for b in blocks], report


def _needs_refinement(spec: TraverseSpec, result: PhaseResult) -> bool:
    ver = result.verification
    return (spec.max_state_error is not None and ver is not None
            and ver.max_state_error > spec.max_state_error)


def _report_phase(progress: Progress | None, label: str, p: int, graph: PhaseGraph,
                  res: PhaseResult) -> None:
    if progress is None:
        return
    ver = res.verification
    err = f", verified error {ver.max_state_error:.1e}" if ver is not None else ""
    i = graph.grip_bars[p]
    progress(f"{label} phase {p} (bar {i} -> {i + 1}): {res.report.status}, "
             f"{res.report.iterations} iterations, {1e3 * res.report.solve_time:.0f} ms, "
             f"{res.spec.knots} knots{err}")


def _solve_one(spec: TraverseSpec, graph: PhaseGraph, p: int, results: list[PhaseResult],
               warm: list[WarmStart] | None) -> tuple[PhaseResult, int]:
    """Solve phase ``p`` from the end of the previous one, refining it as needed."""
    ph = graph.phases[p]
    if p > 0:
        prev, edge = results[-1], graph.edges[p - 1]
        x_next = edge.apply(np.concatenate([prev.q[-1], prev.v[-1]]))
        nq = ph.robot.nq
        ph = replace(ph, start=(x_next[:nq] - graph.wraps[p - 1], x_next[nq:]))
    if warm is None:
        res = solve_phase(ph, spec.transcription, spec.solver, guess=spec.guess,
                          seed=spec.seed + p)
    else:
        nlp, block = build_phase(ph, spec.transcription)
        warm_guess(nlp, block, warm[p])
        w, report = solve_nlp(nlp, spec.solver)
        res = result_from(nlp, block, w, report, spec.solver.verify)
    done = 0
    while done < spec.refinements and _needs_refinement(spec, res):
        done += 1
        res = refine(res, spec.transcription, spec.solver)
    return res, done


def _solve_sequential(spec: TraverseSpec, graph: PhaseGraph,
                      warm: list[WarmStart] | None = None,
                      progress: Progress | None = None, label: str = "solved",
                      ) -> tuple[list[PhaseResult], PlanStats]:
    results: list[PhaseResult] = []
    refinements = []
    for p in range(len(graph.phases)):
        res, done = _solve_one(spec, graph, p, results, warm)
        refinements.append(done)
        results.append(res)
        _report_phase(progress, label, p, graph, res)
    return results, PlanStats.sequential([r.report for r in results], refinements)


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
        dts.append(spec.transcription.dt_goal * (ph.knots - 1) / (n - 1))
        mid = warm.tau_mid[sl][:-1]
        arrays.append(WarmStart(np.hstack([warm.q[sl], warm.v[sl]]), warm.tau[sl],
                                None if np.isnan(mid).all() else mid,
                                np.diff(warm.time[sl]), warm.a[sl], warm.stages[sl][:-1]))
    return knots, dts, arrays


def _refine_graph(spec: TraverseSpec, results: list[PhaseResult], stats: PlanStats,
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
    while rounds < spec.refinements and any(_needs_refinement(spec, r) for r in results):
        rounds += 1
        earlier.append(report)
        knots, dts, warm = [], [], []
        for r in results:
            n, dt = r.spec.knots, r.spec.dt_goal or spec.transcription.dt_goal
            if _needs_refinement(spec, r):
                intervals = int(np.ceil(1.5 * (n - 1)))
                dt, n = dt * (n - 1) / intervals, intervals + 1
                warm.append(resample(r, n))
            else:
                warm.append(r.warm_start())
            knots.append(n)
            dts.append(dt)
        graph = build_graph(spec, knots, dts)
        results, report = _solve_graph(spec, graph, warm)
    return graph, results, stats.after_refinement(report, rounds, earlier)


def _warm_solver(spec: TraverseSpec) -> TraverseSpec:
    """``spec`` with IPOPT's warm-start settings under the user's own options."""
    return replace(spec, solver=replace(
        spec.solver, ipopt={**WARM_START_IPOPT, **dict(spec.solver.ipopt)}))


def _plan_graph(spec: TraverseSpec, graph: PhaseGraph, arrays: list[WarmStart] | None,
                progress: Progress | None,
                ) -> tuple[PhaseGraph, list[PhaseResult], PlanStats]:
    seeding = None
    if arrays is None and spec.graph_seed == "phases":
        # Seeds are verified and refined like a sequential plan, so the graph
        # starts from (and stays in) the sequential plan's basin.
        rest = replace(spec, catch="rest", mode="sequential")
        seeds, seed_stats = _solve_sequential(rest, build_graph(rest), progress=progress,
                                              label="seeded")
        seeding = SeedStats(seed_stats.reports, seed_stats.refinements)
        graph = build_graph(spec, [r.spec.knots for r in seeds],
                            [r.spec.dt_goal for r in seeds])
        arrays = [r.warm_start() for r in seeds]
        spec = _warm_solver(spec)  # the seeds solve every phase; start IPOPT close to them
    results, report = _solve_graph(spec, graph, arrays)
    refined, results, stats = _refine_graph(spec, results, PlanStats.graph(report))
    if progress is not None:
        rep = results[0].report
        worst = max((r.verification.max_state_error for r in results
                     if r.verification is not None), default=float("nan"))
        progress(f"graph NLP ({rep.n_variables} variables, {len(results)} phases): "
                 f"{rep.status}, {rep.iterations} iterations, "
                 f"{1e3 * rep.solve_time:.0f} ms, {stats.refinement_rounds} "
                 f"refinement rounds, verified error {worst:.1e}")
    return refined or graph, results, replace(stats, seeding=seeding)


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

    Raises:
        UnreachableBar: Before any solve, if a step's bar is out of reach.
        PlanningFailed: If IPOPT fails (graph mode) or on the first failing phase.
        InvalidParameter: If ``warm`` does not fit the traverse.
    """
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
        results, stats = _solve_sequential(spec, graph, arrays, progress=progress)
    stats = replace(stats, warm_start=warm is not None, wall_time=time.perf_counter() - t0)
    return assemble(given, graph, results, stats)
