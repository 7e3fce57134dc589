"""The edges around a flight phase: the release of a bar and the catch from flight.

* :class:`ReleaseEdge`: the gripping hand opens. The state of the swing, ``(q, v)``
  in the robot rooted at that hand, becomes the free-root state
  ``q_f = [0, 0, q]``, ``v_f = [0, 0, v]`` (the hand at the release bar, at rest on
  it): positions and velocities are continuous, so are the hand's velocity and the
  momentum. The hand may only pull on the bar up to the release:
  :meth:`ReleaseEdge.tension` is the arm tension [N] from the free-root dynamics
  (``M_f a_f + b_f`` on the root rows is the bar's force on the hand), kept ``>= 0``
  at every knot of the swing that ends in the release.
* :class:`FlightCatch`: the free hand meets the target bar with velocity; a
  perfectly inelastic impact (the KKT system of
  :class:`~monkeybar_pin.ocp.transcription.edges.ImpactCatch`, here from a floating chain) stops
  the hand, and the post-impact velocities map into the next swing's coordinates
  through the :class:`~monkeybar_pin.robot.rerooting.RootSwap`.

All maps are CasADi SX functions of the free-root link parameters (the source's
non-zero ones), so a robot variant of one topology reuses the expressions.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.robot.dynamics import next_link
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.parametric import (
    expand_theta,
    nonzero_parameters,
    parametric_dynamics_of,
    theta_mask,
)
from monkeybar_pin.robot.rerooting import RootSwap


def _plane_rows(robot: Robot) -> ca.DM:
    return ca.DM(np.vstack([robot.plane.horizontal, robot.plane.vertical]))


@dataclass(frozen=True, eq=False)
class ReleaseEdge:
    """Release of the gripping hand of ``robot``: swing state -> flight state.

    Attributes:
        robot: The robot rooted at the releasing hand.
    """

    robot: Robot

    kind = "release"

    @property
    def theta_size(self) -> int:
        """Entries of the free-root link parameters the tension takes."""
        return sum(self._mask)

    @functools.cached_property
    def _mask(self) -> tuple[bool, ...]:
        return theta_mask(self.robot, free_root=True)

    def link_parameters(self) -> NDArray[np.float64]:
        """The robot's non-zero free-root link parameters."""
        return nonzero_parameters(self.robot, free_root=True)

    def apply(self, q: Any, v: Any) -> tuple[Any, Any]:
        """``(q_f, v_f)`` of the flight from the swing's end ``(q, v)`` (numpy or casadi)."""
        if isinstance(q, (ca.SX, ca.MX)) or isinstance(v, (ca.SX, ca.MX)):
            return ca.vertcat(0.0, 0.0, q), ca.vertcat(0.0, 0.0, v)
        q, v = (np.asarray(x, dtype=float).ravel() for x in (q, v))
        return np.concatenate([[0.0, 0.0], q]), np.concatenate([[0.0, 0.0], v])

    @functools.cached_property
    def _tension(self) -> ca.Function:
        r = self.robot
        q, v, a = (ca.SX.sym(n, r.nq) for n in ("q", "v", "a"))
        theta = ca.SX.sym("theta", self.theta_size)
        full = expand_theta(theta, self._mask)
        par = parametric_dynamics_of(r, free_root=True)
        qf, vf = self.apply(q, v)
        af = ca.vertcat(0.0, 0.0, a)
        force = (ca.mtimes(par.M(qf, full), af) + par.b(qf, vf, full))[:2]
        d = -ca.mtimes(_plane_rows(r), par.frame(next_link(r)).p(qf, full))
        return ca.Function("grip_tension", [q, v, a, theta], [ca.dot(force, d) / ca.norm_2(d)],
                           ["q", "v", "a", "theta"], ["tension"])

    def tension_function(self) -> ca.Function:
        """``grip_tension(q, v, a, theta) -> tension`` [N] on SX, built once.

        The bar's force on the gripping hand along the first link (from the next
        chain joint towards the hand): positive when the hand pulls on the bar.
        """
        return self._tension

    def tension(self, q: Any, v: Any, a: Any) -> float:
        """Arm tension [N] at one gripped state, with the robot's own link parameters."""
        return float(self._tension(q, v, a, self.link_parameters()))


@dataclass(frozen=True, eq=False)
class FlightCatch:
    r"""Catch from flight: inelastic impact of the free hand on the target bar.

    With ``J`` the in-plane linear Jacobian of ``source.free_hand_frame`` on the free
    planar root model and ``v^-`` the whole flight velocity,

    .. math:: \begin{bmatrix} M & J^T \\ J & 0 \end{bmatrix}
        \begin{bmatrix} v^+ \\ \Lambda \end{bmatrix}
        = \begin{bmatrix} M v^- \\ 0 \end{bmatrix};

    the impulse of the bar on the hand is ``-Lambda`` [N s] and the next swing starts
    from ``E q`` (the swap of the flight's angles) with ``E v^+_q``.

    Attributes:
        source: The robot rooted at the hand that released (the flight's model).
        target: The robot rooted at the catching hand.
        swap: Coordinate map between the two rootings.
        max_impulse: Bound on the impulse norm [N s], or ``None``.
    """

    source: Robot
    target: Robot
    swap: RootSwap
    max_impulse: float | None = None

    kind = "flight_catch"

    def __post_init__(self) -> None:
        if self.swap.source is not self.source or self.swap.target is not self.target:
            raise InvalidParameter("swap does not map source to target; build it with "
                                   "RootSwap.between(source, target)")
        if self.max_impulse is not None and not self.max_impulse > 0.0:
            raise InvalidParameter(f"max_impulse must be > 0 N s, got {self.max_impulse}")

    @property
    def theta_size(self) -> int:
        """Entries of the free-root link parameters the map takes."""
        return sum(self._mask)

    @functools.cached_property
    def _mask(self) -> tuple[bool, ...]:
        return theta_mask(self.source, free_root=True)

    def link_parameters(self) -> NDArray[np.float64]:
        """The source's non-zero free-root link parameters."""
        return nonzero_parameters(self.source, free_root=True)

    def _impact(self, qf: ca.SX, vf: ca.SX, theta: ca.SX) -> tuple[ca.SX, ca.SX]:
        par = parametric_dynamics_of(self.source, free_root=True)
        M = par.M(qf, theta)
        J = ca.mtimes(_plane_rows(self.source), par.frame(self.source.free_hand_frame).J(qf, theta))
        MiJt = ca.solve(M, J.T)
        lam = ca.solve(ca.mtimes(J, MiJt), ca.mtimes(J, vf))
        return vf - ca.mtimes(MiJt, lam), -lam

    @functools.cached_property
    def _function(self) -> ca.Function:
        nqf = self.source.nq + 2
        qf, vf = ca.SX.sym("q", nqf), ca.SX.sym("v", nqf)
        theta = ca.SX.sym("theta", self.theta_size)
        v_plus, impulse = self._impact(qf, vf, expand_theta(theta, self._mask))
        q_next, v_next = self.swap.apply(qf[2:], v_plus[2:])
        return ca.Function("edge_flight_catch", [qf, vf, theta],
                           [q_next, v_next, impulse, v_plus],
                           ["q", "v", "theta"], ["q_next", "v_next", "impulse", "v_free_plus"])

    def casadi_function(self) -> ca.Function:
        """``edge_flight_catch(q_f, v_f, theta) -> (q_next, v_next, impulse, v_free_plus)``.

        ``impulse``: the bar's impulse on the catching hand (horizontal, vertical)
        [N s]; ``v_free_plus``: the free-root velocity just after the impact.
        """
        return self._function

    def apply(self, qf: Any, vf: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Numeric ``(q_next, v_next)`` of the next swing from the flight's end."""
        out = self._function(qf, vf, self.link_parameters())
        return (np.asarray(out[0], dtype=float).ravel(), np.asarray(out[1], dtype=float).ravel())

    def impulse(self, qf: Any, vf: Any) -> NDArray[np.float64]:
        """The bar's impulse on the catching hand (horizontal, vertical) [N s]."""
        return np.asarray(self._function(qf, vf, self.link_parameters())[2], dtype=float).ravel()

    def post_velocity(self, qf: Any, vf: Any) -> NDArray[np.float64]:
        """The free-root velocity just after the impact ``[xdot, zdot, v]``."""
        return np.asarray(self._function(qf, vf, self.link_parameters())[3], dtype=float).ravel()


FLIGHT_EDGES: dict[str, type] = {cls.kind: cls for cls in (ReleaseEdge, FlightCatch)}
"""The edges around a flight phase, by kind."""
