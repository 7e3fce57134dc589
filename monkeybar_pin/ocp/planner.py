"""The phase-graph planner: a whole traverse as one DIRCOL (or phase by phase).

In ``graph`` mode all phases and edges of the :class:`~monkeybar_pin.ocp.graph.PhaseGraph`
form one NLP (:func:`~monkeybar_pin.ocp.graph.build_traverse`); in ``sequential`` mode
(the paper's Algorithm 1) each phase is solved alone, its start taken from the
previous end through the edge. Every phase is re-integrated, and one whose error
exceeds the tolerance is re-planned with more knots.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from monkeybar_pin.errors import InvalidParameter, PlanningFailed
from monkeybar_pin.ocp.assemble import assemble
from monkeybar_pin.ocp.branches import branch_index, catch_pose_count
from monkeybar_pin.ocp.diagnose import (
    TORQUE_SLACK,
    diagnosed_failure,
    reach_problem,
    relaxed_step,
    rescue,
)
from monkeybar_pin.ocp.dircol import PhaseSpec
from monkeybar_pin.ocp.graph import PhaseGraph, TraverseSpec, build_graph, build_traverse
from monkeybar_pin.ocp.guess import WarmStart, warm_guess
from monkeybar_pin.ocp.phase import (
    PhaseResult,
    build_phase,
    refine,
    resample,
    result_from,
)
from monkeybar_pin.ocp.retry import Attempt, Rung, StepOutcome, solve_step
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


def _refined(spec: TraverseSpec, res: PhaseResult) -> tuple[PhaseResult, int]:
    """``res`` re-planned with more knots until it verifies (up to ``spec.refinements``)."""
    done = 0
    while done < spec.refinements and _needs_refinement(spec, res):
        done += 1
        res = refine(res, spec.transcription, spec.solver)
    return res, done


def _phase_start(graph: PhaseGraph, p: int, results: list[PhaseResult]) -> PhaseSpec:
    """Phase ``p`` with its start taken from the end of the previous one through the edge."""
    ph = graph.phases[p]
    if p > 0:
        prev, edge = results[-1], graph.edges[p - 1]
        x_next = edge.apply(np.concatenate([prev.q[-1], prev.v[-1]]))
        nq = ph.robot.nq
        ph = replace(ph, start=(x_next[:nq] - graph.wraps[p - 1], x_next[nq:]))
    return ph


def _solve_one(spec: TraverseSpec, graph: PhaseGraph, p: int, results: list[PhaseResult],
               warm: list[WarmStart] | None, pose: int | None = None,
               ) -> tuple[PhaseResult | None, int, StepOutcome | None]:
    """Solve phase ``p`` from the end of the previous one, refining it as needed.

    Without a warm start the phase goes through the retry ladder
    (:func:`~monkeybar_pin.ocp.retry.solve_step`), ending in catch pose ``pose`` if
    given. Returns the result (``None`` if the ladder kept nothing), the refinement
    rounds and the ladder's outcome (``None`` for a warm start that converged).
    """
    ph = _phase_start(graph, p, results)
    outcome = None
    res: PhaseResult | None = None
    if warm is not None:
        nlp, block = build_phase(ph, spec.transcription)
        warm_guess(nlp, block, warm[p])
        with contextlib.suppress(PlanningFailed):
            w, report = solve_nlp(nlp, spec.solver)
            res = result_from(nlp, block, w, report, spec.solver.verify)
    if res is None:
        outcome = solve_step(ph, spec.transcription, spec.solver, guess=spec.guess,
                             seed=spec.seed + p, budget=spec.retry_budget, pose=pose,
                             finish=lambda r: _refined(spec, r))
        return outcome.result, outcome.refinements, outcome
    return (*_refined(spec, res), outcome)


def _backtrack(graph: PhaseGraph, p: int, results: list[PhaseResult],
               forced: dict[int, list[int]]) -> int | None:
    """The phase to re-solve in another catch pose when phase ``p`` cannot start, or ``None``.

    The previous phase ends in one of its target's catch poses; each pose it has
    not yet been asked for is tried once (``forced`` records them).
    """
    if p == 0:
        return None
    prev = results[p - 1]
    done = forced.setdefault(p - 1, [branch_index(prev.spec, prev.q[-1])])
    left = [b for b in range(catch_pose_count(prev.spec)) if b not in done]
    if not left:
        return None
    done.append(left[0])
    return p - 1


def _check_reach(spec: TraverseSpec, graph: PhaseGraph, p: int,
                 results: list[PhaseResult]) -> None:
    """Fail phase ``p`` at once, diagnosed, if no catch pose of its bar can be held."""
    ph = _phase_start(graph, p, results)
    if reach_problem(ph, spec.transcription) is not None:
        i = graph.grip_bars[p]
        raise diagnosed_failure(ph, spec.transcription, spec.solver, (i, i + 1), (), None, None)


def _last_resort(spec: TraverseSpec, graph: PhaseGraph, p: int, results: list[PhaseResult],
                 tried: list[Attempt], outcome: StepOutcome | None) -> tuple[PhaseResult, int]:
    """Phase ``p`` rescued from its relaxed-torque solve, else its diagnosed failure.

    Raises:
        PlanningFailed: Naming the step, what was tried and the diagnosis.
    """
    ph = _phase_start(graph, p, results)
    tr, solver = spec.transcription, spec.solver
    relaxed = relaxed_step(ph, tr, solver)
    limits = np.asarray(ph.robot.torque_limits, dtype=float)
    res, done = None, 0
    if relaxed is not None and np.all(relaxed[0] <= limits * (1 + TORQUE_SLACK)):
        res = rescue(ph, tr, solver, relaxed[1])
    if res is not None:
        try:
            res, done = _refined(spec, res)
        except PlanningFailed:
            res = None
    if res is None:
        i = graph.grip_bars[p]
        raise diagnosed_failure(ph, tr, solver, (i, i + 1), tuple(tried),
                                outcome.error if outcome is not None else None, relaxed)
    tried.append(Attempt(Rung("relaxed", spec.seed + p, None, res.spec.knots / ph.knots),
                         res.report.status, True, branch_index(ph, res.q[-1]), False,
                         res.effort, res.duration, res.report.solve_time))
    return res, done


def _solve_sequential(spec: TraverseSpec, graph: PhaseGraph,
                      warm: list[WarmStart] | None = None,
                      progress: Progress | None = None, label: str = "solved",
                      ) -> tuple[list[PhaseResult], PlanStats]:
    results: list[PhaseResult] = []
    refinements: list[int] = []
    tried: list[list[Attempt]] = [[] for _ in graph.phases]
    ladder_time = [0.0 for _ in graph.phases]
    forced: dict[int, list[int]] = {}
    p = 0
    while p < len(graph.phases):
        pose = forced[p][-1] if p in forced else None
        _check_reach(spec, graph, p, results)
        res, done, outcome = _solve_one(spec, graph, p, results, warm, pose)
        if outcome is not None:
            tried[p] += outcome.attempts
            ladder_time[p] += outcome.wall_time
        if res is None:
            back = _backtrack(graph, p, results, forced)
            if back is not None:
                del results[back:], refinements[back:]
                p = back
                continue
            res, done = _last_resort(spec, graph, p, results, tried[p], outcome)
        refinements.append(done)
        results.append(res)
        _report_phase(progress, label, p, graph, res)
        p += 1
    stats = PlanStats.sequential([r.report for r in results], refinements)
    return results, replace(stats, attempts=tuple(tuple(t) for t in tried),
                            ladder_times=tuple(ladder_time))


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
    tried: dict[str, Any] = {}
    given, given_arrays = spec, arrays
    if arrays is None and spec.graph_seed == "phases":
        # Seeds are verified and refined like a sequential plan, so the graph
        # starts from (and stays in) the sequential plan's basin.
        rest = replace(spec, catch="rest", mode="sequential")
        seeds, seed_stats = _solve_sequential(rest, build_graph(rest), progress=progress,
                                              label="seeded")
        seeding = SeedStats(seed_stats.reports, seed_stats.refinements)
        tried = {"attempts": seed_stats.attempts, "ladder_times": seed_stats.ladder_times}
        graph = build_graph(spec, [r.spec.knots for r in seeds],
                            [r.spec.dt_goal for r in seeds])
        arrays = [r.warm_start() for r in seeds]
        spec = _warm_solver(spec)  # the seeds solve every phase; start IPOPT close to them
    try:
        results, report = _solve_graph(spec, graph, arrays)
        refined, results, stats = _refine_graph(spec, results, PlanStats.graph(report))
    except PlanningFailed:
        if given.retry_budget <= 0 or given_arrays is not None:
            raise
        return _graph_fallback(given, progress)
    if progress is not None:
        rep = results[0].report
        worst = max((r.verification.max_state_error for r in results
                     if r.verification is not None), default=float("nan"))
        progress(f"graph NLP ({rep.n_variables} variables, {len(results)} phases): "
                 f"{rep.status}, {rep.iterations} iterations, "
                 f"{1e3 * rep.solve_time:.0f} ms, {stats.refinement_rounds} "
                 f"refinement rounds, verified error {worst:.1e}")
    return refined or graph, results, replace(stats, seeding=seeding, **tried)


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
    seeds, seed_stats = _solve_sequential(seq, base, progress=progress, label="re-seeded")
    tried: dict[str, Any] = {"attempts": seed_stats.attempts,
                             "ladder_times": seed_stats.ladder_times}
    graph = build_graph(spec, [r.spec.knots for r in seeds], [r.spec.dt_goal for r in seeds])
    warm = _warm_solver(spec)
    try:
        results, report = _solve_graph(warm, graph, [r.warm_start() for r in seeds])
        refined, results, stats = _refine_graph(warm, results, PlanStats.graph(report))
    except PlanningFailed:
        return base, seeds, replace(seed_stats, fallback="sequential", **tried)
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
