"""Route choice over a handhold field: the cheapest chain of steps, planned as one DIRCOL.

A layer above the chain planner (:func:`~monkeybar_pin.ocp.planner.plan_traverse`),
``docs/route.md`` states the rules and what they guarantee:

1. **Steps.** Between every pair of bars, each registered step kind
   (:data:`STEP_KINDS`; ``"swing"``: a swing within reach) says whether the step is
   feasible (:func:`~monkeybar_pin.ocp.field.step_refusal` for a swing).
2. **Edge costs from primitives.** A phase's cost is the objective of the verified
   plan of that phase alone (:func:`primitive_cost`): from the start bar, the swing-up
   from the dead hang (a 2-bar layout); from any other bar, the bar-to-bar swing from
   rest in the catch pose between the bar behind and the bar gripped (a 3-bar layout
   started on two bars). Both are exactly the phase the route's phase-by-phase plan
   solves. Costs are cached by step kind, the offsets of the bar behind and of the
   target (rounded to 1e-4 reach), the gripping robot's structure (topology, link
   parameters, torque limits) and the plan settings. A primitive that fails or is
   not verified is not an edge.
3. **Search.** Dijkstra over (bar behind, bar gripped, gripping hand) states
   (:func:`search_route`): the route it returns minimises the sum of its phases'
   costs, each solved alone, over all sequences of feasible steps from the start to
   the goal.
4. **Plan.** The route's bars become a :class:`~monkeybar_pin.ocp.layout.BarLayout`
   planned by :func:`~monkeybar_pin.ocp.planner.plan_traverse` (all phases in one
   DIRCOL in graph mode) and verified, or refused.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Protocol

import numpy as np
import pinocchio as pin

from monkeybar_pin._fields import spec_dict
from monkeybar_pin.errors import InvalidParameter, PlanningFailed, UnreachableBar
from monkeybar_pin.ocp.field import HandholdField, step_refusal
from monkeybar_pin.ocp.graph import Start, TraverseSpec
from monkeybar_pin.ocp.layout import BarLayout
from monkeybar_pin.ocp.planner import plan_traverse
from monkeybar_pin.ocp.trajectory import Trajectory
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import link_parameters, topology_key
from monkeybar_pin.robot.rerooting import reroot

Progress = Callable[[str], None]


class StepKind(Protocol):
    """A kind of step between two bars (the registry's entries)."""

    @property
    def name(self) -> str:
        """The kind's name in :data:`STEP_KINDS` (e.g. ``"swing"``)."""

    def refusal(self, robot: Robot, field: HandholdField, i: int, j: int) -> str | None:
        """Why the step from bar ``i`` to bar ``j`` is infeasible, or ``None``."""

    def prepare(self, spec: TraverseSpec) -> TraverseSpec:
        """The plan settings this kind of step is planned with (primitive and route)."""


@dataclass(frozen=True)
class SwingStep:
    """A swing within reach: release the back hand, swing, catch the target bar."""

    name: str = "swing"

    def refusal(self, robot: Robot, field: HandholdField, i: int, j: int) -> str | None:
        """The reach, "above the robot" and clearance checks of :mod:`~monkeybar_pin.ocp.field`."""
        return step_refusal(robot, field, i, j)

    def prepare(self, spec: TraverseSpec) -> TraverseSpec:
        """A swing is planned as the chain planner plans it."""
        return spec


STEP_KINDS: dict[str, StepKind] = {"swing": SwingStep()}
"""Step kinds by name; another kind (e.g. a flight across a gap) registers here."""


def register_step(kind: StepKind) -> None:
    """Add ``kind`` to :data:`STEP_KINDS` (by its name)."""
    STEP_KINDS[kind.name] = kind


def _kinds(names: tuple[str, ...]) -> tuple[StepKind, ...]:
    if not names:
        raise InvalidParameter("a route needs at least one step kind, e.g. ('swing',)")
    unknown = [n for n in names if n not in STEP_KINDS]
    if unknown:
        raise InvalidParameter(f"unknown step kind {unknown[0]!r}; known: {tuple(STEP_KINDS)}")
    return tuple(STEP_KINDS[n] for n in names)


@lru_cache(maxsize=64)
def _hand_symmetric(robot: Robot) -> bool:
    """Whether ``robot`` rooted at either hand has the same dynamics in its own angles.

    Compared on seeded configurations: link lengths, torque limits, mass matrix,
    gravity and the free hand's position (then either hand's primitives are one).
    """
    other = reroot(robot)
    if (robot.nq != other.nq or not np.allclose(list(robot.link_lengths.values()),
                                                 list(other.link_lengths.values()))
            or not np.allclose(robot.torque_limits, other.torque_limits)):
        return False
    rng = np.random.default_rng(0)
    da, db = robot.model.createData(), other.model.createData()
    for q in rng.uniform(-np.pi, np.pi, (4, robot.nq)):
        for f in (pin.crba, pin.computeGeneralizedGravity):
            if not np.allclose(f(robot.model, da, q), f(other.model, db, q), atol=1e-9):
                return False
    return True


def robot_key(robot: Robot, source: Robot) -> Hashable:
    """Cache key of the gripping ``robot`` (``source`` or its re-rooted twin).

    The topology and link parameters (rounded to 1e-9); a hand-symmetric robot's twin
    shares the source's key.
    """
    if robot is not source and _hand_symmetric(source):
        robot = source
    return (topology_key(robot), tuple(np.round(link_parameters(robot), 9)),
            tuple(np.asarray(robot.torque_limits, dtype=float)))


def settings_key(spec: TraverseSpec) -> Hashable:
    """The plan settings a primitive's cost depends on (everything but robot and bars)."""
    return repr((spec_dict(spec.transcription), spec.catch, spec.swing_up_knots,
                 spec.swing_knots, spec.guess, spec.seed, spec.max_state_error,
                 spec.refinements, spec.retry_budget, spec.catch_poses, spec.solver))


def plan_cost(traj: Trajectory) -> float:
    """The objective of a plan: the whole-graph NLP's, or the sum of its phases'."""
    s = traj.stats
    if s["mode"] == "graph":
        return float(s["report"]["cost"])
    return float(sum(p["cost"] for p in s["phases"]))


@dataclass
class PrimitiveCache:
    """Primitive costs by key (``None``: the primitive failed or was not verified).

    Attributes:
        costs: Cost per key.
        solved: Primitives planned (cache misses).
        hits: Look-ups answered from the cache.
        solve_time: Wall time spent planning primitives [s].
    """

    costs: dict[Hashable, float | None] = field(default_factory=dict)
    solved: int = 0
    hits: int = 0
    solve_time: float = 0.0


def _primitive_spec(spec: TraverseSpec, kind: StepKind, grip: Robot,
                    behind: np.ndarray | None, ahead: np.ndarray) -> TraverseSpec:
    d = (float(ahead[0]), float(ahead[1]))
    start: Start
    if behind is None:
        layout, start = BarLayout(((0.0, 0.0), d)), "dead_hang"
    else:
        layout = BarLayout(((float(behind[0]), float(behind[1])), (0.0, 0.0), d))
        start = "two_bars"
    return kind.prepare(replace(spec, robot=grip, layout=layout, start=start,
                                mode="sequential", terms=()))


def _rounded(offset: np.ndarray | None, resolution: float) -> tuple[int, ...] | None:
    if offset is None:
        return None
    return tuple(int(v) for v in np.round(np.asarray(offset, dtype=float) / resolution))


def primitive_cost(spec: TraverseSpec, kind: StepKind, grip: Robot, behind: np.ndarray | None,
                   ahead: np.ndarray, cache: PrimitiveCache) -> float | None:
    """The cost of one phase of a route (module docstring, rule 2), cached.

    Args:
        spec: The route's plan settings (robot = the source robot).
        kind: The step kind.
        grip: The robot gripping the phase's bar (the source or its re-rooted twin).
        behind: The bar the free hand holds at the phase's start, relative to the
            gripping bar (x, z) [m]; ``None`` for the route's first phase (the
            swing-up from the dead hang).
        ahead: The target bar relative to the gripping bar (x, z) [m].
        cache: The cache to read and fill.

    Returns:
        The verified phase's objective, or ``None`` if it fails or is not verified.
    """
    resolution = 1e-4 * spec.robot.reach
    key = (kind.name, _rounded(behind, resolution), _rounded(ahead, resolution),
           robot_key(grip, spec.robot), settings_key(spec))
    if key in cache.costs:
        cache.hits += 1
        return cache.costs[key]
    t0 = time.perf_counter()
    try:
        cost: float | None = plan_cost(plan_traverse(
            _primitive_spec(spec, kind, grip, behind, ahead)))
    except (PlanningFailed, UnreachableBar):
        cost = None
    cache.solved += 1
    cache.solve_time += time.perf_counter() - t0
    cache.costs[key] = cost
    return cost


@dataclass(frozen=True)
class Route:
    """A route over a field.

    Attributes:
        bars: Field indices of the route's bars, start first, goal last.
        kinds: Step kind of each step.
        costs: Primitive cost of each step.
    """

    bars: tuple[int, ...]
    kinds: tuple[str, ...]
    costs: tuple[float, ...]

    @property
    def cost(self) -> float:
        """Sum of the steps' primitive costs (what the search minimises)."""
        return float(sum(self.costs))


def feasible_steps(robot: Robot, field: HandholdField, kinds: tuple[StepKind, ...],
                   ) -> dict[int, list[tuple[int, StepKind]]]:
    """For each bar, the bars a step leaves it for, with the step's kind (first kind wins)."""
    out: dict[int, list[tuple[int, StepKind]]] = {i: [] for i in range(len(field))}
    for i, j in itertools.permutations(range(len(field)), 2):
        for kind in kinds:
            if kind.refusal(robot, field, i, j) is None:
                out[i].append((j, kind))
                break
    return out


State = tuple[int, int, int]  # (bar behind or -1 at the dead hang, bar gripped, hand 0/1)


def search_route(field: HandholdField, spec: TraverseSpec, steps: tuple[str, ...] = ("swing",),
                 cache: PrimitiveCache | None = None, progress: Progress | None = None,
                 ) -> Route:
    """The route from ``field.start`` to ``field.goal`` of least summed phase cost.

    Dijkstra over (bar behind, bar gripped, gripping hand) states: a phase's cost
    depends on where its swing starts (the catch pose between the two bars) as well
    as on its target. A state's outgoing phases are planned when it is settled, so
    states costlier to reach than the goal are never expanded.

    Raises:
        NoRoute: No sequence of feasible, verified steps reaches the goal.
    """
    kinds = _kinds(steps)
    cache = PrimitiveCache() if cache is None else cache
    robots = (spec.robot, reroot(spec.robot))
    graph = feasible_steps(spec.robot, field, kinds)
    bars = field.array
    start: State = (-1, field.start, 0)
    dist: dict[State, float] = {start: 0.0}
    back: dict[State, tuple[State, StepKind, float]] = {}
    heap: list[tuple[float, int, State]] = [(0.0, 0, start)]
    count, done = itertools.count(1), set()
    while heap:
        d, _, state = heapq.heappop(heap)
        if state in done:
            continue
        done.add(state)
        prev, bar, hand = state
        if bar == field.goal:
            return _unwind(state, back)
        behind = None if prev < 0 else bars[prev] - bars[bar]
        for j, kind in graph[bar]:
            if j == prev:
                continue  # back onto the bar the free hand holds: no swing
            c = primitive_cost(spec, kind, robots[hand], behind, bars[j] - bars[bar], cache)
            if c is None:
                continue
            nxt: State = (bar, j, 1 - hand)
            if d + c < dist.get(nxt, np.inf):
                dist[nxt], back[nxt] = d + c, (state, kind, c)
                heapq.heappush(heap, (d + c, next(count), nxt))
        if progress is not None:
            progress(f"route search: bar {bar} (from {prev}) settled at cost {d:.3f} "
                     f"({cache.solved} phases planned, {cache.hits} cached)")
    raise NoRoute(field, {s[1] for s in done})


def _unwind(state: State, back: dict[State, tuple[State, StepKind, float]]) -> Route:
    bars, kinds, costs = [state[1]], [], []
    while state in back:
        state, kind, c = back[state]
        bars.append(state[1])
        kinds.append(kind.name)
        costs.append(c)
    return Route(tuple(reversed(bars)), tuple(reversed(kinds)), tuple(reversed(costs)))


class NoRoute(PlanningFailed):
    """No route of feasible, verified steps reaches the goal bar.

    Attributes:
        goal: The goal bar.
        closest: The reachable bar nearest to the goal.
        gap: Its distance to the goal [m].
    """

    def __init__(self, field: HandholdField, reached: set[int]) -> None:
        bars = field.array
        self.goal = field.goal
        self.closest = min(reached, key=lambda i: float(np.linalg.norm(bars[i] - bars[field.goal])))
        self.gap = float(np.linalg.norm(bars[self.closest] - bars[field.goal]))
        super().__init__("NoRoute", {}, None, reason="route", diagnosis=(
            f"no route of feasible steps reaches goal bar {field.goal}; the closest "
            f"reachable bar is {self.closest}, {self.gap:.3f} m from it: add a bar "
            "between them or move the goal"))


@dataclass(frozen=True, eq=False)
class RoutePlan:
    """A planned route.

    Attributes:
        route: The route the search chose.
        spec: The traverse planned (the route's bars as a chain layout).
        trajectory: The verified plan.
        cost: Its objective (the final solve's).
        search_time: Wall time of the search, primitives included [s].
        plan_time: Wall time of the final plan [s].
        primitives: Primitives planned; ``hits``: cache look-ups answered.
    """

    route: Route
    spec: TraverseSpec
    trajectory: Trajectory
    cost: float
    search_time: float
    plan_time: float
    primitives: int
    hits: int


def route_spec(field: HandholdField, spec: TraverseSpec, route: Route) -> TraverseSpec:
    """``spec`` on the route's bars (prepared by every step kind the route uses)."""
    out = replace(spec, layout=field.layout(route.bars), start="dead_hang")
    for name in dict.fromkeys(route.kinds):
        out = STEP_KINDS[name].prepare(out)
    return out


def plan_route(field: HandholdField, spec: TraverseSpec, steps: tuple[str, ...] = ("swing",),
               cache: PrimitiveCache | None = None,
               progress: Progress | None = None) -> RoutePlan:
    """Choose the cheapest route over ``field`` and plan it as one traverse, verified.

    Args:
        field: The bars, start and goal.
        spec: Plan settings (its robot; its layout and start are replaced).
        steps: Step kinds allowed (names in :data:`STEP_KINDS`).
        cache: Primitive costs to reuse and fill (e.g. across fields).
        progress: Called with one line per settled bar and per solve.

    Raises:
        InvalidParameter: Bars inside each other for the robot, user terms (not
            supported on routes), or an unknown step kind.
        NoRoute: No route reaches the goal.
        PlanningFailed: The route's plan fails or is not verified.
    """
    if spec.terms:
        raise InvalidParameter("user terms are not supported on a route over a handhold field "
                               "(their phase indices depend on the route); remove [[terms]]")
    field.check_spacing(spec.robot)
    cache = PrimitiveCache() if cache is None else cache
    solved, hits = cache.solved, cache.hits
    t0 = time.perf_counter()
    route = search_route(field, spec, steps, cache, progress)
    t1 = time.perf_counter()
    if progress is not None:
        progress(f"route {' -> '.join(map(str, route.bars))}: primitive cost "
                 f"{route.cost:.3f}; planning it as one traverse")
    planned = route_spec(field, spec, route)
    traj = plan_traverse(planned, progress=progress)
    return RoutePlan(route, planned, traj, plan_cost(traj), t1 - t0, time.perf_counter() - t1,
                     cache.solved - solved, cache.hits - hits)
