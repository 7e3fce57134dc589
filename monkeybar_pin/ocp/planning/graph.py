"""The phase graph of a traverse, and the one NLP it becomes.

Nodes are phases (the swing-up, then bar-to-bar swings), each with the model
rooted at the hand holding its bar: the source robot and its re-rooted twin
alternate. Edges are catch maps (:mod:`monkeybar_pin.ocp.transcription.edges`), looked up in the
catch registry by :attr:`TraverseSpec.catch`. :func:`build_graph` lays the graph
out; :func:`build_traverse` writes all of it into one inspectable
:class:`~monkeybar_pin.ocp.transcription.nlp.NLP` without solving it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._fields import check_types, field_table, jsonable, shown, spec_dict
from monkeybar_pin.errors import InvalidParameter, ModelStructureError, ProblemTooLarge
from monkeybar_pin.ocp.planning.guess import (
    WarmStart,
    goal_configuration,
    seed_guess,
    warm_guess,
    wrap_centre,
)
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.result.verify import DEFAULT_TOLERANCE
from monkeybar_pin.ocp.transcription.dircol import (
    PhaseBlock,
    PhaseSpec,
    add_phase,
    phase_numbers,
    phase_structure,
)
from monkeybar_pin.ocp.transcription.edges import CATCH_EDGES, CatchEdge, catch_edge
from monkeybar_pin.ocp.transcription.nlp import NLP, Templates
from monkeybar_pin.ocp.transcription.problem import MAX_NLP_VARIABLES, SolverOptions, Transcription
from monkeybar_pin.ocp.transcription.schemes import get_scheme
from monkeybar_pin.ocp.transcription.terms import Term, check_grips, check_terms
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import RootSwap, reroot

Start = Literal["dead_hang", "two_bars"]
Mode = Literal["graph", "sequential"]
GuessKind = Literal["auto", "linear", "noise"]
GraphSeed = Literal["phases", "direct"]
CatchPoses = Literal["hanging", "cheapest"]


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
        max_state_error: Verification tolerance [rad, rad/s]: the one bound on the
            re-integrated per-interval state error. A phase above it is refined
            (up to ``refinements`` rounds), and a plan still above it is not a
            success: :func:`~monkeybar_pin.ocp.planning.planner.plan_traverse` raises
            :class:`~monkeybar_pin.errors.PlanningFailed` with the plan attached.
        refinements: Largest number of such refinement rounds per solve stage: per
            phase in sequential mode; in graph mode the phase-by-phase seeds are
            refined up to this many times, then the whole graph up to this many
            rounds more.
        retry_budget: Wall-time budget of each phase's retry ladder [s] (other
            guesses, catch poses and wider horizons, tried only when the first
            solve fails or ends in a flipped catch pose); 0 disables the ladder.
        catch_poses: How the catch pose (elbow branch) of each bar is chosen:
            ``"hanging"`` prefers the hanging pose, keeping the flipped one only where
            the hanging one fails or costs more; ``"cheapest"`` solves every phase into
            every catch pose and keeps the cheapest sequence over the whole traverse
            (about four times the phase solves).
        terms: User costs and constraints (:class:`~monkeybar_pin.ocp.transcription.terms.Term`),
            each on every phase or on the phases it names (``docs/terms.md``).
        allow_flight: Cross a bar beyond the robot's reach by a ricochetal step: a
            swing that ends in a release, a flight (both hands free) and a catch from
            flight with an inelastic impact (``docs/flight.md``). The other steps stay
            swings; without such a gap the plan is the same as without the option.
        flight_knots: Knots of each flight phase, or ``None``: from the robot's fall
            time over its reach at the nominal step
            (:func:`~monkeybar_pin.ocp.transcription.flight.flight_knots`).
    """

    robot: Robot
    layout: BarLayout
    start: Start = "dead_hang"
    catch: str = "rest"
    mode: Mode = "graph"
    swing_up_knots: int = 30
    swing_knots: int = 20
    transcription: Transcription = field(default_factory=Transcription)
    solver: SolverOptions = field(default_factory=SolverOptions)
    max_impulse: float | None = None
    guess: GuessKind = "auto"
    seed: int = 0
    graph_seed: GraphSeed = "phases"
    max_state_error: float = DEFAULT_TOLERANCE
    refinements: int = 3
    retry_budget: float = 30.0
    catch_poses: CatchPoses = "hanging"
    terms: tuple[Term, ...] = ()
    allow_flight: bool = False
    flight_knots: int | None = None

    def __post_init__(self) -> None:
        check_types(self)
        if self.flight_knots is not None and self.flight_knots < 3:
            raise InvalidParameter(f"flight_knots must be an integer >= 3 or None, got "
                                   f"{self.flight_knots}")
        n_phases = len(self.layout) - (1 if self.start == "dead_hang" else 2)
        object.__setattr__(self, "terms", check_terms(self.terms, n_phases))
        check_grips(self.terms, n_phases, self.mode)
        # The step, scheme and weights left unset come from the robot's own scales.
        object.__setattr__(self, "transcription", resolved(self.transcription, self.robot))
        if self.catch not in CATCH_EDGES:
            raise InvalidParameter(
                f"catch must be one of {tuple(CATCH_EDGES)}, got {self.catch!r}")
        if not isinstance(self.layout, BarLayout):
            raise InvalidParameter("layout must be a BarLayout")
        if not (isinstance(self.max_state_error, (int, float))
                and 0 < self.max_state_error < math.inf):
            raise InvalidParameter("max_state_error must be a tolerance > 0 and finite "
                                   f"[rad, rad/s], got {shown(self.max_state_error)}")
        if self.max_impulse is not None and not 0 < self.max_impulse < math.inf:
            raise InvalidParameter(
                f"max_impulse must be > 0 N s and finite, or None, got {shown(self.max_impulse)}")
        for name in ("refinements", "seed"):
            if getattr(self, name) < 0:
                raise InvalidParameter(f"{name} must be an integer >= 0, got {getattr(self, name)}")
        if not (isinstance(self.retry_budget, (int, float)) and 0 <= self.retry_budget < math.inf):
            raise InvalidParameter(
                f"retry_budget must be a finite time >= 0 [s], got {shown(self.retry_budget)}")
        if self.start == "two_bars" and len(self.layout) < 3:
            raise InvalidParameter("starting on two bars needs at least three bars")
        last, length = list(self.robot.link_lengths.items())[-1]
        if length < 1e-9:  # a property of the robot, not of the plan options
            raise ModelStructureError(
                f"robot {self.robot.name!r} has no hand past its last joint: the free hand "
                f"{self.robot.free_hand_frame!r} sits on the axis of "
                f"{self.robot.chain_joints[-1]!r} (link {last!r} has no tip link), so it "
                "reaches only a circle round the grip; add a fixed tip link at the hand "
                "and name it with free_hand_frame=...")

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary (stored with the trajectory), one entry per field.

        The robot is given by name, the layout as ``bars``, and the transcription's
        fields are inlined.
        """
        out: dict[str, Any] = {}
        for name, info in field_table(TraverseSpec).items():
            value = getattr(self, name)
            if name == "robot":
                out[name] = value.name
            elif name == "layout":
                out["bars"] = [list(b) for b in value.bars]
            elif info.nested is Transcription:
                out.update(spec_dict(value))
            else:
                out[name] = jsonable(value)
        return out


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


def _wrap_offset(q: NDArray[np.float64], centre: NDArray[np.float64]) -> NDArray[np.float64]:
    """Whole turns [rad] taking ``q`` to within pi of ``centre`` (:func:`wrap_centre`)."""
    return 2 * np.pi * np.round((np.asarray(q, dtype=float) - centre) / (2 * np.pi))


def nlp_size(spec: TraverseSpec, knots: Sequence[int]) -> int:
    """Decision variables of the largest NLP the plan solves.

    Graph mode solves every phase in one NLP, sequential mode one phase at a time.
    Per phase of N knots: the knot states and torques, per interval the midpoint
    torque and the interior node states of the scheme, and the time steps (one per
    interval, or one duration with ``time_mode="shared"``). Implicit dynamics add
    their acceleration variables, which this count leaves out.

    Args:
        spec: The traverse.
        knots: Knots of each phase.
    """
    robot, scheme = spec.robot, get_scheme(spec.transcription.scheme_name)
    nx, nu = robot.nq + robot.nv, robot.nu
    per_interval = (nu if scheme.uses_midpoint else 0) + nx * len(scheme.interior)
    shared = spec.transcription.time_mode == "shared"
    sizes = [n * (nx + nu) + (n - 1) * per_interval + (1 if shared else n - 1) for n in knots]
    return sum(sizes) if spec.mode == "graph" else max(sizes, default=0)


def check_size(spec: TraverseSpec, knots: Sequence[int]) -> None:
    """Refuse a plan whose largest NLP exceeds :data:`MAX_NLP_VARIABLES`.

    Raises:
        ProblemTooLarge: Naming the estimated size and the limit.
    """
    size = nlp_size(spec, knots)
    if size > MAX_NLP_VARIABLES:
        raise ProblemTooLarge(size, MAX_NLP_VARIABLES, len(knots), max(knots), spec.mode)


def build_graph(spec: TraverseSpec, knots: Sequence[int] | None = None,
                dt_goals: Sequence[float | None] | None = None,
                steps: Sequence[tuple[float, ...] | None] | None = None) -> PhaseGraph:
    """Lay out the phases and edges of ``spec`` (checks reachability of every step).

    Args:
        spec: The traverse.
        knots: Knots per phase, overriding ``swing_up_knots``/``swing_knots``.
        dt_goals: Nominal step per phase [s] (``None``: the transcription's).
        steps: Nominal steps per interval of each phase [s] (a refined mesh), or
            ``None``.

    Raises:
        ProblemTooLarge: The plan's NLP would exceed :data:`MAX_NLP_VARIABLES`.
        UnreachableBar: Naming the first step whose bar is out of reach.
    """
    first = 0 if spec.start == "dead_hang" else 1
    n_phases = len(spec.layout) - 1 - first
    if knots is None:
        knots = [spec.swing_up_knots if (p == 0 and first == 0) else spec.swing_knots
                 for p in range(n_phases)]
    check_size(spec, knots)
    a = spec.robot
    b = reroot(a)
    swap = RootSwap.between(a, b)
    edge_cls = catch_edge(spec.catch)
    forward = edge_cls.build(a, b, swap, spec.max_impulse)
    backward = edge_cls.build(b, a, swap.inverse(), spec.max_impulse)
    bars = spec.layout.array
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
        ph = PhaseSpec(robot, tuple(target), knots[p], fixed,
                       end_at_rest=edge_cls.rest_required or last,
                       other_bars=others, index=p,
                       dt_goal=None if dt_goals is None else dt_goals[p],
                       steps=None if steps is None else steps[p],
                       terms=tuple(t for t in spec.terms if t.applies(p)),
                       origin=tuple(bars[i]),
                       bars=tuple(tuple(bars[j] - bars[i]) for j in range(len(bars))
                                  if j not in (i, i + 1)))
        phases.append(ph)
        starts.append(q_start)
        if not last:
            edge = forward if p % 2 == 0 else backward
            q_end = goal_configuration(robot, target)
            q_next = np.asarray(edge.position_map(q_end), dtype=float).ravel()
            wraps.append(_wrap_offset(q_next, wrap_centre(b if p % 2 == 0 else a)))
            q_start = q_next - wraps[-1]
            edges.append(edge)
    return PhaseGraph(tuple(phases), tuple(edges), tuple(first + p for p in range(n_phases)),
                      tuple(wraps), tuple(starts))


def build_traverse(spec: TraverseSpec, graph: PhaseGraph | None = None,
                   warm: Sequence[WarmStart] | None = None) -> tuple[NLP, list[PhaseBlock]]:
    """Transcribe a whole traverse into one inspectable NLP (no solve).

    Every phase of the graph becomes a DIRCOL block; each catch edge becomes the
    equality constraint ``start(p + 1) = edge(end(p))`` (with the phase's angle
    wrap as an NLP parameter) plus the edge's own constraints.

    Args:
        spec: The traverse.
        graph: Its phase graph (default: :func:`build_graph` of ``spec``).
        warm: One initial guess per phase; default: ``spec.guess`` seeded with
            ``spec.seed + p``.

    Returns:
        The NLP and the phases' blocks, in order.

    Raises:
        UnreachableBar: If a step's bar is out of reach.
    """
    graph = build_graph(spec) if graph is None else graph
    tr = spec.transcription
    key = (tuple(phase_structure(ph, tr) for ph in graph.phases),
           tuple(e.structure() for e in graph.edges))
    hit = TEMPLATES.get(key)
    if hit is not None:
        nlp = hit[0]
        blocks = [replace(b, spec=ph) for b, ph in zip(hit[1], graph.phases, strict=True)]
        for p, ph in enumerate(graph.phases):
            phase_numbers(nlp, ph, tr, f"phase{p}")
        for e, edge in enumerate(graph.edges):
            _edge_numbers(nlp, edge, graph.wraps[e], e)
    else:
        nlp, blocks = NLP(), []
        for p, ph in enumerate(graph.phases):
            blocks.append(add_phase(nlp, ph, tr, f"phase{p}"))
            if p > 0:
                _link(nlp, blocks[-2], blocks[-1], graph.edges[p - 1], graph.wraps[p - 1], p - 1)
        TEMPLATES.put(key, nlp, blocks)
    for p, block in enumerate(blocks):
        if warm is not None:
            warm_guess(nlp, block, warm[p])
        else:
            seed_guess(nlp, block, spec.guess, spec.seed + p, q0=graph.nominal_starts[p])
    return nlp, blocks


TEMPLATES = Templates()
"""Whole-traverse NLPs by structure (phases and edges): a traverse of a known
structure (another layout, robot variant or start) only rewrites numbers."""


def _edge_numbers(nlp: NLP, edge: CatchEdge, wrap_value: NDArray[np.float64], e: int) -> None:
    """The numbers of edge ``e``: the angle wrap and the source's link parameters."""
    nlp.set_parameter(f"edge{e}/theta", edge.link_parameters())
    nlp.set_parameter(f"edge{e}/wrap", wrap_value)


def _link(nlp: NLP, prev: PhaseBlock, block: PhaseBlock, edge: CatchEdge,
          wrap_value: NDArray[np.float64], e: int) -> None:
    """Constrain ``block``'s start to ``edge`` applied to ``prev``'s end."""
    nq = prev.spec.robot.nq
    q_end, v_end = prev.X[-1, :nq].T, prev.X[-1, nq:].T
    theta = nlp.parameter(f"edge{e}/theta", edge.theta_size, 1)
    q_next, v_next = edge.parametric_function()(q_end, v_end, theta)
    wrap = nlp.parameter(f"edge{e}/wrap", nq, 1)
    nlp.structure.append(edge.structure())
    nlp.constrain(f"edge{e}", block.X[0, :].T - ca.vertcat(q_next - wrap, v_next))
    edge.add_constraints(nlp, f"edge{e}", q_end, v_end, theta)
    _edge_numbers(nlp, edge, wrap_value, e)
