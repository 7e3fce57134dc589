"""Sampled control of one simulated phase: zero-order hold, sensor delay, torque lag.

With ``SimOptions.control_dt > 0`` the simulator evaluates the controller only at
the sample instants ``s_k = k control_dt`` of the phase, in time order, and holds
its torque until the next sample (zero-order hold). At ``s_k`` the controller sees
the state of ``s_k - delay`` (the sensor delay; the phase's start state before the
phase began) plus the measurement noise of ``s_k``. The commanded torque is
saturated at the limits and then passed through a discrete first-order response,
``u_k = u_{k-1} + alpha (u_cmd - u_{k-1})`` with ``alpha = 1 - exp(-control_dt / lag)``
(``alpha = 1`` without lag; the first sample of a phase is applied as commanded).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.tracking.noise import NoiseDraws

Control = Callable[[float, NDArray[np.float64]], NDArray[np.float64]]


class SampledLoop:
    """The zero-order-hold loop of one phase: samples, held torques, state history.

    Args:
        control: ``u = control(s, x_measured)`` [N m], called once per sample.
        limits: Torque limits [N m] (the command is clipped to them).
        period: Sample period ``control_dt`` [s] (> 0).
        delay: Sensor delay [s].
        lag: Time constant of the torque response [s] (0: none).
        draws: The phase's noise (measurement noise is added at each sample).
    """

    def __init__(self, control: Control, limits: NDArray[np.float64], period: float,
                 delay: float, lag: float, draws: NoiseDraws) -> None:
        self.control, self.limits, self.period, self.delay = control, limits, period, delay
        self.alpha = 1.0 - float(np.exp(-period / lag)) if lag > 0.0 else 1.0
        self.draws = draws
        self.times: list[float] = []
        self.torques: list[NDArray[np.float64]] = []
        self.starts: list[float] = []
        self.segments: list[Any] = []
        self.x0 = np.zeros(0)
        self.next = 0.0

    def grid(self, end: float) -> NDArray[np.float64]:
        """The sample instants in ``[0, end)`` [s]."""
        return np.arange(int(np.ceil(end / self.period)), dtype=float) * self.period

    @property
    def needs_history(self) -> bool:
        """Whether the measurement needs the past states (a delay is set)."""
        return self.delay > 0.0

    def start(self, x0: NDArray[np.float64]) -> None:
        """Begin the phase at ``x0`` (the state assumed before ``s = 0``)."""
        self.x0 = np.asarray(x0, dtype=float).copy()

    def record(self, a: float, dense: Any) -> None:
        """Keep the dense output of the segment starting at ``a`` [s] (for the delay)."""
        if self.needs_history:
            self.starts.append(a)
            self.segments.append(dense)

    def state_at(self, t: float, x_now: NDArray[np.float64]) -> NDArray[np.float64]:
        """The true state at phase time ``t`` [s] from the history (``x_now`` if current)."""
        if t <= 0.0:
            return self.x0.copy()
        i = bisect.bisect_right(self.starts, t) - 1
        if i < 0 or not self.segments:
            return self.x0.copy()
        if t >= float(self.segments[i].t_max):
            return np.asarray(x_now, dtype=float)
        return np.asarray(self.segments[i](t), dtype=float)

    def sample(self, s: float, x: NDArray[np.float64]) -> None:
        """At a segment start ``s`` [s] with state ``x``: take a sample if one is due."""
        if s < self.next - 1e-9:
            return
        xm = self.state_at(s - self.delay, x) if self.needs_history else np.asarray(x)
        if self.draws.sense is not None:
            xm = xm + self.draws.sense[self.draws.row(s)]
        u = np.clip(np.asarray(self.control(s, xm), dtype=float), -self.limits, self.limits)
        if self.torques:
            u = self.torques[-1] + self.alpha * (u - self.torques[-1])
        self.times.append(s)
        self.torques.append(u)
        self.next = (round(s / self.period) + 1) * self.period

    def held(self, s: float) -> NDArray[np.float64]:
        """The torque [N m] held at phase time ``s`` [s]."""
        i = max(bisect.bisect_right(self.times, s + 1e-12) - 1, 0)
        return self.torques[i]
