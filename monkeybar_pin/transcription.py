"""Collocation schemes: how one interval of a phase becomes equality constraints.

Both schemes see the state ``x = [q, v]``, its derivative ``f = [v, a]`` at the
interval ends (and, for Hermite-Simpson, at the midpoint) and the step ``h`` [s].
They also provide their own interpolants (state and torque inside an interval),
which verification and :class:`~monkeybar_pin.trajectory.Trajectory` reuse.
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

    @abstractmethod
    def midpoint_state(self, x0: Any, x1: Any, f0: Any, f1: Any, h: Any) -> Any:
        """Interpolated state at the interval midpoint (Hermite-Simpson only)."""

    @abstractmethod
    def defect(self, x0: Any, x1: Any, f0: Any, f1: Any, fm: Any, h: Any) -> Any:
        """Collocation defect, zero when the interval is dynamically consistent."""

    @abstractmethod
    def quadrature(self, l0: Any, l1: Any, lm: Any, h: Any) -> Any:
        """Integral over the interval of a running term with samples l0, lm, l1."""

    @abstractmethod
    def torque(self, s: float, h: float, u0: np.ndarray, u1: np.ndarray,
               um: np.ndarray | None) -> np.ndarray:
        """Torque at time ``s`` in [0, h] inside the interval [N m]."""


class Trapezoidal(Scheme):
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


class HermiteSimpson(Scheme):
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
        return h / 6 * (l0 + 4 * lm + l1)

    def torque(self, s: float, h: float, u0: np.ndarray, u1: np.ndarray,
               um: np.ndarray | None) -> np.ndarray:
        """Quadratic through ``u0`` (s=0), ``um`` (s=h/2), ``u1`` (s=h)."""
        assert um is not None
        r = s / h
        return (2 * (r - 0.5) * (r - 1)) * u0 + (-4 * r * (r - 1)) * um + (2 * r * (r - 0.5)) * u1


SCHEMES: dict[str, Scheme] = {"hermite_simpson": HermiteSimpson(), "trapezoidal": Trapezoidal()}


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
