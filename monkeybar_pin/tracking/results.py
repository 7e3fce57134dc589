"""Results of the hybrid simulator: per-phase outcomes and the traverse summary.

:func:`monkeybar_pin.tracking.simulate.simulate_phase` returns a :class:`PhaseOutcome`;
:func:`monkeybar_pin.tracking.simulate.simulate` gathers them in a :class:`SimResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class PhaseOutcome:
    """What happened in one simulated phase.

    Attributes:
        phase: Phase index.
        caught: Whether the free hand caught the target bar.
        reason: ``"scheduled"``, ``"closest_approach"``, ``"late"`` (catches),
            ``"passed_bar"``, ``"overrun"`` (misses) or ``"no_target"``.
        end_time: Phase time of the catch or of the end of the run [s].
        scheduled_time: The plan's catch time T of this phase [s].
        hand_error: Hand-to-bar distance at the catch [m] (NaN on a miss).
        scheduled_error: Hand-to-bar distance at T [m] (at the catch if it came earlier).
        miss_distance: Smallest hand-to-bar distance over the phase [m].
        peak_torque: Largest ``|u|`` applied (after saturation) [N m].
        time: Phase times of the integrator steps [s].
        x: States at those times (n, nx).
        u: Applied torques at those times (n, nu) [N m].
        distance: Hand-to-bar distance at those times [m].
    """

    phase: int
    caught: bool
    reason: str
    end_time: float
    scheduled_time: float
    hand_error: float
    scheduled_error: float
    miss_distance: float
    peak_torque: float
    time: NDArray[np.float64] = field(repr=False)
    x: NDArray[np.float64] = field(repr=False)
    u: NDArray[np.float64] = field(repr=False)
    distance: NDArray[np.float64] = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """Summary numbers (no time series), JSON-serialisable."""
        return {k: getattr(self, k) for k in ("phase", "caught", "reason", "end_time",
                                              "scheduled_time", "hand_error",
                                              "scheduled_error", "miss_distance",
                                              "peak_torque")}


@dataclass(frozen=True, eq=False)
class SimResult:
    """A simulated traverse.

    Attributes:
        phases: One :class:`PhaseOutcome` per phase that was run (the run stops at a miss).
        n_planned: Number of phases in the plan.
        start_times: Global start time of each phase run [s] (after its missed attempts).
        missed: Missed attempts that were retried by a recovery swing.
    """

    phases: tuple[PhaseOutcome, ...]
    n_planned: int
    start_times: tuple[float, ...]
    missed: tuple[PhaseOutcome, ...] = ()

    @property
    def recovered(self) -> int:
        """Number of phases whose missed catch a recovery swing turned into a catch."""
        return len({m.phase for m in self.missed} & {ph.phase for ph in self.phases
                                                     if ph.caught})

    @property
    def caught(self) -> tuple[bool, ...]:
        """Per planned catch: whether it succeeded (False when never attempted)."""
        done = [ph.caught for ph in self.phases]
        return tuple(done + [False] * (self.n_planned - len(done)))

    @property
    def success(self) -> bool:
        """Whether every bar was caught."""
        return all(self.caught)

    @property
    def peak_torque(self) -> float:
        """Largest applied ``|u|`` over the run [N m]."""
        return max(ph.peak_torque for ph in self.phases)

    def summary(self) -> str:
        """One line: catches made and the hand error at each catch [mm]."""
        errors = " ".join(f"{1e3 * ph.hand_error:.3f}" if ph.caught else "miss"
                          for ph in self.phases)
        return (f"{sum(self.caught)}/{self.n_planned} catches, "
                f"hand error at each catch [mm]: {errors}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary."""
        return {"success": self.success, "caught": list(self.caught),
                "peak_torque": self.peak_torque, "start_times": list(self.start_times),
                "recovered": self.recovered, "missed": [m.to_dict() for m in self.missed],
                "phases": [ph.to_dict() for ph in self.phases]}
