"""Catch edges of the phase graph: reset maps from the end of one phase to the next.

At a catch the free hand of the ``source`` robot grips the next bar and the other
hand lets go; the next phase uses ``target = reroot(source)``. An edge maps the end
state ``(q, v)`` of the source phase to the start state of the target phase:

* :class:`RestCatch` (default): the swing ends at rest (the planner constrains the
  end velocity to zero); ``q`` is mapped by the :class:`RootSwap`, ``v_next = 0``.
* :class:`ImpactCatch`: the hand catches the bar with velocity, a perfectly
  inelastic impact at the new grip with the old hand released, computed on the
  free planar root model ``dynamics_of(source, free_root=True)``.

Each edge builds its map once as a named ``casadi.Function`` (SX) for NLP equality
constraints; the numeric methods evaluate that same function.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from monkeybar_pin._fields import lookup
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.robot.dynamics import dynamics_of
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import (
    expand_theta,
    nonzero_parameters,
    parametric_dynamics_of,
    theta_mask,
    topology_key,
)
from monkeybar_pin.robot.rerooting import RootSwap, reroot

_CASADI = (ca.SX, ca.MX, ca.DM)


def _out(value: Any, symbolic: bool) -> Any:
    return value if symbolic else np.asarray(value, dtype=float).ravel()


@dataclass(frozen=True, eq=False)
class CatchEdge:
    """Base of the catch edges: the reset map from ``source`` to ``target``.

    Attributes:
        source: Robot of the phase that ends (gripping with ``source.grip_frame``).
        target: Robot of the phase that starts, rooted at ``source.free_hand_frame``.
        swap: Coordinate map between the two rootings.
        rest_required: Class constant: whether the source phase must end with zero
            velocity (a constraint the planner adds).
        uses_dynamics: Class constant: whether the map depends on the source's link
            parameters (those of its free planar root model).
    """

    source: Robot
    target: Robot
    swap: RootSwap

    kind: ClassVar[str] = "catch"
    rest_required: ClassVar[bool] = False
    uses_dynamics: ClassVar[bool] = False

    def __post_init__(self) -> None:
        if self.swap.source is not self.source or self.swap.target is not self.target:
            raise InvalidParameter(
                "swap does not map source to target; build the edge with "
                f"{type(self).__name__}.from_robot(source)"
            )

    @classmethod
    def build(cls, source: Robot, target: Robot, swap: RootSwap,
              max_impulse: float | None = None) -> CatchEdge:
        """The edge of this kind; ``max_impulse`` [N s] is used by kinds that bound it."""
        return cls(source, target, swap)

    @property
    def max_impulse_bound(self) -> float | None:
        """Bound on the catch impulse [N s] this edge imposes, or ``None``."""
        return None

    def add_constraints(self, nlp: NLP, name: str, q_end: Any, v_end: Any,
                        theta: Any = None) -> None:
        """Add the edge's own inequality constraints on the source phase's end (none here).

        ``theta``: the source's free-root link parameters (symbols), for kinds that
        use them (see :meth:`parametric_function`); ``None``: the source's own.
        """

    @classmethod
    def from_robot(cls, source: Robot, **kwargs: Any) -> Any:
        """The edge from ``source`` to ``reroot(source)`` (``kwargs``: subclass fields)."""
        target = reroot(source)
        return cls(source, target, RootSwap.between(source, target), **kwargs)

    def _velocity(self, q: ca.SX, v: ca.SX, theta: ca.SX | None = None) -> ca.SX:
        raise NotImplementedError

    @functools.cached_property
    def _function(self) -> ca.Function:
        q = ca.SX.sym("q", self.source.nq)
        v = ca.SX.sym("v", self.source.nv)
        q_next, _ = self.swap.apply(q, v)
        return ca.Function(f"edge_{self.kind}", [q, v], [q_next, self._velocity(q, v)],
                           ["q", "v"], ["q_next", "v_next"])

    @property
    def theta_size(self) -> int:
        """Entries of the link parameters the map takes (0 if it uses no dynamics)."""
        return sum(self._mask) if self.uses_dynamics else 0

    @functools.cached_property
    def _mask(self) -> tuple[bool, ...]:
        return theta_mask(self.source, free_root=True) if self.uses_dynamics else ()

    def _full(self, theta: Any) -> Any:
        """The full free-root ``theta`` from the entries the map takes."""
        return expand_theta(theta, self._mask)

    def link_parameters(self) -> NDArray[np.float64]:
        """The source's non-zero free-root link parameters the map takes (empty if none)."""
        if not self.uses_dynamics:
            return np.zeros(0)
        return nonzero_parameters(self.source, free_root=True)

    def structure(self) -> tuple[Any, ...]:
        """Everything the map's expression depends on besides the link parameters."""
        key = topology_key(self.source, True) if self.uses_dynamics else None
        return ("edge", self.kind, self.max_impulse_bound, key, self._mask,
                tuple(self.swap.E.ravel().tolist()), tuple(np.round(self.swap.e0, 12).tolist()))

    @functools.cached_property
    def _parametric(self) -> ca.Function:
        q = ca.SX.sym("q", self.source.nq)
        v = ca.SX.sym("v", self.source.nv)
        theta = ca.SX.sym("theta", self.theta_size)
        q_next, _ = self.swap.apply(q, v)
        return ca.Function(f"edge_{self.kind}_p", [q, v, theta],
                           [q_next, self._velocity(q, v, self._full(theta))],
                           ["q", "v", "theta"], ["q_next", "v_next"])

    def parametric_function(self) -> ca.Function:
        """``edge_<kind>_p(q, v, theta) -> (q_next, v_next)`` on SX, built once.

        ``theta`` (:attr:`theta_size` entries, :meth:`link_parameters` for this
        source: the non-zero ones) lets variants of one topology share the expression.
        """
        return self._parametric

    def casadi_function(self) -> ca.Function:
        """``edge_<kind>(q, v) -> (q_next, v_next)`` on SX, built once."""
        return self._function

    def position_map(self, q: Any) -> Any:
        """Joint angles [rad] of ``target`` after the catch (numpy or casadi)."""
        return self.swap.apply(q, np.zeros(self.source.nv))[0]

    def velocity_map(self, q: Any, v: Any) -> Any:
        """Joint velocities [rad/s] of ``target`` just after the catch (numpy or casadi)."""
        symbolic = isinstance(q, _CASADI) or isinstance(v, _CASADI)
        return _out(self._function(q, v)[1], symbolic)

    def apply(self, x: ArrayLike) -> NDArray[np.float64]:
        """Numeric map of the state ``x = [q, v]`` to ``[q_next, v_next]``."""
        x = np.asarray(x, dtype=float)
        q_next, v_next = self._function(x[: self.source.nq], x[self.source.nq :])
        return np.concatenate([_out(q_next, False), _out(v_next, False)])

    def world_offset(self, q: Any) -> Any:
        """Next bar minus this bar in plane coordinates [m] (see :meth:`RootSwap.world_offset`)."""
        return self.swap.world_offset(q)


@dataclass(frozen=True, eq=False)
class RestCatch(CatchEdge):
    """Catch at rest (the paper's setting): ``q`` swapped, ``v_next = 0``.

    The source phase must end with zero velocity (``rest_required``); positions are
    continuous, so the energy is continuous across the edge.
    """

    kind: ClassVar[str] = "rest"
    rest_required: ClassVar[bool] = True

    def _velocity(self, q: ca.SX, v: ca.SX, theta: ca.SX | None = None) -> ca.SX:
        return ca.SX.zeros(self.target.nv)


@dataclass(frozen=True, eq=False)
class ImpactCatch(CatchEdge):
    r"""Catch with velocity: perfectly inelastic impact at the new grip, old hand released.

    With the free planar root model (``q_f = [x, z, q]``, root rotation = ``theta1``),
    the pre-impact velocity is ``v^- = [0, 0, v]`` (the old hand was holding) and

    .. math:: \begin{bmatrix} M & J^T \\ J & 0 \end{bmatrix}
        \begin{bmatrix} v^+ \\ \Lambda \end{bmatrix}
        = \begin{bmatrix} M v^- \\ 0 \end{bmatrix},

    where ``J`` is the in-plane linear Jacobian of ``source.free_hand_frame``. The
    impulse of the bar on the hand is ``-Lambda`` [N s]; ``v_next = E v^+_q``.

    Attributes:
        max_impulse: Bound on the norm of the impulse [N s] for the NLP, or None.
    """

    max_impulse: float | None = None

    kind: ClassVar[str] = "impact"
    uses_dynamics: ClassVar[bool] = True

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.max_impulse is not None and not self.max_impulse > 0.0:
            raise InvalidParameter(f"max_impulse must be > 0 N s, got {self.max_impulse}")

    @classmethod
    def build(cls, source: Robot, target: Robot, swap: RootSwap,
              max_impulse: float | None = None) -> CatchEdge:
        """The impact edge with the impulse bound ``max_impulse`` [N s] (``None``: free)."""
        return cls(source, target, swap, max_impulse)

    @property
    def max_impulse_bound(self) -> float | None:
        """The impulse bound [N s], or ``None``."""
        return self.max_impulse

    def add_constraints(self, nlp: NLP, name: str, q_end: Any, v_end: Any,
                        theta: Any = None) -> None:
        """Keep the impulse within :attr:`max_impulse` (if set)."""
        if self.max_impulse is None:
            return
        margin = (self.impulse_margin(q_end, v_end) if theta is None else
                  self.max_impulse**2 - ca.sumsqr(self._impact(q_end, v_end,
                                                               self._full(theta))[1]))
        nlp.constrain(f"{name}/impulse", margin, 0.0, np.inf)

    def _impact(self, q: ca.SX, v: ca.SX, theta: ca.SX | None = None) -> tuple[ca.SX, ca.SX]:
        """Post-impact free-root velocity ``v^+`` and the bar's impulse on the hand."""
        plane, hand = self.source.plane, self.source.free_hand_frame
        qf = ca.vertcat(0.0, 0.0, q)
        vm = ca.vertcat(0.0, 0.0, v)
        if theta is None:
            free = dynamics_of(self.source, free_root=True)
            M, Jw = free.M(qf), free.frame(hand).J(qf)
        else:
            par = parametric_dynamics_of(self.source, free_root=True)
            M, Jw = par.M(qf, theta), par.frame(hand).J(qf, theta)
        J = ca.mtimes(ca.DM(np.vstack([plane.horizontal, plane.vertical])), Jw)
        MiJt = ca.solve(M, J.T)
        lam = ca.solve(ca.mtimes(J, MiJt), ca.mtimes(J, vm))  # Lambda of the KKT system
        return vm - ca.mtimes(MiJt, lam), -lam

    def _velocity(self, q: ca.SX, v: ca.SX, theta: ca.SX | None = None) -> ca.SX:
        v_plus, _ = self._impact(q, v, theta)
        return self.swap.apply(q, v_plus[2:])[1]

    @functools.cached_property
    def _impulse_function(self) -> ca.Function:
        q = ca.SX.sym("q", self.source.nq)
        v = ca.SX.sym("v", self.source.nv)
        v_plus, impulse = self._impact(q, v)
        return ca.Function("edge_impact_impulse", [q, v], [impulse, v_plus],
                           ["q", "v"], ["impulse", "v_free_plus"])

    def impulse_function(self) -> ca.Function:
        """``edge_impact_impulse(q, v) -> (impulse, v_free_plus)`` on SX, built once.

        ``impulse`` is the bar's impulse on the catching hand in plane coordinates
        (horizontal, vertical) [N s]; ``v_free_plus`` the free-root velocity after
        the impact ``[xdot, zdot, v]`` [m/s, rad/s].
        """
        return self._impulse_function

    def impulse(self, q: Any, v: Any) -> Any:
        """Impulse [N s] of the bar on the catching hand, ``(horizontal, vertical)``."""
        symbolic = isinstance(q, _CASADI) or isinstance(v, _CASADI)
        return _out(self._impulse_function(q, v)[0], symbolic)

    def impulse_margin(self, q: Any, v: Any) -> Any:
        """``max_impulse^2 - |impulse|^2`` [N^2 s^2]: keep it ``>= 0`` in the NLP.

        Raises:
            InvalidParameter: ``max_impulse`` is None.
        """
        if self.max_impulse is None:
            raise InvalidParameter("this ImpactCatch has no max_impulse; pass max_impulse=...")
        lam = self.impulse(q, v)
        return self.max_impulse**2 - (ca.sumsqr(lam) if isinstance(lam, _CASADI) else lam @ lam)


CATCH_EDGES: dict[str, type[CatchEdge]] = {cls.kind: cls for cls in (RestCatch, ImpactCatch)}
"""The catch registry, by kind: the planner looks an edge class up here and asks it."""


def catch_edge(kind: str) -> type[CatchEdge]:
    """The catch edge class of ``kind`` (``"rest"`` or ``"impact"``).

    Raises:
        InvalidParameter: For an unknown kind.
    """
    return lookup(CATCH_EDGES, kind, "catch")
