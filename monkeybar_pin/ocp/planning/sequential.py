"""Phase-by-phase solving: each phase from the end of the previous one, through its edge.

The paper's Algorithm 1, and the seeding of graph mode. Each phase goes through the
retry ladder (:mod:`~monkeybar_pin.ocp.planning.retry`) and is re-planned with more knots
until it verifies; a phase that cannot start from the previous catch pose sends the
planner back to re-solve that phase into its other pose; a phase that still fails
gets the relaxed-torque rescue or its diagnosis (:mod:`~monkeybar_pin.ocp.planning.diagnose`).

:func:`solve_by_cost` instead keeps, for every catch pose of every bar, the cheapest
plan that ends there, and returns the cheapest pose sequence over the whole traverse.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.branches import branch_index, catch_pose_count
from monkeybar_pin.ocp.planning.diagnose import (
    TORQUE_SLACK,
    diagnosed_failure,
    reach_problem,
    relaxed_step,
    rescue,
)
from monkeybar_pin.ocp.planning.graph import PhaseGraph, TraverseSpec
from monkeybar_pin.ocp.planning.guess import WarmStart, warm_guess
from monkeybar_pin.ocp.planning.phase import (
    UNIFORM_FACTOR,
    PhaseResult,
    build_phase,
    combined,
    refine,
    resample,
    result_from,
)
from monkeybar_pin.ocp.planning.retry import (
    Attempt,
    Rung,
    StepOutcome,
    merit,
    solve_step,
)
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.result.stats import PlanStats
from monkeybar_pin.ocp.result.verify import catch_offset
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec, nominal_steps
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.ocp.transcription.schemes import get_scheme, uniform_steps
from monkeybar_pin.ocp.transcription.solve import solve_nlp
from monkeybar_pin.ocp.transcription.terms import moved_grip

Progress = Callable[[str], None]


def needs_refinement(spec: TraverseSpec, result: PhaseResult) -> bool:
    """Whether ``result`` needs a finer mesh.

    It re-integrates with an error above ``spec.max_state_error``, or violates a path
    term between its nodes.
    """
    ver = result.verification
    return ver is not None and (not ver.max_state_error <= spec.max_state_error
                                or ver.path_violated)


def report_phase(progress: Progress | None, label: str, p: int, graph: PhaseGraph,
                  res: PhaseResult) -> None:
    """One progress line for a solved phase (nothing without ``progress``)."""
    if progress is None:
        return
    ver = res.verification
    err = f", verified error {ver.max_state_error:.1e}" if ver is not None else ""
    i = graph.grip_bars[p]
    progress(f"{label} phase {p} (bar {i} -> {i + 1}): {res.report.status}, "
             f"{res.report.iterations} iterations, {1e3 * res.report.solve_time:.0f} ms, "
             f"{res.spec.knots} knots{err}")


def refined(spec: TraverseSpec, res: PhaseResult) -> tuple[PhaseResult, int]:
    """``res`` re-planned on a mesh refined where its error is, until it verifies.

    Up to ``spec.refinements`` rounds (:func:`~monkeybar_pin.ocp.planning.phase.refine`).
    """
    done = 0
    tol, tr = spec.max_state_error, spec.transcription
    while done < spec.refinements and needs_refinement(spec, res):
        done += 1
        new = refine(res, tr, spec.solver, tolerance=tol)
        if diverged(new, res, tol):  # the better mesh refined uniformly instead
            ph, warm = uniform_refinement(res, tol, tr)
            nlp, block = build_phase(ph, tr)
            warm_guess(nlp, block, warm)
            with contextlib.suppress(PlanningFailed):
                w, report = solve_nlp(nlp, spec.solver)
                new = result_from(nlp, block, w, combined(report, new.report),
                                  spec.solver.verify)
        res = new
    return res, done


def _error(res: PhaseResult) -> float:
    ver = res.verification
    return math.inf if ver is None else float(ver.max_state_error)


def diverged(new: PhaseResult, old: PhaseResult, tolerance: float) -> bool:
    """Whether a locally refined mesh re-integrates worse than the mesh it came from.

    The solver may move the motion between rounds (each step is free within its
    bounds), so splitting where the error was and merging where it was not can
    chase a corner around the phase; such a round is taken back.
    """
    return (new.spec.steps is not None and _error(new) > tolerance
            and not _error(new) < _error(old))


def uniform_refinement(res: PhaseResult, tolerance: float, tr: Transcription,
                       ) -> tuple[PhaseSpec, WarmStart]:
    """``res`` on a uniform mesh with as many 1.5x steps as its error asks, and its guess.

    The nominal step is the mean of the phase's nominal steps, shrunk by the interval
    factor (:func:`~monkeybar_pin.ocp.transcription.schemes.uniform_steps`); the
    duration bounds stay.
    """
    spec = res.spec
    tr = resolved(tr, spec.robot)
    dt = float(np.mean(nominal_steps(spec, tr)))
    intervals = spec.knots - 1
    order = get_scheme(res.scheme).local_order
    for _ in range(uniform_steps(_error(res), tolerance, order, UNIFORM_FACTOR)):
        intervals = int(np.ceil(UNIFORM_FACTOR * intervals))
    new = replace(spec, knots=intervals + 1, steps=None,
                  dt_goal=dt * (spec.knots - 1) / intervals)
    return new, resample(res, intervals + 1)


def phase_start(graph: PhaseGraph, p: int, results: list[PhaseResult]) -> PhaseSpec:
    """Phase ``p`` with its start taken from the end of the previous one through the edge."""
    ph = graph.phases[p]
    if p > 0:
        prev, edge = results[-1], graph.edges[p - 1]
        x_next = edge.apply(np.concatenate([prev.q[-1], prev.v[-1]]))
        nq = ph.robot.nq
        ph = replace(ph, start=(x_next[:nq] - graph.wraps[p - 1], x_next[nq:]))
        # A catch box on position: the next grip is where the hand caught.
        ph = moved_grip(ph, catch_offset(prev.spec, prev.q[-1]))
    return ph


def solve_one(spec: TraverseSpec, graph: PhaseGraph, p: int, results: list[PhaseResult],
               warm: list[WarmStart] | None, pose: int | None = None,
               progress: Progress | None = None,
               ) -> tuple[PhaseResult | None, int, StepOutcome | None]:
    """Solve phase ``p`` from the end of the previous one, refining it as needed.

    Without a warm start the phase goes through the retry ladder
    (:func:`~monkeybar_pin.ocp.planning.retry.solve_step`), ending in catch pose ``pose`` if
    given; each rung after the first is a ``progress`` line. Returns the result
    (``None`` if the ladder kept nothing), the refinement rounds and the ladder's
    outcome (``None`` for a warm start that converged).
    """
    ph = phase_start(graph, p, results)
    outcome = None
    res: PhaseResult | None = None
    if warm is not None:
        nlp, block = build_phase(ph, spec.transcription)
        warm_guess(nlp, block, warm[p])
        with contextlib.suppress(PlanningFailed):
            w, report = solve_nlp(nlp, spec.solver)
            res = result_from(nlp, block, w, report, spec.solver.verify)
    if res is None:
        i = graph.grip_bars[p]

        said: list[Attempt] = []

        def rung(att: Attempt) -> None:
            what = "retry" if said else "first solve"
            said.append(att)
            if progress is not None:
                progress(f"  phase {p} (bar {i} -> {i + 1}) {what}: {att.label()} "
                         f"({1e3 * att.solve_time:.0f} ms)")

        outcome = solve_step(ph, spec.transcription, spec.solver, guess=spec.guess,
                             seed=spec.seed + p, budget=spec.retry_budget, pose=pose,
                             finish=lambda r: refined(spec, r), report=rung,
                             tolerance=spec.max_state_error)
        return outcome.result, outcome.refinements, outcome
    return (*refined(spec, res), outcome)


def backtrack(graph: PhaseGraph, p: int, results: list[PhaseResult],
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


def check_reach(spec: TraverseSpec, graph: PhaseGraph, p: int,
                 results: list[PhaseResult]) -> None:
    """Fail phase ``p`` at once, diagnosed, if no catch pose of its bar can be held."""
    ph = phase_start(graph, p, results)
    if reach_problem(ph, spec.transcription) is not None:
        i = graph.grip_bars[p]
        raise diagnosed_failure(ph, spec.transcription, spec.solver, (i, i + 1), (), None, None)


def last_resort(spec: TraverseSpec, graph: PhaseGraph, p: int, results: list[PhaseResult],
                 tried: list[Attempt], outcome: StepOutcome | None) -> tuple[PhaseResult, int]:
    """Phase ``p`` rescued from its relaxed-torque solve, else its diagnosed failure.

    Raises:
        PlanningFailed: Naming the step, what was tried and the diagnosis.
    """
    ph = phase_start(graph, p, results)
    tr, solver = spec.transcription, spec.solver
    relaxed = relaxed_step(ph, tr, solver)
    limits = np.asarray(ph.robot.torque_limits, dtype=float)
    res, done = None, 0
    if relaxed is not None and np.all(relaxed[0] <= limits * (1 + TORQUE_SLACK)):
        res = rescue(ph, tr, solver, relaxed[1])
    if res is not None:
        try:
            res, done = refined(spec, res)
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


def solve_sequential(spec: TraverseSpec, graph: PhaseGraph,
                      warm: list[WarmStart] | None = None,
                      progress: Progress | None = None, label: str = "solved",
                      ) -> tuple[list[PhaseResult], PlanStats]:
    """Solve the phases in order, each from the end of the previous one.

    Args:
        spec: The traverse.
        graph: Its phase graph.
        warm: One initial guess per phase (a previous plan), or ``None``: the ladder.
        progress: Called with one line per solved phase.
        label: First word of those lines.

    Returns:
        The phases' results and the statistics (with what each phase tried).

    Raises:
        PlanningFailed: The diagnosed failure of a phase nothing rescued.
    """
    results: list[PhaseResult] = []
    refinements: list[int] = []
    tried: list[list[Attempt]] = [[] for _ in graph.phases]
    ladder_time = [0.0 for _ in graph.phases]
    forced: dict[int, list[int]] = {}
    p = 0
    while p < len(graph.phases):
        pose = forced[p][-1] if p in forced else None
        check_reach(spec, graph, p, results)
        res, done, outcome = solve_one(spec, graph, p, results, warm, pose, progress)
        if outcome is not None:
            tried[p] += outcome.attempts
            ladder_time[p] += outcome.wall_time
        if res is None:
            back = backtrack(graph, p, results, forced)
            if back is not None:
                if progress is not None:
                    progress(f"  phase {p} cannot start from phase {back}'s catch pose: "
                             f"re-solving phase {back} into another")
                del results[back:], refinements[back:]
                p = back
                continue
            res, done = last_resort(spec, graph, p, results, tried[p], outcome)
        refinements.append(done)
        results.append(res)
        report_phase(progress, label, p, graph, res)
        p += 1
    stats = PlanStats.sequential([r.report for r in results], refinements)
    return results, replace(stats, attempts=tuple(tuple(t) for t in tried),
                            ladder_times=tuple(ladder_time))


Path = tuple[float, list[PhaseResult], list[int]]
"""A partial plan: its merit so far, its phases and their refinement rounds."""


def solve_by_cost(spec: TraverseSpec, graph: PhaseGraph, progress: Progress | None = None,
                  label: str = "solved") -> tuple[list[PhaseResult], PlanStats]:
    """Phase by phase over every catch pose; the cheapest pose sequence is kept.

    A forward dynamic programme over the catch poses (elbow branches): for each pose
    of the current bar it keeps the cheapest plan ending there, and solves the next
    phase from each kept plan as :func:`solve_sequential` would, then into each
    pose of the next bar (the retry ladder held to that pose; another local optimum
    may be cheaper). With rest catches the phases are independent given the poses, so
    this is the cheapest sequence of the solved phases over all pose sequences; with
    impact catches each kept plan carries its own end velocity. About
    ``poses (poses + 1)`` times the solves of :func:`solve_sequential`, which it
    falls back to when no pose of a bar can be reached (so that failure is
    diagnosed as usual).
    """
    paths: list[Path] = [(0.0, [], [])]
    tried: list[list[Attempt]] = [[] for _ in graph.phases]
    ladder_time = [0.0 for _ in graph.phases]
    for p in range(len(graph.phases)):
        best: dict[int, Path] = {}
        for cost, results, rounds in paths:
            start = phase_start(graph, p, results)
            if reach_problem(start, spec.transcription) is not None:
                continue
            for pose in [None, *range(catch_pose_count(start))]:
                res, done, outcome = solve_one(spec, graph, p, results, None, pose, progress)
                if outcome is not None:
                    tried[p] += outcome.attempts
                    ladder_time[p] += outcome.wall_time
                if res is None:
                    continue
                end = branch_index(res.spec, res.q[-1])
                total = cost + merit(res, spec.transcription)
                if end not in best or total < best[end][0]:
                    best[end] = (total, [*results, res], [*rounds, done])
        if not best:
            return solve_sequential(spec, graph, progress=progress, label=label)
        paths = [best[k] for k in sorted(best)]
        if progress is not None:
            costs = ", ".join(f"pose {k}: {best[k][0]:.4g}" for k in sorted(best))
            progress(f"{label} phase {p} (bar {graph.grip_bars[p]} -> "
                     f"{graph.grip_bars[p] + 1}) into every catch pose: {costs}")
    _, results, rounds = min(paths, key=lambda path: path[0])
    stats = PlanStats.sequential([r.report for r in results], rounds)
    return results, replace(stats, attempts=tuple(tuple(t) for t in tried),
                            ladder_times=tuple(ladder_time))
