"""Route choice over a handhold field: the cheapest chain of steps, planned as one DIRCOL.

A layer above the chain planner (:func:`~monkeybar_pin.ocp.planning.planner.plan_traverse`),
``docs/route.md`` states the rules and what they guarantee:

1. **Steps.** Between every pair of bars, each registered step kind
   (:data:`STEP_KINDS`; ``"swing"``: a swing within reach) says whether the step is
   feasible (:func:`~monkeybar_pin.ocp.planning.field.step_refusal` for a swing).
2. **Edge costs from primitives.** A phase's cost is the objective of the verified
   plan of that phase alone (:func:`primitive_cost`): from the start bar, the swing-up
   from the dead hang (a 2-bar layout); from any other bar, the bar-to-bar swing from
   rest in the previous phase's hanging catch pose between the bar behind and the bar
   gripped, mapped through the catch edge as the route's plan starts it. A phase that
   is not the route's last is an edge only
   if it ends in the hanging catch pose (no whole turn off it) and was solved by the
   planner's own ladder (not its relaxed-torque rescue): then the route's
   phase-by-phase plan solves exactly these phases, from exactly these starts. Costs
   are cached by step kind, the offsets of the bar behind and of the target (rounded
   to 1e-4 reach), the gripping robot's structure (topology, link parameters, torque
   limits) and the plan settings. A primitive that fails or is not verified is not
   an edge.
3. **Search.** Dijkstra over (bar behind, bar gripped, gripping hand) states
   (:func:`search_route`): the route it returns minimises the sum of its phases'
   costs, each solved alone, over all sequences of feasible steps from the start to
   the goal.
4. **Plan.** The route's bars become a :class:`~monkeybar_pin.ocp.planning.layout.BarLayout`
   planned by :func:`~monkeybar_pin.ocp.planning.planner.plan_traverse` (all phases in one
   DIRCOL in graph mode) and verified, or refused.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, replace

import numpy as np

from monkeybar_pin.errors import InvalidParameter, PlanningFailed
from monkeybar_pin.ocp.planning.field import HandholdField
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.planning.primitives import (
    PrimitiveCache,
    plan_cost,
    primitive_cost,
    primitive_key,
    robot_key,
    settings_key,
)
from monkeybar_pin.ocp.planning.route_steps import (
    STEP_KINDS,
    FlightStep,
    StepKind,
    SwingStep,
    feasible_steps,
    kinds_of,
    register_step,
)
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.rerooting import reroot

__all__ = ["STEP_KINDS", "FlightStep", "NoRoute", "PrimitiveCache", "Route", "RoutePlan",
           "StepKind", "SwingStep", "default_steps", "feasible_steps", "plan_cost", "plan_route",
           "primitive_cost", "primitive_key", "register_step", "robot_key", "route_spec",
           "search_route", "settings_key"]

Progress = Callable[[str], None]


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


State = tuple[int, int, int, Hashable]
"""(bar behind or -1 at the dead hang, bar gripped, hand 0/1, the key of the flight
whose catch the robot is in, or ``None``: at rest in the catch pose)."""


def default_steps(spec: TraverseSpec) -> tuple[str, ...]:
    """Step kinds of a route when none are named (flights with ``allow_flight``)."""
    return ("swing", "flight") if spec.allow_flight else ("swing",)


def search_route(field: HandholdField, spec: TraverseSpec,
                 steps: tuple[str, ...] | None = None, cache: PrimitiveCache | None = None,
                 progress: Progress | None = None) -> Route:
    """The route from ``field.start`` to ``field.goal`` of least summed phase cost.

    Dijkstra over (bar behind, bar gripped, gripping hand, flight arrived by) states: a
    phase's cost depends on where its swing starts (the catch pose between the two
    bars, or the state a catch from flight left) as well as on its target. A state's
    outgoing phases are planned when it is settled, so states costlier to reach than
    the goal are never expanded.

    Raises:
        NoRoute: No sequence of feasible, verified steps reaches the goal.
    """
    kinds = kinds_of(default_steps(spec) if steps is None else steps)
    cache = PrimitiveCache() if cache is None else cache
    robots = (spec.robot, reroot(spec.robot))
    graph = feasible_steps(spec.robot, field, kinds)
    bars = field.array
    start: State = (-1, field.start, 0, None)
    dist: dict[State, float] = {start: 0.0}
    back: dict[State, tuple[State, StepKind, float]] = {}
    heap: list[tuple[float, int, State]] = [(0.0, 0, start)]
    count, done = itertools.count(1), set()
    while heap:
        d, _, state = heapq.heappop(heap)
        if state in done:
            continue
        done.add(state)
        prev, bar, hand, after = state
        if bar == field.goal:
            return _unwind(state, back)
        behind = None if prev < 0 else bars[prev] - bars[bar]
        for j, kind in graph[bar]:
            if j == prev:
                continue  # back onto the bar the free hand holds (or just left): no swing
            ahead = bars[j] - bars[bar]
            c = primitive_cost(spec, kind, robots[hand], behind, ahead, cache,
                               last=j == field.goal, after=after)
            if c is None:
                continue
            flew = (primitive_key(spec, kind, robots[hand], behind, ahead, after)
                    if kind.flies else None)
            nxt: State = (bar, j, 1 - hand, flew)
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


def plan_route(field: HandholdField, spec: TraverseSpec, steps: tuple[str, ...] | None = None,
               cache: PrimitiveCache | None = None,
               progress: Progress | None = None) -> RoutePlan:
    """Choose the cheapest route over ``field`` and plan it as one traverse, verified.

    Args:
        field: The bars, start and goal.
        spec: Plan settings (its robot; its layout and start are replaced).
        steps: Step kinds allowed (names in :data:`STEP_KINDS`); ``None``:
            :func:`default_steps` (flights with ``spec.allow_flight``).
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
