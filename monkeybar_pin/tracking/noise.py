"""Seeded torque and sensing noise of the simulator, piecewise constant in time.

:class:`Noise` says how much (standard deviations) and how often (``dt``);
:meth:`Noise.draw` draws the whole sequence of one phase up front from its seed, so
a run is reproducible whatever steps the integrator takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from monkeybar_pin._checks import check_fields, check_nonneg, check_positive


@dataclass(frozen=True)
class Noise:
    """Seeded noise, piecewise constant over periods of ``dt``.

    Attributes:
        torque: Standard deviation of the torque noise [N m].
        angle: Standard deviation of the measured joint angles [rad].
        velocity: Standard deviation of the measured joint velocities [rad/s].
        dt: Sample period of the noise (and so of the integration segments) [s].
        seed: Seed of the noise sequence.
    """

    torque: float = 0.0
    angle: float = 0.0
    velocity: float = 0.0
    dt: float = 0.01
    seed: int = 0

    def __post_init__(self) -> None:
        message = "noise standard deviations must be >= 0 and dt > 0 s"
        check_fields(self, ("torque", "angle", "velocity"), check_nonneg, message=message)
        check_fields(self, ("dt",), check_positive, message=message)

    @property
    def active(self) -> bool:
        """Whether any noise is on."""
        return max(self.torque, self.angle, self.velocity) > 0.0

    def draw(self, end: float, nu: int, nq: int) -> NoiseDraws:
        """The noise of one phase lasting ``end`` [s] (``nu`` torques, ``nq`` angles)."""
        return NoiseDraws(self, end, nu, nq)


class NoiseDraws:
    """The seeded noise of one phase, drawn up front: one row per noise period.

    Attributes:
        dt: Noise period [s].
        n: Number of periods drawn (0 when the noise is off).
        torque: ``(n, nu)`` torque noise [N m], or None.
        sense: ``(n, 2 nq)`` measurement noise on ``[q, v]`` [rad, rad/s], or None.
        grid: Start time of each period [s] (the integration restarts there).
    """

    def __init__(self, noise: Noise, end: float, nu: int, nq: int) -> None:
        self.dt = noise.dt
        rng = np.random.default_rng(noise.seed)
        self.n = int(np.ceil(end / noise.dt)) + 1 if noise.active else 0
        self.torque = rng.normal(0.0, noise.torque, (self.n, nu)) if self.n else None
        self.sense = (rng.normal(0.0, 1.0, (self.n, 2 * nq)) * np.r_[[noise.angle] * nq,
                                                                     [noise.velocity] * nq]
                      if self.n else None)
        self.grid = np.arange(self.n) * noise.dt if self.n else np.array([])

    def row(self, s: float) -> int:
        """Index of the noise period holding phase time ``s`` [s]."""
        return min(int(s / self.dt), self.n - 1) if self.n else 0
