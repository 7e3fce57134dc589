"""Collocation schemes: how one interval of a phase becomes equality constraints.

Every scheme sees the state ``x = [q, v]``, its derivative ``f = [v, a]`` at the
interval ends (and, for Hermite-Simpson, at the midpoint) and the step ``h`` [s].
Schemes with :attr:`Scheme.interior` nodes (Lobatto IIIA with five nodes) also
carry a state variable per interior node. Each scheme provides its own
interpolants (state and torque inside an interval), which verification and
:class:`~monkeybar_pin.ocp.trajectory.Trajectory` reuse.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from monkeybar_pin.errors import InvalidParameter


class Scheme(ABC):
    """A direct-collocation scheme."""

    name: str
    uses_midpoint: bool
    local_order: int  # per-interval state error ~ h**local_order
    interior: tuple[float, ...] = ()  # nodes in (0, 1) with their own state variables

    @abstractmethod
    def quadrature(self, l0: Any, l1: Any, lm: Any, h: Any) -> Any:
        """Integral over the interval of a running term with samples l0, lm, l1."""

    @abstractmethod
    def torque(self, s: float, h: float, u0: np.ndarray, u1: np.ndarray,
               um: np.ndarray | None) -> np.ndarray:
        """Torque at time ``s`` in [0, h] inside the interval [N m]."""


class KnotScheme(Scheme):
    """A scheme whose defects follow from the knot values alone (no interior states)."""

    @abstractmethod
    def midpoint_state(self, x0: Any, x1: Any, f0: Any, f1: Any, h: Any) -> Any:
        """Interpolated state at the interval midpoint (Hermite-Simpson only)."""

    @abstractmethod
    def defect(self, x0: Any, x1: Any, f0: Any, f1: Any, fm: Any, h: Any) -> Any:
        """Collocation defect, zero when the interval is dynamically consistent."""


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

    def torque(self, s: float, h: float, u0: np.ndarray, u1: np.ndarray,
               um: np.ndarray | None) -> np.ndarray:
        """Linear interpolation."""
        return u0 + (u1 - u0) * (s / h)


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

    def torque(self, s: float, h: float, u0: np.ndarray, u1: np.ndarray,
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

    def torque(self, s: float, h: float, u0: np.ndarray, u1: np.ndarray,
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


SCHEMES: dict[str, Scheme] = {"hermite_simpson": HermiteSimpson(), "trapezoidal": Trapezoidal(),
                              "lobatto5": Lobatto5()}


def get_scheme(name: str) -> Scheme:
    """The scheme called ``name``.

    Raises:
        InvalidParameter: For an unknown name.
    """
    try:
        return SCHEMES[name]
    except KeyError:
        raise InvalidParameter(
            f"unknown collocation scheme {name!r}; choose one of {sorted(SCHEMES)}") from None
