"""Every interval of a phase re-integrated from its knot, on numeric Pinocchio, at once.

The check behind :func:`~monkeybar_pin.ocp.result.verify.verify_phase`, the path samples
of :mod:`~monkeybar_pin.ocp.result.path_check` and the flights of
:mod:`~monkeybar_pin.ocp.result.flight_verify`: interval ``k`` starts from knot ``k``,
is driven by the scheme's own torque interpolant and by ``pinocchio.aba`` (not the
symbolic functions the NLP used), and its end is compared with knot ``k + 1``.

The intervals are independent, so they are integrated as one system in the normalised
time ``r = s / h_k`` in [0, 1] (interval ``k``'s state changes by ``h_k f`` per unit of
``r``) by the adaptive Dormand-Prince 5(4) pair of :mod:`~monkeybar_pin.ocp.result.ode`:
one integrator run per phase, not one per interval. Its error control holds every
component to the tolerances (the largest, not a mean), so each interval keeps the bound
it would have alone. Should that run fail (an interval whose motion leaves the finite
numbers), or a knot not be finite, each interval is integrated alone, so one bad
interval does not take the others' results with it; an interval that cannot be
integrated ends at infinity, and its phase is never verified.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from monkeybar_pin.ocp.result.ode import IntegrationFailed, Solution, dopri5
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
    n_int, nx = len(h), x.shape[1]
    if n_int == 0:
        return Reintegration(np.zeros((0, nx)), (lambda k, s: np.zeros((len(s), nx)))
                             if dense else None)
    sols: list[Solution | None]
    try:
        sols = [_run(model, actuation, sch, x, tau, h, tau_mid, rtol, atol)] * n_int
        rows = [slice(k * nx, (k + 1) * nx) for k in range(n_int)]
    except IntegrationFailed:  # one interval at a time: a bad one spoils only itself
        sols, rows = [], [slice(0, nx)] * n_int
        for k in range(n_int):
            um = None if tau_mid is None else tau_mid[k:k + 1]
            try:
                sols.append(_run(model, actuation, sch, x[k:k + 2], tau[k:k + 2], h[k:k + 1],
                                 um, rtol, atol))
            except IntegrationFailed:
                sols.append(None)
    ends = np.array([np.full(nx, np.inf) if sol is None else sol.y[-1, row]
                     for sol, row in zip(sols, rows, strict=True)])
    if not dense:
        return Reintegration(ends)

    def state(k: int, s: Array) -> Array:
        sol, r = sols[k], np.asarray(s, dtype=float) / h[k]
        return np.full((np.size(r), nx), np.inf) if sol is None else sol(r)[:, rows[k]]

    return Reintegration(ends, state)


def _run(model: pin.Model, actuation: Array, sch: Scheme, x: Array, tau: Array, h: Array,
         tau_mid: Array | None, rtol: float, atol: float) -> Solution:
    """The intervals of ``h`` as one system in normalised time (see the module docstring).

    Raises:
        IntegrationFailed: A knot is not finite, or the motion leaves the finite numbers.
    """
    n_int, nx, nq = len(h), x.shape[1], model.nq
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

    return dopri5(fun, x[:-1].ravel(), rtol, atol)
