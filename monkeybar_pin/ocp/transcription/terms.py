"""User terms: costs and constraints of a phase, written as functions of its knot values.

A :class:`Term` is a function of one :class:`Node` (the symbolic ``q``, ``v``,
``tau`` and step ``h`` at a knot or collocation node, plus any named frame's
position and velocity from the URDF through the bridge) that returns a CasADi
expression. Its :attr:`Term.kind` says how the phase uses it:

* ``"running"``: a cost ``weight * int f dt``, integrated by the phase's scheme
  quadrature (Simpson's rule on the knots and midpoints for Hermite-Simpson and
  Lobatto IIIA, the trapezoid otherwise);
* ``"terminal"``: a cost ``weight * f`` at the last knot;
* ``"path"``: ``lower <= f <= upper`` at every knot and collocation node, and
  checked between the knots on the re-integrated motion by
  :func:`~monkeybar_pin.ocp.result.verify.verify_path`;
* ``"catch"``: ``lower <= f <= upper`` at the catch (the last knot);
* ``"start"``: ``lower <= f <= upper`` at the first knot (e.g. a zero first torque);
* ``"grip"``: a catch constraint that replaces the phase's own ``hand = target``:
  the catching point (e.g. the free hand relative to the target bar) within a box
  (a hook that catches while moving,
  :func:`~monkeybar_pin.ocp.transcription.builtin_terms.catch_box`);
* ``"peak"``: an epigraph variable ``s`` per phase with ``f <= s`` at every node,
  and the cost ``weight * s`` (peak values, e.g. the peak torque);
* ``"steps"``: no expression; every time step of the phase lies in
  ``[lower, upper]`` [s] instead of half to twice its nominal step.

:func:`add_terms` writes a phase's terms into its NLP; :func:`term_numbers` sets
their numbers (bounds, the gripping bar's position, the other bars).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import casadi as ca
import numpy as np
import pinocchio
from numpy.typing import NDArray

from monkeybar_pin.errors import FrameNotFound, InvalidParameter
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import parametric_dynamics_of

_NAME = re.compile(r"[\w.\-]+")
TermKind = Literal["running", "terminal", "path", "catch", "grip", "start", "peak", "steps"]
CONSTRAINT_KINDS = ("path", "catch", "grip", "start")
CATCH_KINDS = ("catch", "grip")
"""Kinds imposed at the catch (the last knot) only."""
PATH_TOLERANCE = 1e-3
"""Default verification tolerance of a path constraint between the knots, relative to
``max(1, |bound|)`` [units of the term's output]."""


@dataclass(frozen=True)
class Node:
    """The symbolic values of a phase at one node (a knot or a collocation node).

    Positions are in the plane of motion, ``(x, z)``, relative to the gripping bar,
    unless named ``world``: :attr:`origin` is that bar's position in the layout.

    Attributes:
        robot: The robot of the phase (rooted at the gripping hand).
        q: Joint angles, nq x 1 [rad].
        v: Joint velocities, nv x 1 [rad/s].
        tau: Motor torques, nu x 1 [N m].
        h: The node's interval step [s].
        theta: The robot's link parameters (NLP parameters; see
            :func:`~monkeybar_pin.robot.parametric.link_parameters`).
        origin: The gripping bar in the layout, 2 x 1 [m].
        bars: The layout's other bars (neither gripped nor the target), relative
            to the gripping bar, one row each, n x 2 [m].
        target: The target bar relative to the gripping bar, 2 x 1 [m].
    """

    robot: Robot
    q: ca.SX
    v: ca.SX
    tau: ca.SX
    h: ca.SX
    theta: ca.SX
    origin: ca.SX
    bars: ca.SX
    target: ca.SX

    def _plane(self, p3: ca.SX) -> ca.SX:
        plane = self.robot.plane
        return ca.vertcat(ca.dot(ca.DM(plane.horizontal), p3), ca.dot(ca.DM(plane.vertical), p3))

    def position(self, frame: str) -> ca.SX:
        """Frame origin in the plane relative to the gripping bar, 2 x 1 [m].

        Raises:
            FrameNotFound: The robot has no such frame.
        """
        p = parametric_dynamics_of(self.robot).frame(frame).p(self.q, self.theta)
        return self._plane(p - ca.DM(self.robot.plane.origin))

    def world(self, frame: str) -> ca.SX:
        """Frame origin in the layout's plane coordinates, 2 x 1 [m]."""
        return self.position(frame) + self.origin

    def velocity(self, frame: str) -> ca.SX:
        """Frame origin velocity in the plane, 2 x 1 [m/s]."""
        pd = parametric_dynamics_of(self.robot).frame(frame).pdot(self.q, self.v, self.theta)
        return self._plane(pd)

    def point(self, point: str | Callable[[Node], Any]) -> ca.SX:
        """A point of the robot relative to the gripping bar, 2 x 1 [m].

        ``point`` is a frame name (its :meth:`position`) or a function of the node
        returning a position in the plane (e.g. a point of a simplified model).
        """
        if isinstance(point, str):
            return self.position(point)
        return ca.SX(point(self))

    def point_velocity(self, point: str | Callable[[Node], Any]) -> ca.SX:
        """The velocity of :meth:`point` [m/s]: the frame's, or ``d point / dq @ v``."""
        if isinstance(point, str):
            return self.velocity(point)
        return ca.jtimes(self.point(point), self.q, self.v)

    @property
    def joint_speed(self) -> ca.SX:
        """Speed of each motor's joint, nu x 1 [rad/s] (``S^T v``)."""
        return ca.DM(self.robot.actuation).T @ self.v

    def chain(self) -> list[ca.SX]:
        """The chain's points relative to the gripping bar: grip, each joint, free hand [m].

        Consecutive points bound the links' segments.
        """
        return [self.position(f) for f in chain_frames(self.robot)]


def chain_frames(robot: Robot) -> tuple[str, ...]:
    """Frames at the grip, at every later chain joint and at the free hand, in order."""
    model = robot.model
    names = [robot.grip_frame]
    for joint in robot.chain_joints[1:]:
        jid = model.getJointId(joint)
        at_joint = [f.name for f in model.frames
                    if f.type == pinocchio.FrameType.BODY and f.parentJoint == jid
                    and float(np.linalg.norm(f.placement.translation)) < 1e-12]
        if not at_joint:
            raise FrameNotFound(f"<body frame at joint {joint}>", robot.frame_names)
        names.append(at_joint[0])
    names.append(robot.free_hand_frame)
    return tuple(dict.fromkeys(names))


NodeFunction = Callable[[Node], Any]


def _bounds(value: float | Sequence[float], name: str, what: str) -> tuple[float, ...]:
    arr = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if arr.size == 0 or np.isnan(arr).any():
        raise InvalidParameter(f"term {name!r}: {what} must be numbers, got {value!r}")
    return tuple(float(x) for x in arr)


@dataclass(frozen=True, eq=False)
class Term:
    """A cost or constraint of a phase (see the module docstring for the kinds).

    Attributes:
        name: Unique name; it names the NLP blocks and every error about the term.
        kind: ``"running"``, ``"terminal"``, ``"path"``, ``"catch"``, ``"grip"``,
            ``"start"``, ``"peak"`` or ``"steps"``.
        fn: ``fn(node) -> expression`` (a scalar or a column); ``None`` for ``"steps"``.
            Its identity (or value, for the built-in terms' frozen dataclasses) is
            part of the phase's structure: different functions never share a
            built NLP.
        lower: Lower bound(s) of a constraint (scalar or one per output row), or the
            shortest step [s] of ``"steps"``.
        upper: Upper bound(s), or the longest step [s].
        weight: Cost weight of ``"running"``, ``"terminal"`` and ``"peak"`` terms.
        phases: Indices of the phases the term applies to, or ``None``: every phase.
        tolerance: Largest violation of a path constraint between the knots on the
            re-integrated motion [units of the output]; ``None``:
            :data:`PATH_TOLERANCE` x ``max(1, |bound|)``.
        between: Extra points per interval where a path constraint is also imposed,
            at fractions ``(j - 1/2) / between`` of the step, on the cubic Hermite
            interpolant of the knots (``q`` with slopes ``v``, ``v`` with slopes
            ``a``) and the scheme's torque interpolant: a tighter hold between the
            collocation nodes for constraints that vary fast.
    """

    name: str
    kind: TermKind
    fn: NodeFunction | None = None
    lower: float | tuple[float, ...] = -math.inf
    upper: float | tuple[float, ...] = math.inf
    weight: float = 1.0
    phases: tuple[int, ...] | None = None
    tolerance: float | None = None
    between: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and _NAME.fullmatch(self.name)):
            raise InvalidParameter("term name must be letters, digits, '_', '.' or '-', "
                                   f"got {self.name!r}")
        if self.kind not in ("running", "terminal", "path", "catch", "grip", "start", "peak",
                             "steps"):
            raise InvalidParameter(f"term {self.name!r}: unknown kind {self.kind!r}")
        if (self.fn is None) != (self.kind == "steps") or (
                self.fn is not None and not callable(self.fn)):
            raise InvalidParameter(f"term {self.name!r}: a {self.kind} term needs "
                                   + ("no function" if self.kind == "steps" else "a function"))
        lo, hi = _bounds(self.lower, self.name, "lower"), _bounds(self.upper, self.name, "upper")
        object.__setattr__(self, "lower", lo if len(lo) > 1 else lo[0])
        object.__setattr__(self, "upper", hi if len(hi) > 1 else hi[0])
        if len(lo) > 1 and len(hi) > 1 and len(lo) != len(hi):
            raise InvalidParameter(
                f"term {self.name!r}: {len(lo)} lower but {len(hi)} upper bounds")
        if any(a > b for a, b in zip(np.broadcast_to(lo, max(len(lo), len(hi))),
                                    np.broadcast_to(hi, max(len(lo), len(hi))), strict=True)):
            raise InvalidParameter(f"term {self.name!r} is infeasible at its bounds: "
                                   f"lower {self.lower} > upper {self.upper}")
        if self.kind == "steps" and not (0 < lo[0] <= hi[0] < math.inf and len(lo) == 1):
            raise InvalidParameter(f"term {self.name!r}: step bounds must be 0 < lower <= upper "
                                   f"< inf [s], got {self.lower}, {self.upper}")
        if not math.isfinite(self.weight):
            raise InvalidParameter(f"term {self.name!r}: weight must be finite, got {self.weight}")
        if self.phases is not None:
            object.__setattr__(self, "phases", tuple(int(p) for p in self.phases))
        if not (isinstance(self.between, int) and self.between >= 0):
            raise InvalidParameter(f"term {self.name!r}: between must be an integer >= 0, "
                                   f"got {self.between!r}")
        if self.tolerance is not None and not 0 < self.tolerance < math.inf:
            raise InvalidParameter(f"term {self.name!r}: tolerance must be > 0, "
                                   f"got {self.tolerance}")

    @property
    def key(self) -> Hashable:
        """What the term's expressions depend on: kind, name, function and weight."""
        return ("term", self.name, self.kind, self.fn, self.weight, self.between)

    def applies(self, phase: int) -> bool:
        """Whether the term is part of phase ``phase``."""
        return self.phases is None or phase in self.phases

    def bounds(self, rows: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Lower and upper bounds broadcast to ``rows`` outputs.

        Raises:
            InvalidParameter: One bound per row was given, but not ``rows`` of them.
        """
        out = []
        for b in (self.lower, self.upper):
            arr = np.atleast_1d(np.asarray(b, dtype=float))
            if arr.size not in (1, rows):
                raise InvalidParameter(f"term {self.name!r} has {rows} outputs but "
                                       f"{arr.size} bounds")
            out.append(np.broadcast_to(arr, rows).copy())
        return out[0], out[1]

    def tolerance_for(self, rows: int) -> NDArray[np.float64]:
        """The between-knot violation tolerated per output row."""
        if self.tolerance is not None:
            return np.full(rows, float(self.tolerance))
        lo, hi = self.bounds(rows)
        scale = np.maximum(np.where(np.isfinite(lo), np.abs(lo), 0.0),
                           np.where(np.isfinite(hi), np.abs(hi), 0.0))
        return PATH_TOLERANCE * np.maximum(1.0, scale)


def check_terms(terms: Sequence[Term], n_phases: int | None = None) -> tuple[Term, ...]:
    """``terms`` as a tuple of :class:`Term` with unique names (and valid phase indices).

    Raises:
        InvalidParameter: Naming the first wrong term.
    """
    out = tuple(terms)
    names: set[str] = set()
    for t in out:
        if not isinstance(t, Term):
            raise InvalidParameter(f"terms must be Term objects, got {type(t).__name__}")
        if t.name in names:
            raise InvalidParameter(f"term {t.name!r} is given twice")
        names.add(t.name)
        if n_phases is not None and t.phases is not None and not all(
                0 <= p < n_phases for p in t.phases):
            raise InvalidParameter(f"term {t.name!r}: phases {t.phases} outside 0..{n_phases - 1}")
    return out


def grip_terms(terms: Sequence[Term]) -> tuple[Term, ...]:
    """The ``"grip"`` terms of ``terms`` (those replacing a phase's ``hand = target``)."""
    return tuple(t for t in terms if t.kind == "grip")


def check_grips(terms: Sequence[Term], n_phases: int, mode: str = "sequential") -> None:
    """Refuse a ``"grip"`` term on a phase that another phase follows, in graph mode.

    A box on the catching point leaves the hand off the bar's centre. In sequential
    mode the next phase grips where the hand caught (:func:`moved_grip`); one graph
    NLP would have to move the next phase's bar with the previous phase's solution.

    Raises:
        InvalidParameter: Naming the term and the phase.
    """
    if mode != "graph":
        return
    for t in grip_terms(terms):
        phases = range(n_phases) if t.phases is None else t.phases
        early = [p for p in phases if p < n_phases - 1]
        if early:
            raise InvalidParameter(
                f"term {t.name!r} (a catch box on position) applies to phase {early[0]}, "
                f"which phase {early[0] + 1} follows: in graph mode the next grip must be "
                f"on its bar; use mode='sequential' or phases=[{n_phases - 1}]")


def moved_grip(spec: Any, offset: NDArray[np.float64]) -> Any:
    """``spec`` (a phase) gripping ``offset`` [m] (x, z) away from its bar's centre.

    Where a catch box on position let the previous hand catch: the target, the other
    bars and the user terms' bars are then relative to that point.
    """
    d = np.asarray(offset, dtype=float)
    if not np.any(d):
        return spec

    def rel(points: Sequence[Sequence[float]]) -> tuple[tuple[float, float], ...]:
        return tuple((float(x - d[0]), float(z - d[1])) for x, z in points)

    return replace(spec, target=rel([spec.target])[0], other_bars=rel(spec.other_bars),
                   bars=rel(spec.bars), origin=(float(spec.origin[0] + d[0]),
                                                float(spec.origin[1] + d[1])))


def node_function(term: Term, robot: Robot, n_bars: int) -> tuple[ca.Function, int]:
    """``term.fn`` as ``f(q, v, tau, h, theta, origin, bars, target)`` and its row count.

    Raises:
        InvalidParameter: The function fails, names an unknown frame or returns
            something other than a scalar or a column; one line naming the term.
    """
    nq, nv, nu = robot.nq, robot.nv, robot.nu
    n_theta = parametric_dynamics_of(robot).n_theta
    syms = [ca.SX.sym(n, k) for n, k in (("q", nq), ("v", nv), ("tau", nu), ("h", 1),
                                         ("theta", n_theta), ("origin", 2))]
    bars, target = ca.SX.sym("bars", n_bars, 2), ca.SX.sym("target", 2)
    node = Node(robot, *syms, bars, target)  # type: ignore[call-arg]
    assert term.fn is not None
    try:
        out = ca.SX(term.fn(node))
    except FrameNotFound as err:
        raise InvalidParameter(f"term {term.name!r}: {err}") from err
    except Exception as err:  # noqa: BLE001 - any failure of user code, named
        raise InvalidParameter(f"term {term.name!r} fails: {type(err).__name__}: {err}") from err
    if out.size2() != 1 or (out.size1() == 0 and term.kind not in CONSTRAINT_KINDS):
        raise InvalidParameter(f"term {term.name!r} must return a scalar or a column, "
                               f"got a {out.size1()} x {out.size2()} expression")
    if term.kind in ("running", "terminal") and out.size1() != 1:
        raise InvalidParameter(f"term {term.name!r}: a {term.kind} cost must be a scalar, "
                               f"got {out.size1()} rows")
    return ca.Function(f"term_{term.name}", [*syms, bars, target], [out]), out.size1()
