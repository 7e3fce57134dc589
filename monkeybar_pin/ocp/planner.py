"""The phase-graph planner: a whole traverse as one DIRCOL (or phase by phase).

Nodes are phases (the swing-up, then bar-to-bar swings), each with the model
rooted at the hand holding its bar: the source robot and its re-rooted twin
alternate. Edges are catch maps (:mod:`monkeybar_pin.ocp.edges`). In ``graph`` mode
all phases and edges form one NLP; in ``sequential`` mode (the paper's Algorithm 1)
each phase is solved alone, its start taken from the previous end through the edge.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.dircol import PhaseBlock, PhaseSpec, add_phase
from monkeybar_pin.ocp.edges import CatchEdge, ImpactCatch, RestCatch
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.guess import goal_configuration, seed_guess, warm_guess
from monkeybar_pin.ocp.layout import BarLayout
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.ocp.nlp import NLP
from monkeybar_pin.ocp.phase import (
    PhaseResult,
    build_phase,
    refine,
    resample,
    result_from,
    solve_phase,
)
from monkeybar_pin.ocp.problem import SolverOptions, Transcription
from monkeybar_pin.robot.rerooting import RootSwap, reroot
from monkeybar_pin.ocp.solve import solve_nlp
from monkeybar_pin.ocp.trajectory import FRAME_NAMES, Trajectory

Start = Literal["dead_hang", "two_bars"]
Catch = Literal["rest", "impact"]
Mode = Literal["graph", "sequential"]


@dataclass(frozen=True, eq=False)
class TraverseSpec:
    """A traverse to plan.

    Attributes:
        robot: The source robot (its URDF root is the first gripping hand).
        layout: The bars, in order.
        start: ``"dead_hang"`` (hanging still below bar 0, swing up to bar 1) or
            ``"two_bars"`` (at rest holding bar 1, the free hand on bar 0).
        catch: ``"rest"`` (zero velocity at each catch, the paper) or ``"impact"``
            (catch with velocity; inelastic impact at the new grip).
        mode: ``"graph"`` (one NLP) or ``"sequential"`` (phase by phase).
        swing_up_knots: Knots of the swing-up phase.
        swing_knots: Knots of each bar-to-bar swing.
        transcription: Scheme, time mode, objective, weights, clearance.
        solver: IPOPT options.
        max_impulse: Bound on the impact impulse at each catch [N s] (impact only).
        guess: Initial guess kind (``"auto"``, ``"linear"`` or ``"noise"``).
        seed: Seed of the noise guess.
        graph_seed: How graph mode is initialised: ``"phases"`` (default) solves the
            rest-catch phases one by one and starts the whole NLP from them, which
            keeps the graph in the same basin as the sequential plan; ``"direct"``
            seeds every phase from ``guess`` and solves the whole NLP at once.
        max_state_error: Verification tolerance [rad, rad/s]: a phase whose
            re-integrated per-interval error exceeds it is re-planned with 1.5 times
            as many knots (``None`` disables refinement).
        refinements: Largest number of such refinement rounds per solve stage: per
            phase in sequential mode; in graph mode the phase-by-phase seeds are
            refined up to this many times, then the whole graph up to this many
            rounds more.
    """

    robot: Robot
    layout: BarLayout
    start: Start = "dead_hang"
    catch: Catch = "rest"
    mode: Mode = "graph"
    swing_up_knots: int = 30
    swing_knots: int = 20
    transcription: Transcription = field(default_factory=Transcription)
    solver: SolverOptions = field(default_factory=SolverOptions)
    max_impulse: float | None = None
    guess: str = "auto"
    seed: int = 0
    graph_seed: Literal["phases", "direct"] = "phases"
    max_state_error: float | None = 1e-3
    refinements: int = 3

    def __post_init__(self) -> None:
        for name, allowed in (("start", ("dead_hang", "two_bars")), ("catch", ("rest", "impact")),
                              ("mode", ("graph", "sequential")),
                              ("guess", ("auto", "linear", "noise")),
                              ("graph_seed", ("phases", "direct"))):
            if getattr(self, name) not in allowed:
                raise InvalidParameter(
                    f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if not isinstance(self.layout, BarLayout):
            raise InvalidParameter("layout must be a BarLayout")
        if self.max_state_error is not None and not self.max_state_error > 0:
            raise InvalidParameter(
                f"max_state_error must be > 0 or None, got {self.max_state_error!r}")
        if not isinstance(self.refinements, int) or self.refinements < 0:
            raise InvalidParameter(f"refinements must be an integer >= 0, got {self.refinements!r}")
        if self.start == "two_bars" and len(self.layout) < 3:
            raise InvalidParameter("starting on two bars needs at least three bars")
        missing = [n for n in FRAME_NAMES if n not in self.robot.frame_names]
        if missing:
            raise InvalidParameter(
                f"robot {self.robot.name!r} has no link {missing}: a traverse records the "
                f"world positions of {list(FRAME_NAMES)}; add massless links of those names "
                "fixed at the hands and the shoulder (see robots/acromonk.urdf)")

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary (stored with the trajectory)."""
        tr = self.transcription
        return {"robot": self.robot.name, "bars": [list(b) for b in self.layout.bars],
                "start": self.start, "catch": self.catch, "mode": self.mode,
                "swing_up_knots": self.swing_up_knots, "swing_knots": self.swing_knots,
                "scheme": tr.scheme, "time_mode": tr.time_mode, "objective": tr.objective,
                "dynamics": tr.dynamics, "dt_goal": tr.dt_goal,
                "weights": vars(tr.weights).copy(), "clearance": tr.clearance,
                "max_impulse": self.max_impulse, "guess": self.guess, "seed": self.seed,
                "graph_seed": self.graph_seed, "max_state_error": self.max_state_error,
                "refinements": self.refinements}


@dataclass(frozen=True, eq=False)
class PhaseGraph:
    """Phases (nodes) and catch edges of a traverse.

    Attributes:
        phases: Phase specs; ``phases[0].start`` is fixed, later starts come from edges.
        edges: ``edges[p]`` maps the end of phase p to the start of phase p + 1.
        grip_bars: Index of the bar gripped in each phase (the target is the next).
        wraps: Multiple of 2 pi subtracted from the edge output per phase start, so
            each phase starts with angles in (-pi, pi] (same configuration).
        nominal_starts: Rest start angles per phase (for guesses) [rad].
    """

    phases: tuple[PhaseSpec, ...]
    edges: tuple[CatchEdge, ...]
    grip_bars: tuple[int, ...]
    wraps: tuple[NDArray[np.float64], ...]
    nominal_starts: tuple[NDArray[np.float64], ...]

    @property
    def robots(self) -> tuple[Robot, ...]:
        """Robot (rooting) of each phase."""
        return tuple(p.robot for p in self.phases)


def _wrap_offset(q: NDArray[np.float64]) -> NDArray[np.float64]:
    return 2 * np.pi * np.round(np.asarray(q, dtype=float) / (2 * np.pi))


def build_graph(spec: TraverseSpec, knots: Sequence[int] | None = None,
                dt_goals: Sequence[float | None] | None = None) -> PhaseGraph:
    """Lay out the phases and edges of ``spec`` (checks reachability of every step).

    Args:
        spec: The traverse.
        knots: Knots per phase, overriding ``swing_up_knots``/``swing_knots``.
        dt_goals: Nominal step per phase [s] (``None``: the transcription's).

    Raises:
        UnreachableBar: Naming the first step whose bar is out of reach.
    """
    a = spec.robot
    b = reroot(a)
    swap = RootSwap.between(a, b)
    edge_cls = RestCatch if spec.catch == "rest" else ImpactCatch
    extra = {"max_impulse": spec.max_impulse} if spec.catch == "impact" else {}
    forward = edge_cls(a, b, swap, **extra)
    backward = edge_cls(b, a, swap.inverse(), **extra)
    bars = spec.layout.array
    first = 0 if spec.start == "dead_hang" else 1
    n_phases = len(bars) - 1 - first
    phases, edges, wraps, starts = [], [], [], []
    q_start = np.zeros(a.nq)
    if spec.start == "two_bars":
        q_start = goal_configuration(a, bars[0] - bars[1])
    for p in range(n_phases):
        i = first + p
        robot = a if p % 2 == 0 else b
        target = bars[i + 1] - bars[i]
        others = tuple(tuple(bars[j] - bars[i]) for j in range(len(bars))
                       if j not in (i - 1, i, i + 1))
        last = p == n_phases - 1
        fixed = (q_start, np.zeros(a.nv)) if p == 0 else None
        n = spec.swing_up_knots if (p == 0 and first == 0) else spec.swing_knots
        ph = PhaseSpec(robot, tuple(target), n if knots is None else int(knots[p]), fixed,
                       end_at_rest=spec.catch == "rest" or last,
                       other_bars=others, index=p,
                       dt_goal=None if dt_goals is None else dt_goals[p])
        phases.append(ph)
        starts.append(q_start)
        if not last:
            edge = forward if p % 2 == 0 else backward
            q_end = goal_configuration(robot, target)
            q_next = np.asarray(edge.position_map(q_end), dtype=float).ravel()
            wraps.append(_wrap_offset(q_next))
            q_start = q_next - wraps[-1]
            edges.append(edge)
    return PhaseGraph(tuple(phases), tuple(edges), tuple(first + p for p in range(n_phases)),
                      tuple(wraps), tuple(starts))


def _arrays(result: PhaseResult) -> dict[str, NDArray[np.float64] | None]:
    return {"x": np.hstack([result.q, result.v]), "u": result.tau, "um": result.tau_mid,
            "h": result.h, "a": result.a, "stages": result.stages}


def _solve_graph(spec: TraverseSpec, graph: PhaseGraph,
                 warm: list[dict[str, Any]] | None = None) -> tuple[list[PhaseResult], dict]:
    nlp = NLP()
    tr = spec.transcription
    blocks: list[PhaseBlock] = []
    for p, ph in enumerate(graph.phases):
        block = add_phase(nlp, ph, tr, f"phase{p}")
        if warm is not None:
            warm_guess(nlp, block, **warm[p])
        else:
            seed_guess(nlp, block, spec.guess, spec.seed + p, q0=graph.nominal_starts[p])
        if p > 0:
            prev, edge = blocks[-1], graph.edges[p - 1]
            nq = prev.spec.robot.nq
            q_end, v_end = prev.X[-1, :nq].T, prev.X[-1, nq:].T
            q_next, v_next = edge.casadi_function()(q_end, v_end)
            wrap = nlp.parameter(f"edge{p - 1}/wrap", nq, 1, graph.wraps[p - 1])
            nlp.structure.append(("edge", edge.kind, getattr(edge, "max_impulse", None)))
            mapped = ca.vertcat(q_next - wrap, v_next)
            nlp.constrain(f"edge{p - 1}", block.X[0, :].T - mapped)
            if isinstance(edge, ImpactCatch) and edge.max_impulse is not None:
                nlp.constrain(f"edge{p - 1}/impulse", edge.impulse_margin(q_end, v_end),
                              0.0, np.inf)
        blocks.append(block)
    w, report = solve_nlp(nlp, spec.solver, name="traverse")
    results = [result_from(nlp, b, w, report, spec.solver.verify) for b in blocks]
    return results, {"mode": "graph", "report": report.to_dict()}


def _needs_refinement(spec: TraverseSpec, result: PhaseResult) -> bool:
    ver = result.verification
    return (spec.max_state_error is not None and ver is not None
            and ver.max_state_error > spec.max_state_error)


Progress = Callable[[str], None]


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


def _solve_sequential(spec: TraverseSpec, graph: PhaseGraph,
                      warm: list[dict[str, Any]] | None = None,
                      progress: Progress | None = None, label: str = "solved",
                      ) -> tuple[list[PhaseResult], dict]:
    results: list[PhaseResult] = []
    refinements = []
    for p, ph in enumerate(graph.phases):
        if p > 0:
            prev, edge = results[-1], graph.edges[p - 1]
            x_next = edge.apply(np.concatenate([prev.q[-1], prev.v[-1]]))
            nq = ph.robot.nq
            start = (x_next[:nq] - graph.wraps[p - 1], x_next[nq:])
            ph = replace(ph, start=start)
        if warm is None:
            res = solve_phase(ph, spec.transcription, spec.solver, guess=spec.guess,
                              seed=spec.seed + p)
        else:
            nlp, block = build_phase(ph, spec.transcription)
            warm_guess(nlp, block, **warm[p])
            w, report = solve_nlp(nlp, spec.solver)
            res = result_from(nlp, block, w, report, spec.solver.verify)
        done = 0
        while done < spec.refinements and _needs_refinement(spec, res):
            done += 1
            res = refine(res, spec.transcription, spec.solver)
        refinements.append(done)
        results.append(res)
        _report_phase(progress, label, p, graph, res)
    return results, {"mode": "sequential", "refinements": refinements,
                     "phases": [r.report.to_dict() for r in results]}


WARM_START_IPOPT = {"warm_start_init_point": "yes", "mu_init": 1e-6,
                    "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9}
"""IPOPT settings for a start close to the solution (the user's ``ipopt`` options win)."""


def _warm_arrays(spec: TraverseSpec, warm: Trajectory,
                 ) -> tuple[list[int], list[float], list[dict[str, Any]]]:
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
        arrays.append({"x": np.hstack([warm.q[sl], warm.v[sl]]), "u": warm.tau[sl],
                       "um": None if np.isnan(mid).all() else mid,
                       "h": np.diff(warm.time[sl]), "a": warm.a[sl],
                       "stages": warm.stages[sl][:-1]})
    return knots, dts, arrays


def _refine_graph(spec: TraverseSpec, results: list[PhaseResult], stats: dict,
                  ) -> tuple[PhaseGraph | None, list[PhaseResult], dict]:
    """Re-solve the whole graph with refined phases until every phase verifies.

    Returns:
        The last graph built (``None`` if no refinement was needed), the results and
        the statistics.
    """
    rounds = 0
    graph = None
    earlier: list[dict[str, Any]] = []
    while rounds < spec.refinements and any(_needs_refinement(spec, r) for r in results):
        rounds += 1
        earlier.append(stats["report"])
        knots, dts, warm = [], [], []
        for r in results:
            n, dt = r.spec.knots, r.spec.dt_goal or spec.transcription.dt_goal
            if _needs_refinement(spec, r):
                intervals = int(np.ceil(1.5 * (n - 1)))
                dt, n = dt * (n - 1) / intervals, intervals + 1
                warm.append(resample(r, n))
            else:
                warm.append(_arrays(r))
            knots.append(n)
            dts.append(dt)
        graph = build_graph(spec, knots, dts)
        results, stats = _solve_graph(spec, graph, warm)
    stats["refinement_rounds"] = rounds
    stats["earlier_reports"] = earlier  # the graph solves before the last one
    return graph, results, stats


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
    graph = build_graph(spec)
    arrays = None
    if warm is not None:
        knots, dts, arrays = _warm_arrays(spec, warm)
        graph = build_graph(spec, knots, dts)
        spec = replace(spec, solver=replace(
            spec.solver, ipopt={**WARM_START_IPOPT, **dict(spec.solver.ipopt)}))
    if spec.mode == "graph":
        seeding: dict[str, Any] = {}
        if arrays is None and spec.graph_seed == "phases":
            # Seeds are verified and refined like a sequential plan, so the graph
            # starts from (and stays in) the sequential plan's basin.
            rest = replace(spec, catch="rest", mode="sequential")
            seeds, seeding = _solve_sequential(rest, build_graph(rest), progress=progress,
                                               label="seeded")
            graph = build_graph(spec, [r.spec.knots for r in seeds],
                                [r.spec.dt_goal for r in seeds])
            arrays = [_arrays(r) for r in seeds]
            # The seeds solve every phase; start IPOPT close to them.
            spec = replace(spec, solver=replace(
                spec.solver, ipopt={**WARM_START_IPOPT, **dict(spec.solver.ipopt)}))
        results, stats = _solve_graph(spec, graph, arrays)
        refined, results, stats = _refine_graph(spec, results, stats)
        if progress is not None:
            rep = results[0].report
            worst = max((r.verification.max_state_error for r in results
                         if r.verification is not None), default=float("nan"))
            progress(f"graph NLP ({rep.n_variables} variables, {len(results)} phases): "
                     f"{rep.status}, {rep.iterations} iterations, "
                     f"{1e3 * rep.solve_time:.0f} ms, {stats['refinement_rounds']} "
                     f"refinement rounds, verified error {worst:.1e}")
        graph = refined or graph
        if seeding:
            stats["seed_phases"] = seeding["phases"]
            stats["seed_solve_time"] = float(sum(r["solve_time"] for r in seeding["phases"]))
            stats["seed_refinements"] = seeding["refinements"]
    else:
        results, stats = _solve_sequential(spec, graph, arrays, progress=progress)
    stats["warm_start"] = warm is not None
    from monkeybar_pin.ocp.assemble import assemble

    stats["wall_time"] = time.perf_counter() - t0
    return assemble(spec, graph, results, stats)
