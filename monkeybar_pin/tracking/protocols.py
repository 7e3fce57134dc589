"""What the simulator asks of the objects it is given: controllers and recovery.

:class:`Controller` gives the torques of a planned phase; :class:`Recoverer`
re-plans a missed swing; a controller that is also :class:`UncertaintyAware` is told
the covariance of the state estimate it is given (by
:class:`~monkeybar_pin.tracking.estimation.Filtered`). All are structural
(``typing.Protocol``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

Control = Callable[[float, NDArray[np.float64]], NDArray[np.float64]]


class Controller(Protocol):
    """What the simulator needs from a controller (e.g. ``tvlqr.TVLQRController``)."""

    @property
    def n_phases(self) -> int:  # noqa: D102
        ...

    def control(self, p: int, s: float, x: ArrayLike) -> NDArray[np.float64]:  # noqa: D102
        ...

    def start_state(self, p: int = 0) -> NDArray[np.float64]:  # noqa: D102
        ...


class Recoverer(Protocol):
    """Re-plans a missed swing (e.g. ``tracking.recovery.Recovery``)."""

    attempts: int

    def retry(self, p: int, grip: str, x: NDArray[np.float64], target: NDArray[np.float64],
              attempt: int = 0) -> tuple[Control, float, NDArray[np.float64]] | None:
        """A new swing of phase ``p`` from ``x`` to ``target`` (relative to the grip bar).

        ``attempt`` counts the recovery swings of this miss before this one.

        Returns ``(control, duration [s], knot times [s])``, or None to give up.
        """


@runtime_checkable
class UncertaintyAware(Protocol):
    """A controller that uses the covariance of the state estimate it acts on."""

    def observe_covariance(self, covariance: NDArray[np.float64]) -> None:
        """Take the covariance of the next estimate ``[q, v]`` [rad^2, (rad/s)^2]."""
