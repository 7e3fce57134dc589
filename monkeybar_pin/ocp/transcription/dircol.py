"""One brachiation phase transcribed by direct collocation (DIRCOL).

A phase is the robot hanging from one bar (the root of its model) and swinging
its free hand to a target bar. :func:`add_phase` writes the phase's variables,
defects, boundary conditions, limits and cost into an
:class:`~monkeybar_pin.ocp.transcription.nlp.NLP` and returns a :class:`PhaseBlock`
through which other phases or edges can link to its start and end states.
The phase graph planner stitches many blocks; a
single phase is built by :func:`build_phase`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin._fields import check_types
from monkeybar_pin.errors import InvalidParameter, UnreachableBar
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.phase_bounds import limit_bounds, state_bounds, torque_bounds
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.ocp.transcription.schemes import Scheme, get_scheme
from monkeybar_pin.ocp.transcription.term_nlp import (
    add_terms,
    step_bounds,
    term_numbers,
    terms_structure,
)
from monkeybar_pin.ocp.transcription.terms import Term, check_terms
from monkeybar_pin.robot.dynamics import dynamics_of
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import (
    expand_theta,
    nonzero_parameters,
    parametric_dynamics_of,
    theta_mask,
    topology_key,
)

_REACH_MARGIN = 1e-6
def _vec2(name: str, value: ArrayLike) -> tuple[float, float]:
    arr = np.asarray(value, dtype=float).ravel()
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{name} must be two finite numbers (x, z) [m], got {value!r}")
    return (float(arr[0]), float(arr[1]))


@dataclass(frozen=True, eq=False)
class PhaseSpec:
    """One swing: the robot holds a bar at the origin of its model and reaches a target.

    Attributes:
        robot: The robot rooted at the gripping hand.
        target: Target bar relative to the gripping bar, plane coordinates (x, z) [m].
        knots: Number of knots N (N - 1 intervals); >= 3.
        start: Fixed start state ``(q0, v0)`` [rad, rad/s], or ``None`` when an edge
            of the phase graph supplies it.
        end_at_rest: Constrain the final velocity to zero (rest catch).
        other_bars: Bars the moving hand must keep clear of, relative to the
            gripping bar (x, z) [m].
        index: Step index, used in error messages.
        dt_goal: Nominal time step of this phase [s], overriding the transcription's
            (a refined phase keeps its duration bounds with more knots).
        steps: Nominal step of each interval [s] (``knots - 1`` of them) of a
            refined, non-uniform mesh, or ``None``: every interval's is ``dt_goal``.
            Each step is bounded to [steps/2, 2 steps]; ``dt_goal`` stays the
            phase's time scale in the cost.
        terms: User terms of this phase (:mod:`monkeybar_pin.ocp.transcription.terms`).
        origin: The gripping bar in the layout (x, z) [m] (user terms' world frame).
        bars: The layout's other bars (neither gripped nor the target), relative to
            the gripping bar (x, z) [m], for user terms.
        release: The swing ends in a release into a flight
            (:mod:`~monkeybar_pin.ocp.transcription.flight`): no catch at its end, and ``target``
            (the bar the flight reaches) may lie beyond the reach.
    """

    robot: Robot
    target: tuple[float, float]
    knots: int = 20
    start: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    end_at_rest: bool = True
    other_bars: tuple[tuple[float, float], ...] = ()
    index: int = 0
    dt_goal: float | None = None
    steps: tuple[float, ...] | None = None
    terms: tuple[Term, ...] = ()
    origin: tuple[float, float] = (0.0, 0.0)
    bars: tuple[tuple[float, float], ...] = ()
    release: bool = False

    def __post_init__(self) -> None:
        check_types(self)
        object.__setattr__(self, "terms", check_terms(self.terms))
        object.__setattr__(self, "origin", _vec2("origin", self.origin))
        object.__setattr__(self, "bars", tuple(_vec2("bar", b) for b in self.bars))
        if self.dt_goal is not None and not (math.isfinite(self.dt_goal) and self.dt_goal > 0):
            raise InvalidParameter(
                f"dt_goal must be a positive time step [s], got {self.dt_goal!r}")
        if self.steps is not None:
            steps = tuple(float(x) for x in self.steps)
            if len(steps) != self.knots - 1 or not all(math.isfinite(x) and x > 0
                                                        for x in steps):
                raise InvalidParameter(f"steps must be {self.knots - 1} positive time steps "
                                       f"[s] (one per interval), got {len(steps)}")
            object.__setattr__(self, "steps", steps)
        object.__setattr__(self, "target", _vec2("target", self.target))
        object.__setattr__(self, "other_bars",
                           tuple(_vec2("other bar", b) for b in self.other_bars))
        if self.knots < 3:
            raise InvalidParameter(
                f"knots must be an integer >= 3 (knots, not intervals), got {self.knots}")
        object.__setattr__(self, "knots", int(self.knots))
        if self.start is not None:
            q0, v0 = (np.asarray(s, dtype=float).ravel() for s in self.start)
            if q0.shape != (self.robot.nq,) or v0.shape != (self.robot.nv,):
                raise InvalidParameter(
                    f"start must be (q0, v0) of sizes ({self.robot.nq}, {self.robot.nv})")
            object.__setattr__(self, "start", (q0, v0))
        distance = math.hypot(*self.target)
        lengths = list(self.robot.link_lengths.values())
        reach = self.robot.reach
        inner = max(0.0, 2 * max(lengths) - sum(lengths)) if lengths else 0.0
        if self.release:
            return
        if distance > reach - _REACH_MARGIN:
            raise UnreachableBar(self.index, distance, reach)
        if distance < inner + _REACH_MARGIN:
            raise UnreachableBar(self.index, distance, reach, inner)


@dataclass
class PhaseBlock:
    """The symbols of one phase inside an NLP.

    Attributes:
        spec: The phase.
        scheme: Its collocation scheme.
        prefix: Name prefix of its variable blocks (``"<prefix>/x"`` etc.).
        X: States, N x (nq + nv).
        U: Torques at knots, N x nu.
        Um: Midpoint torques, (N - 1) x nu (Hermite-Simpson) or ``None``.
        H: Time steps, (N - 1) x 1 [s] (expressions of one duration in shared mode).
        A: Accelerations at knots, N x nv (expressions or implicit-form variables).
        Am: Midpoint accelerations (Hermite-Simpson) or ``None``.
        Xm: Midpoint states (Hermite-Simpson) or ``None``.
        Z: Interior node states, one (N - 1) x (nq + nv) block per node of
            :attr:`Scheme.interior` (Lobatto IIIA), else empty.
        Az: Accelerations at the interior nodes, (N - 1) x nv each.
    """

    spec: PhaseSpec
    scheme: Scheme
    prefix: str
    X: ca.SX
    U: ca.SX
    Um: ca.SX | None
    H: ca.SX
    A: ca.SX
    Am: ca.SX | None = None
    Xm: ca.SX | None = None
    effort: ca.SX = field(default_factory=lambda: ca.SX(0))
    Z: tuple[ca.SX, ...] = ()
    Az: tuple[ca.SX, ...] = ()

    @property
    def start_state(self) -> ca.SX:
        """First knot state (row)."""
        return self.X[0, :]

    @property
    def end_state(self) -> ca.SX:
        """Last knot state (row)."""
        return self.X[-1, :]


def _residual(sym) -> ca.Function:  # noqa: ANN001
    """``M(q, theta) a + b(q, v, theta) - tau`` as one function (implicit dynamics form)."""
    nq, nv = sym.nq, sym.nv
    q, v, a, tau = (ca.SX.sym(n, k) for n, k in (("q", nq), ("v", nv), ("a", nv), ("tau", nv)))
    th = ca.SX.sym("theta", sym.n_theta)
    return ca.Function("residual", [q, v, a, tau, th],
                       [sym.M(q, th) @ a + sym.b(q, v, th) - tau])


def hand_in_plane(robot: Robot, q: ca.SX, theta: ca.SX | None = None) -> ca.SX:
    """Free-hand position in plane coordinates relative to the gripping bar [m].

    With ``theta`` (symbols or numbers laid out as
    :func:`~monkeybar_pin.robot.parametric.link_parameters`) the parametric kinematics
    of the robot's topology are used, otherwise the robot's own.
    """
    hand = robot.free_hand_frame
    p = (dynamics_of(robot).frame(hand).p(q) if theta is None
         else parametric_dynamics_of(robot).frame(hand).p(q, theta))
    p = p - ca.DM(robot.plane.origin)
    return ca.vertcat(ca.dot(ca.DM(robot.plane.horizontal), p),
                      ca.dot(ca.DM(robot.plane.vertical), p))


def nominal_steps(spec: PhaseSpec, tr: Transcription) -> NDArray[np.float64]:
    """Nominal step of each interval of ``spec`` [s]: its ``steps``, else ``dt_goal``."""
    if spec.steps is not None:
        return np.asarray(spec.steps, dtype=float)
    dt = tr.step if spec.dt_goal is None else spec.dt_goal
    return np.full(spec.knots - 1, float(dt))


def _steps(nlp: NLP, spec: PhaseSpec, tr: Transcription, prefix: str) -> ca.SX:
    """Time-step symbols: one per interval, or a shared duration split by nominal share."""
    n = spec.knots
    if tr.time_mode == "per_interval":
        return nlp.variable(f"{prefix}/h", n - 1, 1)
    T = nlp.variable(f"{prefix}/T", 1, 1)
    return T * nlp.parameter(f"{prefix}/share", n - 1, 1)


def _clears(spec: PhaseSpec, tr: Transcription) -> bool:
    return bool(spec.other_bars) and tr.clearance > 0


def phase_structure(spec: PhaseSpec, tr: Transcription) -> tuple[object, ...]:
    """Everything the phase's expressions depend on (not its numbers).

    Link parameters are NLP parameters: variants of one topology share the tuple,
    hence the built solver.
    """
    mask = "".join("1" if m else "0" for m in theta_mask(spec.robot))
    return ("phase", topology_key(spec.robot), mask, spec.knots, tr.scheme, tr.time_mode,
            tr.objective, tr.dynamics, len(spec.other_bars) if _clears(spec, tr) else 0,
            *terms_structure(spec))


def phase_numbers(nlp: NLP, spec: PhaseSpec, tr: Transcription, prefix: str) -> None:
    """Write the numbers of ``spec`` into its blocks of ``nlp`` (built for its structure).

    Bounds, initial guess (states and steps; everything else 0) and parameter values:
    what a phase of one :func:`phase_structure` differs by, so an NLP built for one
    phase serves another of the same structure.
    """
    robot = spec.robot
    dt = tr.step if spec.dt_goal is None else spec.dt_goal
    for block in nlp.variables:
        if block.name.startswith(f"{prefix}/"):
            nlp.set_bounds(block.name, -np.inf, np.inf, 0.0)
    wv = tr.weights
    nlp.set_parameter(f"{prefix}/theta", nonzero_parameters(robot))
    nlp.set_parameter(f"{prefix}/target", spec.target)
    nlp.set_parameter(f"{prefix}/dt_goal", dt)
    steps = nominal_steps(spec, tr)
    nlp.set_parameter(f"{prefix}/steps", steps)
    nlp.set_parameter(f"{prefix}/weights", wv.values())
    nlp.set_bounds(f"{prefix}/x", *state_bounds(spec, tr))
    lb, ub = limit_bounds(robot, tr)  # the limits hold at a scheme's interior nodes too
    for i in range(len(get_scheme(tr.scheme_name).interior)):
        nlp.set_bounds(f"{prefix}/z{i}", lb, ub)
    limits = torque_bounds(np.asarray(robot.torque_limits, dtype=float))
    nlp.set_bounds(f"{prefix}/u", -limits, limits, 0.0)
    if get_scheme(tr.scheme_name).uses_midpoint:
        nlp.set_bounds(f"{prefix}/um", -limits, limits, 0.0)
    given = step_bounds(spec)  # a "steps" term's bounds replace [steps/2, 2 steps]
    if tr.time_mode == "per_interval":
        lo, hi = given or (steps / 2, 2 * steps)
        nlp.set_bounds(f"{prefix}/h", lo, hi, np.clip(steps, lo, hi))
    else:
        total = float(np.sum(steps))
        nlp.set_parameter(f"{prefix}/share", steps / total)
        t_lo, t_hi = ((total / 2, 2 * total) if given is None else
                      (given[0] / float(np.min(steps / total)),
                       given[1] / float(np.max(steps / total))))
        nlp.set_bounds(f"{prefix}/T", t_lo, t_hi, float(np.clip(total, t_lo, t_hi)))
    free = np.inf if spec.release else 0.0  # a release has no catch
    nlp.set_constraint_bounds(f"{prefix}/catch", -free, free)
    term_numbers(nlp, spec, prefix)  # after: a catch box on position frees the catch
    if _clears(spec, tr):
        nlp.set_parameter(f"{prefix}/other_bars", np.asarray(spec.other_bars))
        nlp.set_constraint_bounds(f"{prefix}/clearance", tr.clearance**2, np.inf)


def _clearance(nlp: NLP, spec: PhaseSpec, tr: Transcription, prefix: str, X: ca.SX,
               inner: list[ca.SX], theta: ca.SX) -> None:
    """Keep the moving hand ``tr.clearance`` [m] from every other bar at every node."""
    robot, n = spec.robot, spec.knots
    nq = robot.nq
    p_bars = nlp.parameter(f"{prefix}/other_bars", len(spec.other_bars), 2)
    points = [X[k, :nq].T for k in range(1, n - 1)]
    for block in inner:
        points += [block[k, :nq].T for k in range(n - 1)]
    gaps = []
    for q in points:
        hand = hand_in_plane(robot, q, theta)
        gaps += [ca.sumsqr(hand - p_bars[j, :].T) for j in range(len(spec.other_bars))]
    nlp.constrain(f"{prefix}/clearance", ca.vertcat(*gaps), 0.0, np.inf)


def _objective(nlp: NLP, tr: Transcription, scheme: Scheme, X: ca.SX, U: ca.SX,
               Um: ca.SX | None, H: ca.SX, p_w: ca.SX, p_dt: ca.SX, p_steps: ca.SX) -> ca.SX:
    """Set the phase's cost term in ``nlp``; returns the effort ``int tau^2 dt``.

    ``p_steps`` are the intervals' nominal steps: the step drift is measured against
    them, and each knot's state term is weighted by its interval's nominal step over
    ``dt_goal`` (1 on a uniform mesh, the paper's sum over knots), so refining a
    stretch of the mesh does not re-weight it.
    """
    nq = (X.shape[1]) // 2
    usq = ca.sum2(U * U)
    umsq = ca.sum2(Um * Um) if Um is not None else None
    effort = ca.SX(0)
    for k in range(X.shape[0] - 1):
        effort += scheme.quadrature(usq[k], usq[k + 1], umsq[k] if umsq is not None else None,
                                    H[k])
    w_q, w_v, w_tau, w_dt, w_qf, w_vf = (p_w[i] for i in range(6))
    if tr.objective == "min_time":
        nlp.minimize(ca.sum1(H) + w_tau * effort)
        return effort
    drift = 0.5 * w_dt * ca.sumsqr(H - p_steps)
    if tr.objective == "effort":
        nlp.minimize(effort + drift)
        return effort
    # The torque term is the scheme's quadrature of tau^2 divided by dt_goal: the
    # paper's sum over knots for smooth torques, but it also sees the Hermite-Simpson
    # midpoint torques, which a knot-only sum leaves free.
    share = p_steps / p_dt
    running = 0.5 * (w_q * ca.dot(share, ca.sum2(X[:-1, :nq] ** 2))
                     + w_v * ca.dot(share, ca.sum2(X[:-1, nq:] ** 2)) + w_tau * effort / p_dt)
    terminal = 0.5 * (w_qf * ca.sumsqr(X[-1, :nq]) + w_vf * ca.sumsqr(X[-1, nq:]))
    nlp.minimize(running + drift + terminal)
    return effort


def add_phase(nlp: NLP, spec: PhaseSpec, tr: Transcription, prefix: str) -> PhaseBlock:
    """Write one phase into ``nlp``.

    Args:
        nlp: The NLP under construction.
        spec: The phase.
        tr: Transcription options.
        prefix: Unique name prefix of this phase's blocks.

    Returns:
        The phase's symbols.
    """
    robot = spec.robot
    sym = parametric_dynamics_of(robot)
    scheme = get_scheme(tr.scheme_name)
    nq, nv, nu = robot.nq, robot.nv, robot.nu
    n = spec.knots
    S = ca.DM(robot.actuation)
    key = phase_structure(spec, tr)
    nlp.structure.append(key)
    marks = nlp.marks()
    mask = theta_mask(robot)
    p_theta = expand_theta(nlp.parameter(f"{prefix}/theta", sum(mask), 1), mask)
    p_target = nlp.parameter(f"{prefix}/target", 2, 1)
    p_dt = nlp.parameter(f"{prefix}/dt_goal", 1, 1)
    p_steps = nlp.parameter(f"{prefix}/steps", n - 1, 1)
    p_w = nlp.parameter(f"{prefix}/weights", 6, 1)

    X = nlp.variable(f"{prefix}/x", n, nq + nv)
    U = nlp.variable(f"{prefix}/u", n, nu)
    Um = nlp.variable(f"{prefix}/um", n - 1, nu) if scheme.uses_midpoint else None
    H = _steps(nlp, spec, tr, prefix)

    def accel(name: str, rows: int, Xs: ca.SX, Us: ca.SX) -> ca.SX:
        # One mapped call per block of knots, not a Python loop over knots.
        qs, vs, taus = Xs[:, :nq].T, Xs[:, nq:].T, S @ Us.T
        if tr.dynamics == "explicit":
            return sym.ddq.map(rows)(qs, vs, taus, p_theta).T
        A = nlp.variable(f"{prefix}/{name}", rows, nv)
        nlp.constrain(f"{prefix}/{name}_dynamics", _residual(sym).map(rows)(qs, vs, A.T, taus,
                                                                  p_theta).T)
        return A

    A = accel("a", n, X, U)
    F = ca.horzcat(X[:, nq:], A)
    col = scheme.collocate(nlp, prefix, X, U, Um, F, ca.repmat(H, 1, nq + nv), accel)
    nlp.constrain(f"{prefix}/defect", col.defects)
    nlp.constrain(f"{prefix}/catch", hand_in_plane(robot, X[-1, :nq].T, p_theta) - p_target)
    if _clears(spec, tr):
        inner = ([col.Xm] if col.Xm is not None else []) + list(col.Z)
        _clearance(nlp, spec, tr, prefix, X, inner, p_theta)
    effort = _objective(nlp, tr, scheme, X, U, Um, H, p_w, p_dt, p_steps)
    add_terms(nlp, spec, scheme, prefix, X, U, Um, H, col, p_theta, p_target, A)
    nlp.close_segment(key, marks)
    phase_numbers(nlp, spec, tr, prefix)
    return PhaseBlock(spec, scheme, prefix, X, U, Um, H, A, col.Am, col.Xm, effort, col.Z,
                      col.Az)
