"""Collocation schemes: how one interval of a phase becomes equality constraints.

Every scheme sees the state ``x = [q, v]``, its derivative ``f = [v, a]`` at the
interval ends (and, for Hermite-Simpson, at the midpoint) and the step ``h`` [s].
Schemes with :attr:`Scheme.interior` nodes (Lobatto IIIA with five nodes) also
carry a state variable per interior node. Each scheme provides its own
interpolants (state and torque inside an interval), which verification and
:class:`~monkeybar_pin.ocp.result.trajectory.Trajectory` reuse.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._fields import lookup
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.nlp import NLP

Accel = Callable[[str, int, Any, Any], Any]
"""``accel(name, rows, X, U) -> A``: accelerations [rad/s^2] of a block of states and torques."""


class Collocation:
    """What a scheme wrote into the NLP for one phase.

    Attributes:
        defects: Collocation defects, zero when the phase is dynamically consistent.
        Xm: Midpoint states (Hermite-Simpson) or ``None``.
        Am: Midpoint accelerations (Hermite-Simpson) or ``None``.
        Z: Interior node states (Lobatto IIIA), one (N - 1) x (nq + nv) block per node.
        Az: Accelerations at the interior nodes, (N - 1) x nv each.
    """

    def __init__(self, defects: Any, Xm: Any = None, Am: Any = None,
                 Z: tuple[Any, ...] = (), Az: tuple[Any, ...] = ()) -> None:
        self.defects, self.Xm, self.Am, self.Z, self.Az = defects, Xm, Am, Z, Az


class Scheme(ABC):
    """A direct-collocation scheme.

    Attributes:
        name: Registry name (``Transcription.scheme``).
        uses_midpoint: Whether the scheme has a midpoint torque per interval.
        local_order: Per-interval state error ~ ``h**local_order``.
        interior: Nodes in (0, 1) with their own state variables.
        reference_degree: Degree of the polynomial pieces a tracking reference uses.
        continuation_from: Scheme whose solution seeds a cold solve of this one, or
            ``None`` (solved directly from the initial guess).
    """

    name: str
    uses_midpoint: bool
    local_order: int
    interior: tuple[float, ...] = ()
    reference_degree: int = 3
    continuation_from: str | None = None

    @abstractmethod
    def collocate(self, nlp: NLP, prefix: str, X: Any, U: Any, Um: Any, F: Any, Hx: Any,
                  accel: Accel) -> Collocation:
        """Write the scheme's interior variables into ``nlp`` and return its defects.

        Args:
            nlp: The NLP under construction.
            prefix: The phase's name prefix.
            X: Knot states, N x (nq + nv).
            U: Knot torques, N x nu [N m].
            Um: Midpoint torques, (N - 1) x nu, or ``None``.
            F: Knot state derivatives ``[v, a]``, N x (nq + nv).
            Hx: Steps repeated over the state columns, (N - 1) x (nq + nv) [s].
            accel: Accelerations of a block of states and torques.
        """

    @abstractmethod
    def interpolate(self, d: float, h: float, x0: NDArray[np.float64], x1: NDArray[np.float64],
                    f0: NDArray[np.float64], f1: NDArray[np.float64],
                    stages: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """The state inside an interval at time ``d`` from its start, by the scheme's interpolant.

        Args:
            d: Time from the interval start, in [0, h] [s].
            h: Step [s].
            x0: State ``[q, v]`` at the interval start.
            x1: State at the interval end.
            f0: ``[v, a]`` at the start.
            f1: ``[v, a]`` at the end.
            stages: Interior node ``[q, v, a]`` rows (Lobatto IIIA) or ``None``.
        """

    @abstractmethod
    def quadrature(self, l0: Any, l1: Any, lm: Any, h: Any) -> Any:
        """Integral over the interval of a running term with samples l0, lm, l1."""

    @abstractmethod
    def torque(self, s: Any, h: Any, u0: np.ndarray, u1: np.ndarray,
               um: np.ndarray | None) -> np.ndarray:
        """Torque at time ``s`` in [0, h] inside the interval [N m].

        ``s`` and ``h`` may be arrays that broadcast against the torques: one column of
        times and steps per row of ``u0``, ``u1`` and ``um`` (several intervals at once),
        or a column of times for one interval.
        """


class KnotScheme(Scheme):
    """A scheme whose defects follow from the knot values alone (no interior states)."""

    @abstractmethod
    def midpoint_state(self, x0: Any, x1: Any, f0: Any, f1: Any, h: Any) -> Any:
        """Interpolated state at the interval midpoint (Hermite-Simpson only)."""

    @abstractmethod
    def defect(self, x0: Any, x1: Any, f0: Any, f1: Any, fm: Any, h: Any) -> Any:
        """Collocation defect, zero when the interval is dynamically consistent."""

    def collocate(self, nlp: NLP, prefix: str, X: Any, U: Any, Um: Any, F: Any, Hx: Any,
                  accel: Accel) -> Collocation:
        """Defects from the knots (and the interpolated midpoint, if the scheme has one)."""
        Xm = Am = Fm = None
        if self.uses_midpoint:
            nq = F.shape[1] // 2
            Xm = self.midpoint_state(X[:-1, :], X[1:, :], F[:-1, :], F[1:, :], Hx)
            Am = accel("am", X.shape[0] - 1, Xm, Um)
            Fm = ca.horzcat(Xm[:, nq:], Am)
        return Collocation(self.defect(X[:-1, :], X[1:, :], F[:-1, :], F[1:, :], Fm, Hx), Xm, Am)

    def interpolate(self, d: float, h: float, x0: NDArray[np.float64], x1: NDArray[np.float64],
                    f0: NDArray[np.float64], f1: NDArray[np.float64],
                    stages: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """Cubic Hermite of ``q`` with slopes ``v`` and of ``v`` with slopes ``a``."""
        nq, r = len(x0) // 2, d / h
        q = cubic_hermite(r, h, x0[:nq], x1[:nq], x0[nq:], x1[nq:])
        v = cubic_hermite(r, h, x0[nq:], x1[nq:], f0[nq:], f1[nq:])
        return np.concatenate([q, v])


def _quadratic_weights(r: float) -> tuple[float, float, float]:
    """Weights of ``u0, um, u1`` in the quadratic torque interpolant at ``s = r h``."""
    return 2 * (r - 0.5) * (r - 1), -4 * r * (r - 1), 2 * r * (r - 0.5)


def _quadratic_torque(s: float, h: float, u0: Any, u1: Any, um: Any) -> Any:
    """The quadratic through ``u0`` (s=0), ``um`` (s=h/2), ``u1`` (s=h)."""
    if um is None:
        raise InvalidParameter("this scheme's torque needs the midpoint torque tau_mid")
    w0, wm, w1 = _quadratic_weights(s / h)
    return w0 * u0 + wm * um + w1 * u1


def cubic_hermite(r: float, h: Any, x0: Any, x1: Any, d0: Any, d1: Any) -> Any:
    """The cubic through ``x0`` (s=0) and ``x1`` (s=h) with slopes ``d0``, ``d1``, at s = r h."""
    return ((2 * r**3 - 3 * r**2 + 1) * x0 + (r**3 - 2 * r**2 + r) * h * d0
            + (-2 * r**3 + 3 * r**2) * x1 + (r**3 - r**2) * h * d1)


def _simpson(l0: Any, l1: Any, lm: Any, h: Any) -> Any:
    return h / 6 * (l0 + 4 * lm + l1)


class Trapezoidal(KnotScheme):
    """Trapezoidal collocation: ``x1 - x0 = h/2 (f0 + f1)``, linear torque."""

    name = "trapezoidal"
    uses_midpoint = False
    local_order = 3

    def midpoint_state(self, x0: Any, x1: Any, f0: Any, f1: Any, h: Any) -> Any:
        """Not used by this scheme."""
        return None

    def defect(self, x0: Any, x1: Any, f0: Any, f1: Any, fm: Any, h: Any) -> Any:
        """``x1 - x0 - h/2 (f0 + f1)``."""
        return x1 - x0 - h / 2 * (f0 + f1)

    def quadrature(self, l0: Any, l1: Any, lm: Any, h: Any) -> Any:
        """Trapezoid rule."""
        return h / 2 * (l0 + l1)

    def torque(self, s: Any, h: Any, u0: np.ndarray, u1: np.ndarray,
               um: np.ndarray | None) -> np.ndarray:
        """Linear interpolation."""
        return u0 + (u1 - u0) * (s / h)

    def interpolate(self, d: float, h: float, x0: NDArray[np.float64], x1: NDArray[np.float64],
                    f0: NDArray[np.float64], f1: NDArray[np.float64],
                    stages: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """``q = q0 + v0 d + (v1 - v0) d^2 / (2h)``, ``v`` linear."""
        nq, r = len(x0) // 2, d / h
        v0, v1 = x0[nq:], x1[nq:]
        q = x0[:nq] + v0 * d + (v1 - v0) * d**2 / (2.0 * h)
        return np.concatenate([q, v0 + (v1 - v0) * r])


class HermiteSimpson(KnotScheme):
    """Separated Hermite-Simpson collocation (Drake's DirectCollocation default).

    ``x_m = (x0 + x1)/2 + h/8 (f0 - f1)``, ``x1 - x0 = h/6 (f0 + 4 f_m + f1)``, with a
    midpoint torque; the torque is the quadratic through ``u0, u_m, u1``.
    """

    name = "hermite_simpson"
    uses_midpoint = True
    local_order = 5

    def midpoint_state(self, x0: Any, x1: Any, f0: Any, f1: Any, h: Any) -> Any:
        """Cubic Hermite interpolant at ``h/2``."""
        return (x0 + x1) / 2 + h / 8 * (f0 - f1)

    def defect(self, x0: Any, x1: Any, f0: Any, f1: Any, fm: Any, h: Any) -> Any:
        """Simpson quadrature of the dynamics."""
        return x1 - x0 - h / 6 * (f0 + 4 * fm + f1)

    def quadrature(self, l0: Any, l1: Any, lm: Any, h: Any) -> Any:
        """Simpson's rule."""
        return _simpson(l0, l1, lm, h)

    def torque(self, s: Any, h: Any, u0: np.ndarray, u1: np.ndarray,
               um: np.ndarray | None) -> np.ndarray:
        """Quadratic through ``u0`` (s=0), ``um`` (s=h/2), ``u1`` (s=h)."""
        return _quadratic_torque(s, h, u0, u1, um)


class Lobatto5(Scheme):
    """Lobatto IIIA collocation with five nodes per interval (order 8).

    Nodes ``c = 0, (7 - sqrt 21)/14, 1/2, (7 + sqrt 21)/14, 1``; the three interior
    nodes carry state variables ``z_i``. The state is the quintic polynomial with
    ``x(0) = x0`` whose derivative equals the dynamics at all five nodes:
    ``z_i = x0 + h sum_j A_ij f_j`` and ``x1 = x0 + h sum_j A_4j f_j``. The torque
    is Hermite-Simpson's quadratic through ``u0, u_m, u1`` (the same torque
    variables and the same Simpson quadrature of the cost), so the two schemes
    plan over the same torques and differ only in how exactly they integrate the
    dynamics: the local state error drops from ``O(h^5)`` to ``O(h^9)``.
    """

    name = "lobatto5"
    uses_midpoint = True
    local_order = 9
    interior = ((7 - 21**0.5) / 14, 0.5, (7 + 21**0.5) / 14)
    reference_degree = 5
    continuation_from = "hermite_simpson"

    def __init__(self) -> None:
        self.nodes = np.array((0.0, *self.interior, 1.0))
        # A[i, j] = integral over [0, c_i] of the j-th Lagrange basis polynomial.
        self._basis_integrals = []
        for j, cj in enumerate(self.nodes):
            others = np.delete(self.nodes, j)
            basis = np.poly1d(np.poly(others)) / np.prod(cj - others)
            self._basis_integrals.append(np.polyint(basis))
        self.matrix = np.array([[float(P(ci)) for P in self._basis_integrals]
                                for ci in self.nodes])

    def quadrature(self, l0: Any, l1: Any, lm: Any, h: Any) -> Any:
        """Simpson's rule (as Hermite-Simpson, so costs are comparable)."""
        return _simpson(l0, l1, lm, h)

    def torque(self, s: Any, h: Any, u0: np.ndarray, u1: np.ndarray,
               um: np.ndarray | None) -> np.ndarray:
        """Quadratic through ``u0`` (s=0), ``um`` (s=h/2), ``u1`` (s=h)."""
        return _quadratic_torque(s, h, u0, u1, um)

    def stage_defects(self, x0: Any, x1: Any, z: list[Any], f: list[Any], h: Any) -> list[Any]:
        """Collocation defects of the interior states and of ``x1``.

        Args:
            x0: State at the interval start.
            x1: State at the interval end.
            z: The three interior node states.
            f: State derivatives at the five nodes, in order.
            h: Step [s].
        """
        targets = [*z, x1]
        return [targets[i - 1] - x0 - h * sum(float(self.matrix[i, j]) * f[j]
                                              for j in range(len(self.nodes)))
                for i in range(1, len(self.nodes))]

    def state(self, r: float, h: float, x0: np.ndarray, f: list[np.ndarray]) -> np.ndarray:
        """The interval's quintic state at ``s = r h`` (``f`` at the five nodes)."""
        return x0 + h * sum(float(P(r)) * fj for P, fj in zip(self._basis_integrals, f,
                                                              strict=True))

    def collocate(self, nlp: NLP, prefix: str, X: Any, U: Any, Um: Any, F: Any, Hx: Any,
                  accel: Accel) -> Collocation:
        """Interior node states as variables (torques by the quadratic), stage defects."""
        n, nq = X.shape[0], F.shape[1] // 2
        Z: list[Any] = []
        Az: list[Any] = []
        for i, c in enumerate(self.interior):
            Z.append(nlp.variable(f"{prefix}/z{i}", n - 1, X.shape[1]))
            Az.append(accel(f"az{i}", n - 1, Z[-1], self.torque(c, 1.0, U[:-1, :], U[1:, :], Um)))
        f_nodes = [F[:-1, :], *(ca.horzcat(z[:, nq:], a) for z, a in zip(Z, Az, strict=True)),
                   F[1:, :]]
        defects = ca.vertcat(*self.stage_defects(X[:-1, :], X[1:, :], Z, f_nodes, Hx))
        return Collocation(defects, Z=tuple(Z), Az=tuple(Az))

    def interpolate(self, d: float, h: float, x0: NDArray[np.float64], x1: NDArray[np.float64],
                    f0: NDArray[np.float64], f1: NDArray[np.float64],
                    stages: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """The quintic collocation polynomial through the knots and the interior nodes."""
        if stages is None:
            raise InvalidParameter("the lobatto5 interpolant needs the interior node states")
        nq = len(x0) // 2
        f = [f0, *(st[nq:] for st in stages), f1]
        return self.state(d / h, h, x0, f)


SCHEMES: dict[str, Scheme] = {s.name: s for s in (HermiteSimpson(), Trapezoidal(), Lobatto5())}
"""The scheme registry, by name: every caller looks a scheme up here and asks it."""

SCHEME_NAMES: tuple[str, ...] = tuple(SCHEMES)
"""Registered scheme names, the default (the paper's Hermite-Simpson) first."""


def get_scheme(name: str) -> Scheme:
    """The scheme called ``name``.

    Raises:
        InvalidParameter: For an unknown name.
    """
    return lookup(SCHEMES, name, "collocation scheme", sorted(SCHEMES))


def effort_of(tau: NDArray[np.float64], tau_mid: NDArray[np.float64] | None,
              h: NDArray[np.float64]) -> float:
    """Integral of |tau|^2 dt over a phase [N^2 m^2 s].

    Simpson's rule with the midpoint torques (Hermite-Simpson), else the trapezoidal rule.

    Args:
        tau: Knot torques, N x nu [N m].
        tau_mid: Midpoint torques, (N - 1) x nu [N m], or ``None``.
        h: Interval durations, N - 1 [s].
    """
    sq = np.sum(tau**2, axis=1)
    if tau_mid is not None:
        return float(np.sum(h / 6 * (sq[:-1] + 4 * np.sum(tau_mid**2, 1) + sq[1:])))
    return float(np.sum(h / 2 * (sq[:-1] + sq[1:])))


MAX_UNIFORM_STEPS = 3
"""Most steps one uniform refinement round takes (:func:`uniform_steps`)."""
ASYMPTOTIC_ERROR = 1.0
"""Largest error [rad, rad/s] taken to fall at the scheme's order: a mesh that misses
the motion by a radian does not resolve it at all, and its next error is anyone's
guess (one step then)."""


def uniform_steps(max_error: float, tolerance: float, order: int, factor: float = 1.5) -> int:
    """How many ``factor`` steps a uniform mesh refinement takes at once.

    As many as the scheme's own order predicts to bring ``max_error`` down to the
    ``tolerance`` (the error falls as ``h**order``), at least one and at most
    :data:`MAX_UNIFORM_STEPS`: a mesh far too coarse goes to the mesh it needs in one
    round instead of solving every mesh between. An error of
    :data:`ASYMPTOTIC_ERROR` or more gets one step. Taken in turn (each ``factor``
    times the intervals, rounded up), the steps keep the knot counts of single
    rounds, so solvers built for them are shared
    (:func:`~monkeybar_pin.ocp.planning.phase.refined_spec`).
    """
    if not (math.isfinite(max_error) and ASYMPTOTIC_ERROR > max_error > tolerance > 0):
        return 1
    n = math.ceil(math.log(max_error / tolerance) / (order * math.log(factor)))
    return int(min(MAX_UNIFORM_STEPS, max(1, n)))
