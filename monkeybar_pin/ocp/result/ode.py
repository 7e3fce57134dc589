"""An adaptive explicit Runge-Kutta integrator on [0, 1]: Dormand and Prince's 5(4) pair.

Verification integrates every interval of a phase from its knot
(:mod:`~monkeybar_pin.ocp.result.reintegrate`). SciPy's ``solve_ivp`` would do, but
importing ``scipy.integrate`` takes about 0.45 s, a quarter of the default
``monkeybar plan``; this module needs NumPy only. It is the method of
``solve_ivp(method="RK45")`` (J. R. Dormand and P. J. Prince, "A family of embedded
Runge-Kutta formulae", J. Comp. Appl. Math. 6, 1980): the fifth-order solution is
propagated, the embedded fourth-order one estimates the local error, and the
step is accepted when every component's estimate is within its tolerance (the
largest component, not a mean over them, so that many independent intervals
integrated as one system each keep their own bound). Between accepted steps the
solution is the cubic Hermite interpolant of the states and their derivatives.
``tests/test_reintegrate.py`` checks it against SciPy's DOP853.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
)
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
"""Fifth-order weights (the last stage is the derivative at the new point)."""
_B4 = np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100,
                1 / 40])
"""Embedded fourth-order weights."""
_E = _B - _B4
MAX_STEPS = 20000
"""Accepted and rejected steps allowed before the integration is given up."""
_SAFETY, _SHRINK, _GROW = 0.9, 0.2, 5.0


class IntegrationFailed(RuntimeError):
    """The solution left the finite numbers, or needed more than :data:`MAX_STEPS` steps."""


@dataclass(frozen=True)
class Solution:
    """The integrated solution on [0, 1].

    Attributes:
        r: Accepted step points, from 0 to 1.
        y: States at them, one row each.
        f: Derivatives at them, one row each.
    """

    r: Array
    y: Array
    f: Array

    def __call__(self, r: Array) -> Array:
        """States at the points ``r`` in [0, 1] (cubic Hermite between steps), len(r) x n."""
        r = np.clip(np.atleast_1d(np.asarray(r, dtype=float)), 0.0, 1.0)
        i = np.clip(np.searchsorted(self.r, r, side="right") - 1, 0, len(self.r) - 2)
        h = (self.r[i + 1] - self.r[i])[:, None]
        t = ((r - self.r[i])[:, None]) / h
        y0, y1, f0, f1 = self.y[i], self.y[i + 1], self.f[i], self.f[i + 1]
        return ((2 * t**3 - 3 * t**2 + 1) * y0 + (t**3 - 2 * t**2 + t) * h * f0
                + (-2 * t**3 + 3 * t**2) * y1 + (t**3 - t**2) * h * f1)


def _error_ratio(err: Array, y: Array, y_new: Array, rtol: float, atol: float) -> float:
    scale = atol + rtol * np.maximum(np.abs(y), np.abs(y_new))
    return float(np.max(np.abs(err) / scale))


def _first_step(fun: Callable[[float, Array], Array], y0: Array, f0: Array, rtol: float,
                atol: float) -> float:
    """A first step of about the size the error control would choose (Hairer's estimate)."""
    scale = atol + rtol * np.abs(y0)
    d0, d1 = np.max(np.abs(y0) / scale), np.max(np.abs(f0) / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, 1.0)
    f1 = fun(h0, y0 + h0 * f0)
    d2 = np.max(np.abs(f1 - f0) / scale) / h0
    h1 = (max(1e-6, h0 * 1e-3) if max(d1, d2) <= 1e-15
          else (0.01 / max(d1, d2)) ** (1 / 5))
    return float(min(100 * h0, h1, 1.0))


def dopri5(fun: Callable[[float, Array], Array], y0: Array, rtol: float,
           atol: float) -> Solution:
    """Integrate ``dy/dr = fun(r, y)`` from ``y(0) = y0`` over r in [0, 1].

    Args:
        fun: The right-hand side, ``(r, y) -> dy/dr``.
        y0: The initial state.
        rtol: Relative tolerance per component and step.
        atol: Absolute tolerance per component and step.

    Returns:
        The solution at the accepted steps, callable between them.

    Raises:
        IntegrationFailed: The state or its derivative is not finite, or the steps ran out.
    """
    y = np.asarray(y0, dtype=float)
    f = fun(0.0, y)
    if not (np.isfinite(y).all() and np.isfinite(f).all()):
        raise IntegrationFailed("the initial state or its derivative is not finite")
    rs, ys, fs = [0.0], [y], [f]
    r, h = 0.0, _first_step(fun, y, f, rtol, atol)
    for _ in range(MAX_STEPS):
        h = min(h, 1.0 - r)
        k = [f]
        for c, a in zip(_C[1:], _A[1:], strict=True):
            k.append(fun(r + c * h, y + h * sum(ai * ki for ai, ki in zip(a, k, strict=True))))
        y_new = y + h * sum(b * ki for b, ki in zip(_B[:6], k, strict=True))
        f_new = fun(r + h, y_new)
        k.append(f_new)
        err = h * sum(e * ki for e, ki in zip(_E, k, strict=True))
        ratio = _error_ratio(err, y, y_new, rtol, atol)
        if not np.isfinite(ratio):  # a step too long for the motion, or a motion that ends
            h *= _SHRINK
            if h < 1e-14:
                raise IntegrationFailed("the solution is not finite")
            continue
        if ratio <= 1.0:
            r = 1.0 if 1.0 - (r + h) < 1e-14 else r + h
            y, f = y_new, f_new
            rs.append(r)
            ys.append(y)
            fs.append(f)
            if r >= 1.0:
                return Solution(np.array(rs), np.array(ys), np.array(fs))
        grow = _GROW if ratio == 0.0 else min(_GROW, max(_SHRINK, _SAFETY * ratio ** -0.2))
        h *= grow if ratio <= 1.0 else min(1.0, grow)
        if h < 1e-14:
            raise IntegrationFailed("the step fell below 1e-14 of the interval")
    raise IntegrationFailed(f"more than {MAX_STEPS} steps")
