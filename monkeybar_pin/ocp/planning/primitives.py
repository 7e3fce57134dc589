"""Primitives of the route search: one phase planned alone, its cost cached.

:func:`primitive_cost` plans one phase of a route as the chain planner would plan it
inside the route (``docs/route.md``): the swing-up from the dead hang on a 2-bar
layout, or a swing from the previous phase's hanging catch pose between the bar
behind and the bar gripped, mapped through the catch edge; a flight step is the
ricochetal step (swing, release, flight, catch) from the same start, and a phase
after a flight starts from the state its catch left. Its cost is the verified plan's
objective (:func:`plan_cost`), cached in a :class:`PrimitiveCache` by step kind,
offsets (or the flight it follows), robot structure (:func:`robot_key`) and plan
settings (:func:`settings_key`).
"""

from __future__ import annotations

import time
from collections.abc import Hashable
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
import pinocchio as pin

from monkeybar_pin._fields import spec_dict
from monkeybar_pin.errors import PlanningFailed, UnreachableBar
from monkeybar_pin.ocp.planning.branches import HANGING, branch_index
from monkeybar_pin.ocp.planning.flight_plan import _phase_spec, _wrapped, solve_flight_step
from monkeybar_pin.ocp.planning.graph import PhaseGraph, TraverseSpec, build_graph
from monkeybar_pin.ocp.planning.guess import goal_configurations
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse, verified
from monkeybar_pin.ocp.planning.route_steps import StepKind
from monkeybar_pin.ocp.planning.sequential import solve_sequential
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.flight_edges import FlightCatch
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import link_parameters, topology_key
from monkeybar_pin.robot.rerooting import RootSwap, reroot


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
                 spec.refinements, spec.retry_budget, spec.catch_poses, spec.solver,
                 spec.flight_knots, spec.max_impulse))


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
        costs: Cost and the catch pose the phase ended in (0: hanging) per key.
        ends: State after each flight's catch, ``(q, v)`` of the catching robot
            [rad, rad/s], per key (where the route's next phase starts).
        solved: Primitives planned (cache misses).
        hits: Look-ups answered from the cache.
        solve_time: Wall time spent planning primitives [s].
    """

    costs: dict[Hashable, tuple[float, int] | None] = field(default_factory=dict)
    ends: dict[Hashable, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    solved: int = 0
    hits: int = 0
    solve_time: float = 0.0


def _swing_up(spec: TraverseSpec, kind: StepKind, ahead: np.ndarray,
              ) -> tuple[float, np.ndarray, bool]:
    """The route's first phase: the swing-up from the dead hang, on a 2-bar layout."""
    layout = BarLayout(((0.0, 0.0), (float(ahead[0]), float(ahead[1]))))
    traj = plan_traverse(kind.prepare(replace(spec, layout=layout, start="dead_hang",
                                              mode="sequential", terms=())))
    return plan_cost(traj), traj.q[-1], False


def _chain(spec: TraverseSpec, kind: StepKind, grip: Robot, behind: np.ndarray | None,
           ahead: tuple[float, float]) -> tuple[TraverseSpec, int]:
    """The short traverse a later phase is planned in, and that phase's index.

    The bars behind, gripped and target (and, for the source robot's phases, one bar
    mirrored behind them), from the dead hang.
    """
    if behind is None:
        return kind.prepare(replace(spec, layout=BarLayout(((0.0, 0.0), ahead)),
                                    start="dead_hang", mode="sequential", terms=())), 0
    b = (float(behind[0]), float(behind[1]))
    # The source robot grips the even phases of a route, its re-rooted twin the odd ones.
    k = 2 if grip is spec.robot else 1
    pts = ((2 * b[0], 2 * b[1]), b, (0.0, 0.0), ahead) if k == 2 else (b, (0.0, 0.0), ahead)
    return kind.prepare(replace(spec, layout=BarLayout(pts), start="dead_hang",
                                mode="sequential", terms=())), k


def _swing(spec: TraverseSpec, kind: StepKind, grip: Robot, behind: np.ndarray,
           ahead: np.ndarray, start: tuple[np.ndarray, np.ndarray] | None = None,
           ) -> tuple[float, np.ndarray, bool]:
    """A later phase, from the catch pose the route's plan starts it in.

    The bars behind, gripped and target are laid out as a traverse of the source
    robot from the dead hang (:func:`_chain`), so the swing's start is the previous
    phase's hanging catch pose mapped through the catch edge, exactly as in the route;
    only that swing is solved (the chain planner's phase-by-phase solve). ``start``:
    the state it starts in instead, after a catch from flight [rad, rad/s].

    Returns:
        The verified phase's objective, its end angles [rad] and whether only the
        relaxed-torque rescue kept it.

    Raises:
        PlanningFailed: The phase fails or is not verified.
    """
    if start is not None:  # after a flight, whose bar may lie beyond reach: the layout
        behind = -np.asarray(ahead, dtype=float)  # only places the phase (its start is given)
    chain, k = _chain(spec, kind, grip, behind, (float(ahead[0]), float(ahead[1])))
    graph = build_graph(chain)
    q0 = graph.nominal_starts[k]
    phase = replace(graph.phases[k], start=(q0, np.zeros(grip.nv)) if start is None else start,
                    index=0, other_bars=(), bars=())
    results, stats = solve_sequential(chain, PhaseGraph((phase,), (), (k,), (), (q0,)))
    res = verified(results[0])
    ver = res.verification
    if ver is None or not ver.max_state_error <= spec.max_state_error:
        raise PlanningFailed("Unverified", {}, None, reason="verification")
    rescued = any(a.rung.guess == "relaxed" for a in stats.attempts[0])
    return float(res.report.cost), res.q[-1], rescued


def _flight(spec: TraverseSpec, kind: StepKind, grip: Robot, behind: np.ndarray | None,
            ahead: np.ndarray, start: tuple[np.ndarray, np.ndarray] | None,
            ) -> tuple[float, tuple[np.ndarray, np.ndarray]]:
    """A ricochetal step, as the chain planner plans it in the route (verified).

    One NLP over its swing and flight.
    It starts where the route's phase starts: the dead hang, the hanging catch pose
    between the bar behind and the bar gripped (phase ``k`` of :func:`_chain`'s
    traverse, whose last bar is replaced by the mirror of the bar behind, within
    reach, to lay out the phases before it), or ``start`` after a catch from flight.

    Returns:
        The step's objective and the state after the catch, ``(q, v)`` of the
        catching robot [rad, rad/s].

    Raises:
        PlanningFailed: The step fails or is not verified.
    """
    target = (float(ahead[0]), float(ahead[1]))
    chain, k = _chain(spec, kind, grip, behind, target)
    if start is None and k > 0:
        mirror = (-float(behind[0]), -float(behind[1]))  # type: ignore[index]
        laid = replace(chain, layout=BarLayout((*chain.layout.bars[:-1], mirror)))
        start = (build_graph(laid).nominal_starts[k], np.zeros(grip.nv))
    if start is None:
        start = (np.zeros(grip.nq), np.zeros(grip.nv))
    other = reroot(spec.robot) if grip is spec.robot else spec.robot
    catch = FlightCatch(grip, other, RootSwap.between(grip, other), spec.max_impulse)
    ph = replace(_phase_spec(chain, grip, k, k, start, False, True), other_bars=(), bars=())
    unit = solve_flight_step(chain, ph, k, k, catch)
    if not unit.pulls:
        raise PlanningFailed("Unverified", {}, None, reason="verification")
    q, v = catch.apply(unit.flight.q[-1], unit.flight.v[-1])
    return float(unit.report.cost), (_wrapped(np.asarray(q, dtype=float), other),
                                     np.asarray(v, dtype=float))


def _end_pose(grip: Robot, ahead: np.ndarray, q_end: np.ndarray) -> int:
    """The catch pose the primitive ended in (0: hanging), or -1 if a whole turn off it.

    A phase that ends a turn away from its catch pose (the robot swung over the bar)
    would start the route's next phase a turn away from where that phase's primitive
    starts.
    """
    target = (float(ahead[0]), float(ahead[1]))
    pose = branch_index(PhaseSpec(grip, target), q_end)
    nominal = goal_configurations(grip, target)[pose]
    return pose if np.allclose(q_end, nominal, atol=1e-4) else -1


def _rounded(offset: np.ndarray | None, resolution: float) -> tuple[int, ...] | None:
    if offset is None:
        return None
    return tuple(int(v) for v in np.round(np.asarray(offset, dtype=float) / resolution))


def primitive_key(spec: TraverseSpec, kind: StepKind, grip: Robot, behind: np.ndarray | None,
                  ahead: np.ndarray, after: Hashable | None = None) -> Hashable:
    """The cache key of a phase (:func:`primitive_cost`'s arguments)."""
    resolution = 1e-4 * spec.robot.reach
    start = ("after", after) if after is not None else _rounded(behind, resolution)
    return (kind.name, start, _rounded(ahead, resolution), robot_key(grip, spec.robot),
            settings_key(spec))


def primitive_cost(spec: TraverseSpec, kind: StepKind, grip: Robot, behind: np.ndarray | None,
                   ahead: np.ndarray, cache: PrimitiveCache, last: bool = True,
                   after: Hashable | None = None) -> float | None:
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
        last: The route ends with this phase. A swing that is not the last is an edge
            only if it ends in the hanging catch pose, the pose the next phase's
            primitive starts from (so the route's own plan solves the same phases).
        after: The key of the flight whose catch the phase starts from (its state in
            ``cache.ends``), or ``None``.

    Returns:
        The verified phase's objective, or ``None`` if it fails, is not verified, is
        (after the swing-up) kept only by the planner's relaxed-torque rescue, or (a
        swing, not ``last``) ends in another catch pose.
    """
    key = primitive_key(spec, kind, grip, behind, ahead, after)
    if key in cache.costs:
        cache.hits += 1
    else:
        t0 = time.perf_counter()
        start = cache.ends[after] if after is not None else None
        try:
            if kind.flies:
                cost, cache.ends[key] = _flight(spec, kind, grip, behind, ahead, start)
                cache.costs[key] = (cost, HANGING)  # the next phase starts from its end
            else:
                # A later phase kept only by the relaxed-torque rescue is not an edge: in
                # a route the planner would first re-solve the previous phase into its
                # other catch pose (the swing-up has no phase before it).
                cost, q_end, rescued = (_swing_up(spec, kind, ahead) if behind is None
                                        else _swing(spec, kind, grip, behind, ahead, start))
                cache.costs[key] = None if rescued else (cost, _end_pose(grip, ahead, q_end))
        except (PlanningFailed, UnreachableBar):
            cache.costs[key] = None
        cache.solved += 1
        cache.solve_time += time.perf_counter() - t0
    hit = cache.costs[key]
    if hit is None or (hit[1] != HANGING and not last):
        return None
    return hit[0]
