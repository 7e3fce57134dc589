"""Every interval of a phase re-integrated from its knot, on numeric Pinocchio, at once.

The check behind :func:`~monkeybar_pin.ocp.result.verify.verify_phase`, the path samples
of :mod:`~monkeybar_pin.ocp.result.path_check` and the flights of
:mod:`~monkeybar_pin.ocp.result.flight_verify`: interval ``k`` starts from knot ``k``,
is driven by the scheme's own torque interpolant and by ``pinocchio.aba`` (not the
symbolic functions the NLP used), and its end is compared with knot ``k + 1``.

The intervals are independent, so they are integrated as one system in the normalised
time ``r = s / h_k`` in [0, 1] (interval ``k``'s state changes by ``h_k f`` per unit of
``r``) by SciPy's DOP853: one integrator run per phase, not one per interval. SciPy
controls the root mean square of the scaled local error over all components; with
both tolerances divided by ``sqrt(K)`` for ``K`` intervals, each interval's own root
mean square is held to the requested tolerances, as when it was integrated alone.
Should that run fail (an interval whose motion diverges), or a knot not be finite, each
interval is integrated alone, so one bad interval does not take the others' results with
it; an interval that starts from a knot that is not finite ends at infinity.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from monkeybar_pin.ocp.transcription.schemes import Scheme

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Reintegration:
    """A phase's intervals re-integrated from their knots.

    Attributes:
        ends: Each interval's state at its end, (N - 1) x (nq + nv).
        state: ``state(k, s)``, interval ``k``'s states at times ``s`` [s] from its
            start (``None`` unless dense output was asked for), len(s) x (nq + nv).
    """

    ends: Array
    state: Callable[[int, Array], Array] | None = None

    def errors(self, x: Array) -> list[float]:
        """Per interval, the max-norm difference of its end from the next knot of ``x``."""
        return [float(e) for e in np.max(np.abs(self.ends - x[1:]), axis=1)]


def reintegrate(model: pin.Model, actuation: Array, sch: Scheme, x: Array, tau: Array, h: Array,
                tau_mid: Array | None, rtol: float = 1e-10, atol: float = 1e-10,
                dense: bool = False) -> Reintegration:
    """Integrate every interval of a phase from its knot.

    Args:
        model: The numeric Pinocchio model (``nq == nv``).
        actuation: Joint torques per actuator torque, nv x nu.
        sch: The collocation scheme (its torque interpolant drives each interval).
        x: Knot states ``[q, v]``, N x (nq + nv) [rad, rad/s].
        tau: Knot torques, N x nu [N m].
        h: Interval durations, N - 1 [s].
        tau_mid: Midpoint torques, (N - 1) x nu [N m], or ``None``.
        rtol: Relative tolerance per interval.
        atol: Absolute tolerance per interval.
        dense: Keep a continuous solution (:attr:`Reintegration.state`).

    Returns:
        The intervals' end states (and states between knots with ``dense``).
    """
    from scipy.integrate import solve_ivp  # 0.4 s to import: loaded on first use

    n_int, nx = len(h), x.shape[1]
    if n_int == 0:
        return Reintegration(np.zeros((0, nx)), (lambda k, s: np.zeros((len(s), nx)))
                             if dense else None)
    nq = model.nq
    data = model.createData()
    hk = h[:, None]
    u0, u1 = tau[:-1], tau[1:]

    def fun(r: float, y: Array) -> Array:
        states = y.reshape(n_int, nx)
        joint = sch.torque(r * hk, hk, u0, u1, tau_mid) @ actuation.T
        out = np.empty_like(states)
        out[:, :nq] = states[:, nq:]
        for k in range(n_int):
            out[k, nq:] = pin.aba(model, data, states[k, :nq], states[k, nq:], joint[k])
        return (out * hk).ravel()

    if not np.isfinite(x[:-1]).all():  # an interval without a start has no end either
        return _one_by_one(model, actuation, sch, x, tau, h, tau_mid, rtol, atol, dense)
    scale = math.sqrt(n_int)
    sol = solve_ivp(fun, (0.0, 1.0), x[:-1].ravel(), method="DOP853", rtol=rtol / scale,
                    atol=atol / scale, dense_output=dense)
    if sol.status != 0:
        return _one_by_one(model, actuation, sch, x, tau, h, tau_mid, rtol, atol, dense)
    ends = sol.y[:, -1].reshape(n_int, nx)
    if not dense:
        return Reintegration(ends)

    def state(k: int, s: Array) -> Array:
        rows = slice(k * nx, (k + 1) * nx)
        return np.asarray(sol.sol(np.asarray(s, dtype=float) / h[k])[rows].T)

    return Reintegration(ends, state)


def _one_by_one(model: pin.Model, actuation: Array, sch: Scheme, x: Array, tau: Array, h: Array,
                tau_mid: Array | None, rtol: float, atol: float, dense: bool) -> Reintegration:
    """:func:`reintegrate` one interval at a time (when the joint run failed)."""
    from scipy.integrate import solve_ivp

    nq, nx = model.nq, x.shape[1]
    data = model.createData()
    ends, sols = [], []
    for k in range(len(h)):
        umk = None if tau_mid is None else tau_mid[k]

        def fun(s: float, y: Array, k: int = k, umk: Array | None = umk) -> Array:
            joint = actuation @ np.asarray(sch.torque(s, h[k], tau[k], tau[k + 1], umk))
            return np.concatenate([y[nq:], pin.aba(model, data, y[:nq], y[nq:], joint)])

        if not np.isfinite(x[k]).all():
            ends.append(np.full(nx, np.inf))
            sols.append(lambda s: np.full((nx, np.size(s)), np.inf))
            continue
        sol = solve_ivp(fun, (0.0, h[k]), x[k], method="DOP853", rtol=rtol, atol=atol,
                        dense_output=dense)
        ends.append(sol.y[:, -1])
        sols.append(sol.sol)
    if not dense:
        return Reintegration(np.array(ends))

    def state(k: int, s: Array) -> Array:
        return np.asarray(sols[k](np.asarray(s, dtype=float)).T)

    return Reintegration(np.array(ends), state)
