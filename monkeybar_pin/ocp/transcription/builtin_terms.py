"""Built-in user terms: obstacles, a floor, motor power, energy objectives, catch windows.

Each factory returns a :class:`~monkeybar_pin.ocp.transcription.terms.Term`. The functions are
frozen dataclasses, equal when their numbers are equal, so two plans with the same
built-in terms share their built NLP. Positions are in the plane of motion, in
the layout's coordinates (the bars' ``(x, z)``) [m].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.terms import Node, Term
from monkeybar_pin.robot.model import Robot

GRAVITY = 9.81
"""Gravitational acceleration of the cost of transport [m/s^2]."""
_EPS = 1e-12
"""Added under square roots of squared distances [m^2], so they stay differentiable."""


def _point(value: Sequence[float], what: str) -> tuple[float, float]:
    arr = np.asarray(value, dtype=float).ravel()
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{what} must be two finite numbers (x, z) [m], got {value!r}")
    return float(arr[0]), float(arr[1])


def _nonneg(value: float, what: str) -> float:
    if not (isinstance(value, (int, float)) and 0 <= value < math.inf):
        raise InvalidParameter(f"{what} must be a finite number >= 0, got {value!r}")
    return float(value)


def _segment_distance(p: Any, a: Any, b: Any) -> ca.SX:
    """Distance [m] of point ``p`` from the segment ``a``-``b``."""
    d = b - a
    t = ca.fmin(1.0, ca.fmax(0.0, ca.dot(p - a, d) / (ca.dot(d, d) + _EPS)))
    return ca.sqrt(ca.sumsqr(p - a - t * d) + _EPS)


def _links(node: Node) -> list[tuple[ca.SX, ca.SX]]:
    pts = [p + node.origin for p in node.chain()]
    return list(zip(pts, pts[1:], strict=False))


@dataclass(frozen=True)
class CircleClearance:
    """Each link's distance from a disc's rim [m] (one row per link)."""

    center: tuple[float, float]
    radius: float

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        c = ca.DM(self.center)
        return ca.vertcat(*(_segment_distance(c, a, b) - self.radius for a, b in _links(node)))


@dataclass(frozen=True)
class SegmentClearance:
    """Distance [m] between an obstacle segment and each link.

    Rows: for each link, its distance from the segment's two ends, then the
    distances of ``samples`` points spread along the link from the segment. A link
    cannot cross the segment while every row is at least ``d`` if the points are at
    most ``2 d`` apart.
    """

    a: tuple[float, float]
    b: tuple[float, float]
    samples: int

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        a, b = ca.DM(self.a), ca.DM(self.b)
        rows = []
        for p0, p1 in _links(node):
            rows += [_segment_distance(a, p0, p1), _segment_distance(b, p0, p1)]
            rows += [_segment_distance(p0 + (p1 - p0) * (i / (self.samples - 1)), a, b)
                     for i in range(self.samples)]
        return ca.vertcat(*rows)


@dataclass(frozen=True)
class ChainHeight:
    """Height [m] (layout z) of the grip, every joint and the free hand."""

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        return ca.vertcat(*((p + node.origin)[1] for p in node.chain()))


@dataclass(frozen=True)
class MotorPower:
    """Mechanical power of each motor, ``tau_j v_j`` [W]."""

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        return node.tau * node.joint_speed


@dataclass(frozen=True)
class SmoothWork:
    """``sum_j sqrt((tau_j v_j)^2 + eps^2) - eps`` [W]: ``sum |tau v|``, differentiable.

    With ``per_distance`` the power is divided by ``m g d`` (the robot's mass from
    its link parameters, ``d`` the distance to the target bar): integrated, the
    cost of transport.
    """

    smoothing: float
    per_distance: bool = False

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        p = node.tau * node.joint_speed
        work = ca.sum1(ca.sqrt(p * p + self.smoothing**2) - self.smoothing)
        if not self.per_distance:
            return work
        mass = ca.sum1(node.theta[0:node.robot.nv * 10:10])  # each body's 10 parameters
        return work / (mass * GRAVITY * ca.sqrt(ca.sumsqr(node.target) + _EPS))


@dataclass(frozen=True)
class Torques:
    """The motor torques and their negatives, ``[tau; -tau]`` [N m] (the epigraph of |tau|)."""

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        return ca.vertcat(node.tau, -node.tau)


Point = str | Callable[[Node], Any]
"""A frame name, or a function of the node giving a point in the plane relative to the
gripping bar [m] (:meth:`~monkeybar_pin.ocp.transcription.terms.Node.point`); "" is the free
hand."""


def _pick(node: Node, point: Point) -> Point:
    return point if (callable(point) or point) else node.robot.free_hand_frame


@dataclass(frozen=True)
class FrameVelocity:
    """A point's velocity in the plane (x, z) [m/s] (the free hand's if ``frame`` is "")."""

    frame: Point = ""
    squared: bool = False

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        vel = node.point_velocity(_pick(node, self.frame))
        return ca.sumsqr(vel) if self.squared else vel


@dataclass(frozen=True)
class CatchBox:
    """Rows: a point relative to the target bar (x, z) [m], then its velocity [m/s]."""

    frame: Point = ""
    velocity: bool = True

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        point = _pick(node, self.frame)
        rows = [node.point(point) - node.target]
        if self.velocity:
            rows.append(node.point_velocity(point))
        return ca.vertcat(*rows)


@dataclass(frozen=True)
class Angles:
    """The joint angles q [rad]."""

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        return node.q


@dataclass(frozen=True)
class JointWeights:
    """``1/2 (sum_j r_j tau_j^2 + sum_i k_i v_i^2)``.

    A torque weight per motor, a velocity weight per joint.
    """

    torque: tuple[float, ...]
    velocity: tuple[float, ...]

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        if len(self.torque) != node.robot.nu or len(self.velocity) != node.robot.nv:
            raise InvalidParameter(f"joint weights need {node.robot.nu} torque and "
                                   f"{node.robot.nv} velocity weights, got "
                                   f"{len(self.torque)} and {len(self.velocity)}")
        return 0.5 * (ca.dot(ca.DM(self.torque), node.tau**2)
                      + ca.dot(ca.DM(self.velocity), node.v**2))


@dataclass(frozen=True)
class BarDistances:
    """A point's distance [m] from each other bar, then the target and the gripped bar if asked."""

    frame: Point
    include_target: bool = False
    include_grip: bool = False

    def __call__(self, node: Node) -> ca.SX:
        """The term's value at ``node``."""
        p = node.point(_pick(node, self.frame))
        rows = [ca.sqrt(ca.sumsqr(p - node.bars[j, :].T) + _EPS)
                for j in range(node.bars.shape[0])]
        if self.include_target:
            rows.append(ca.sqrt(ca.sumsqr(p - node.target) + _EPS))
        if self.include_grip:
            rows.append(ca.sqrt(ca.sumsqr(p) + _EPS))
        return ca.vertcat(*rows) if rows else ca.SX(0, 1)


Phases = tuple[int, ...] | None


def obstacle_circle(center: Sequence[float], radius: float, margin: float = 0.0,
                    name: str = "obstacle", phases: Phases = None) -> Term:
    """Every link (its segment) stays ``margin`` [m] outside the disc ``center``, ``radius``.

    The margin holds at the knots and collocation nodes; between them, on the
    re-integrated motion, the verifier accepts up to the margin (no link enters
    the disc), or :data:`~monkeybar_pin.ocp.transcription.terms.PATH_TOLERANCE` without a margin.
    """
    fn = CircleClearance(_point(center, f"{name}: center"), _nonneg(radius, f"{name}: radius"))
    m = _nonneg(margin, f"{name}: margin")
    return Term(name, "path", fn, lower=m, phases=phases, tolerance=m or None)


def obstacle_segment(a: Sequence[float], b: Sequence[float], margin: float,
                     samples: int = 9, between: int = 0, name: str = "wall",
                     phases: Phases = None) -> Term:
    """Every link stays ``margin`` [m] (> 0) from the segment ``a``-``b`` (a wall).

    ``samples`` points per link are kept clear (see :class:`SegmentClearance`). The
    distances carry no sign, so between the nodes the verifier accepts only half the
    margin: no link crosses the segment if the points are at most ``margin`` apart
    (``link length / (samples - 1) <= margin``). ``between`` adds interpolated points
    per interval (:attr:`~monkeybar_pin.ocp.transcription.terms.Term.between`).
    """
    if not margin > 0 or not isinstance(samples, int) or samples < 2:
        raise InvalidParameter(f"term {name!r}: a segment needs a margin > 0 m and >= 2 "
                               f"samples per link, got {margin!r} and {samples!r}")
    fn = SegmentClearance(_point(a, f"{name}: a"), _point(b, f"{name}: b"), samples)
    return Term(name, "path", fn, lower=float(margin), phases=phases,
                tolerance=float(margin) / 2, between=between)


def floor(height: float, margin: float = 0.0, name: str = "floor",
          phases: Phases = None) -> Term:
    """No point of the robot (grip, joints, free hand) below ``height + margin`` [m].

    Between nodes the verifier accepts up to the margin (as :func:`obstacle_circle`).
    """
    m = _nonneg(margin, f"{name}: margin")
    return Term(name, "path", ChainHeight(), lower=float(height) + m, phases=phases,
                tolerance=m or None)


def power_cap(power: float | Sequence[float], between: int = 4, name: str = "power",
              phases: Phases = None) -> Term:
    """``|tau_j v_j| <= power`` [W] for each motor (one number, or one per motor).

    Power varies fast where the cap is active, so it is also imposed at ``between``
    interpolated points per interval (:attr:`~monkeybar_pin.ocp.transcription.terms.Term.between`).
    """
    cap = np.atleast_1d(np.asarray(power, dtype=float))
    if not np.all(cap > 0) or not np.all(np.isfinite(cap)):
        raise InvalidParameter(f"term {name!r}: power must be > 0 W and finite, got {power!r}")
    bound = tuple(cap.tolist()) if cap.size > 1 else float(cap[0])
    neg = tuple((-cap).tolist()) if cap.size > 1 else -float(cap[0])
    return Term(name, "path", MotorPower(), lower=neg, upper=bound, phases=phases,
                between=between)


def work_smoothing(robot: Robot) -> float:
    """Default smoothing of ``|tau v|`` [W].

    1 % of the largest torque limit times the pendulum rate ``sqrt(g / reach)``.
    """
    return 0.01 * float(np.max(robot.torque_limits)) * math.sqrt(GRAVITY / robot.reach)


def mechanical_work(smoothing: float, weight: float = 1.0, name: str = "work",
                    phases: Phases = None) -> Term:
    """Minimise ``weight * int sum_j |tau_j v_j| dt`` [J], ``|.|`` smoothed by ``smoothing`` [W]."""
    if not smoothing > 0:
        raise InvalidParameter(f"term {name!r}: smoothing must be > 0 W, got {smoothing!r}")
    return Term(name, "running", SmoothWork(float(smoothing)), weight=weight, phases=phases)


def cost_of_transport(smoothing: float, weight: float = 1.0, name: str = "transport",
                      phases: Phases = None) -> Term:
    """Minimise ``weight * work / (m g d)`` per phase, ``d`` its bar distance [1]."""
    if not smoothing > 0:
        raise InvalidParameter(f"term {name!r}: smoothing must be > 0 W, got {smoothing!r}")
    return Term(name, "running", SmoothWork(float(smoothing), True), weight=weight,
                phases=phases)


def peak_torque(weight: float = 1.0, name: str = "peak_torque", phases: Phases = None) -> Term:
    """Minimise ``weight * max |tau|`` [N m] of each phase (an epigraph variable)."""
    return Term(name, "peak", Torques(), weight=weight, phases=phases)


def catch_speed(max_speed: float, frame: str = "", name: str = "catch_speed",
                phases: Phases = None) -> Term:
    """The free hand (or ``frame``) at most ``max_speed`` [m/s] fast at the catch."""
    v = _nonneg(max_speed, f"{name}: max_speed")
    return Term(name, "catch", FrameVelocity(frame, squared=True), upper=v * v, phases=phases)


def catch_posture(lower: Sequence[float], upper: Sequence[float], name: str = "posture",
                  phases: Phases = None) -> Term:
    """Joint angles within ``[lower, upper]`` [rad] at the catch (the phase's own model)."""
    return Term(name, "catch", Angles(), lower=tuple(lower), upper=tuple(upper), phases=phases)


def catch_box(velocity_lower: Sequence[float] | None = None,
              velocity_upper: Sequence[float] | None = None, frame: Point = "",
              name: str = "catch_box", phases: Phases = None,
              position_lower: Sequence[float] | None = None,
              position_upper: Sequence[float] | None = None) -> Term:
    """The catching point's velocity (x, z) [m/s], and its position, within boxes at the catch.

    ``frame`` is the free hand (""), a frame name or a point function (:data:`Point`).
    With a velocity box only, the hand still ends on the target bar. With a position
    box (relative to the target bar [m]), the box replaces the phase's
    ``hand = target``: a hook that catches while moving (a ``"grip"`` term; the
    phase must be the traverse's last, :func:`~monkeybar_pin.ocp.transcription.terms.check_grips`).
    """
    boxed = position_lower is not None or position_upper is not None
    if velocity_lower is None and velocity_upper is None and not boxed:
        raise InvalidParameter(f"term {name!r}: a catch box needs a velocity or a position box")
    inf2 = (-math.inf, -math.inf), (math.inf, math.inf)
    v_lo = tuple(velocity_lower) if velocity_lower is not None else inf2[0]
    v_hi = tuple(velocity_upper) if velocity_upper is not None else inf2[1]
    if not boxed:
        return Term(name, "catch", FrameVelocity(frame), lower=v_lo, upper=v_hi, phases=phases)
    p_lo = tuple(position_lower) if position_lower is not None else inf2[0]
    p_hi = tuple(position_upper) if position_upper is not None else inf2[1]
    for what, box in (("position", p_lo + p_hi), ("velocity", v_lo + v_hi)):
        if len(box) != 4:
            raise InvalidParameter(f"term {name!r}: {what} bounds must be (x, z) pairs")
    with_velocity = velocity_lower is not None or velocity_upper is not None
    fn = CatchBox(frame, with_velocity)
    lower = p_lo + (v_lo if with_velocity else ())
    upper = p_hi + (v_hi if with_velocity else ())
    return Term(name, "grip", fn, lower=lower, upper=upper, phases=phases)


def joint_weights(torque: Sequence[float], velocity: Sequence[float], weight: float = 1.0,
                  name: str = "joint_weights", phases: Phases = None) -> Term:
    """Minimise ``int 1/2 (sum r_j tau_j^2 + sum k_i v_i^2) dt`` (weights per motor, per joint)."""
    fn = JointWeights(tuple(float(x) for x in torque), tuple(float(x) for x in velocity))
    return Term(name, "running", fn, weight=weight, phases=phases)


def frame_clearance(frame: Point, distance: float | Sequence[float],
                    include_target: bool = False, name: str = "", phases: Phases = None,
                    include_grip: bool = False) -> Term:
    """``frame`` (a tail tip, say) at least ``distance`` [m] from every other bar.

    ``frame`` is a frame name or a :data:`Point` function (which needs a ``name``).
    ``include_target`` and ``include_grip`` add the target and the gripped bar.
    ``distance`` is one number, or one per row: the other bars in layout order, then
    the target, then the gripped bar.
    """
    if not (name or isinstance(frame, str)):
        raise InvalidParameter("a clearance of a point function needs a name")
    lower = np.atleast_1d(np.asarray(distance, dtype=float))
    bound = tuple(_nonneg(float(d), "distance") for d in lower)
    return Term(name or f"clear_{frame}", "path",
                BarDistances(frame, include_target, include_grip),
                lower=bound if len(bound) > 1 else bound[0], phases=phases)


def step_range(lower: float, upper: float, name: str = "steps", phases: Phases = None) -> Term:
    """Every time step within ``[lower, upper]`` [s] instead of half to twice its nominal."""
    return Term(name, "steps", lower=lower, upper=upper, phases=phases)
