"""The verification's integrator: Dormand and Prince's explicit 8(5,3) Runge-Kutta pair.

:func:`integrate` is the method SciPy's ``solve_ivp(method="DOP853")`` runs, step for
step: the same Butcher tableau (read from SciPy's own table,
``scipy/integrate/_ivp/dop853_coefficients.py``), the same first step, the same
error norm (the fifth-order estimate corrected by the third-order one, Hairer,
Norsett and Wanner, *Solving Ordinary Differential Equations I*, section II.10) and
the same step-size control (safety 0.9, factors 0.2 to 10, exponent -1/8). It returns
only the end state, without the dense output, events and argument checks of
``solve_ivp``, and without importing ``scipy.integrate``, whose package imports
``scipy.special`` and most of SciPy (0.4 to 0.9 s, more than the default plan's
re-integration itself). Its end states agree with ``solve_ivp``'s to round-off
(tests/test_verify_integrator.py).
"""

from __future__ import annotations

import functools
import importlib.util
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_ORDER = 7  # of the error estimator: step exponent -1/(order + 1)
_EXPONENT = -1.0 / (_ORDER + 1)

Rhs = Callable[[float, NDArray[np.float64]], NDArray[np.float64]]


@functools.lru_cache(maxsize=1)
def _tableau() -> ModuleType:
    """SciPy's DOP853 coefficient module, loaded from its file alone (numpy only)."""
    spec = importlib.util.find_spec("scipy")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("SciPy is needed for the DOP853 coefficients")
    path = Path(next(iter(spec.submodule_search_locations))) / "integrate" / "_ivp" / \
        "dop853_coefficients.py"
    file_spec = importlib.util.spec_from_file_location("_monkeybar_dop853_coefficients", path)
    if file_spec is None or file_spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(file_spec)
    file_spec.loader.exec_module(module)
    return module


def _rms(x: NDArray[np.float64]) -> float:
    return float(np.linalg.norm(x) / x.size ** 0.5)


def _first_step(f: Rhs, y0: NDArray[np.float64], f0: NDArray[np.float64], t_end: float,
                rtol: float, atol: float) -> float:
    """The first step [s], from the size of the state and of its first two derivatives."""
    if t_end == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _rms(y0 / scale), _rms(f0 / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, t_end)
    f1 = f(h0, y0 + h0 * f0)
    d2 = _rms((f1 - f0) / scale) / h0
    h1 = (max(1e-6, h0 * 1e-3) if d1 <= 1e-15 and d2 <= 1e-15
          else (0.01 / max(d1, d2)) ** (1.0 / (_ORDER + 1)))
    return min(100 * h0, h1, t_end)


def integrate(f: Rhs, t_end: float, y0: NDArray[np.float64], rtol: float = 1e-10,
              atol: float = 1e-10) -> NDArray[np.float64]:
    """The state at ``t_end`` of ``y' = f(t, y)``, ``y(0) = y0``, integrated forward.

    Args:
        f: The right-hand side.
        t_end: End time, >= 0 [s].
        y0: Initial state.
        rtol: Relative tolerance of each step's error estimate.
        atol: Absolute tolerance.

    Returns:
        The state at ``t_end``; where the step size falls below round-off (a
        singular or non-finite right-hand side), the state reached there, as
        ``solve_ivp`` returns it.
    """
    tab = _tableau()
    n_stages = int(tab.N_STAGES)
    a, b, c = tab.A[:n_stages, :n_stages], tab.B, tab.C[:n_stages]
    e3, e5 = tab.E3, tab.E5
    y = np.asarray(y0, dtype=float).copy()
    k = np.empty((n_stages + 1, y.size))
    t, fy = 0.0, np.asarray(f(0.0, y), dtype=float)
    h_abs = _first_step(f, y, fy, t_end, rtol, atol)
    while t < t_end:
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        while True:
            if h_abs < min_step:
                return y
            t_new = min(t + h_abs, t_end)
            h = t_new - t
            h_abs = abs(h)
            k[0] = fy
            for s in range(1, n_stages):
                k[s] = f(t + c[s] * h, y + (k[:s].T @ a[s, :s]) * h)
            y_new = y + h * (k[:-1].T @ b)
            f_new = np.asarray(f(t + h, y_new), dtype=float)
            k[-1] = f_new
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            err5 = float(np.linalg.norm((k.T @ e5) / scale) ** 2)
            err3 = float(np.linalg.norm((k.T @ e3) / scale) ** 2)
            error = (0.0 if err5 == 0 and err3 == 0
                     else abs(h) * err5 / np.sqrt((err5 + 0.01 * err3) * y.size))
            if error < 1:
                factor = _MAX_FACTOR if error == 0 else min(_MAX_FACTOR,
                                                           _SAFETY * error ** _EXPONENT)
                h_abs *= min(1.0, factor) if rejected else factor
                break
            h_abs *= max(_MIN_FACTOR, _SAFETY * error ** _EXPONENT)
            rejected = True
        t, y, fy = t_new, y_new, f_new
    return y
