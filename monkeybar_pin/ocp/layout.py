"""Bar layouts: where the bars are, in the plane of motion."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._fields import check_types, shown
from monkeybar_pin.errors import InvalidParameter

PAPER_MIXED_SPACINGS = (1.3, 1.5, 1.1, 1.9, 1.4)


@dataclass(frozen=True)
class BarLayout:
    """A sequence of bars, traversed in order.

    Attributes:
        bars: Bar positions in plane coordinates, ``((x0, z0), (x1, z1), ...)`` [m];
            bar 0 is the one the robot starts on.
    """

    bars: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        check_types(self)
        try:
            arr = np.asarray(self.bars, dtype=float)
        except (TypeError, ValueError):
            arr = np.zeros(0)
        if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 2 or not np.all(np.isfinite(arr)):
            raise InvalidParameter("a bar layout needs at least two finite (x, z) positions "
                                   f"[m], got {shown(self.bars)}")
        if np.any(np.linalg.norm(np.diff(arr, axis=0), axis=1) < 1e-9):
            raise InvalidParameter("two consecutive bars are at the same position")
        object.__setattr__(self, "bars", tuple((float(x), float(z)) for x, z in arr))

    @classmethod
    def from_spacings(cls, spacings: Sequence[float],
                      heights: Sequence[float] | None = None) -> BarLayout:
        """Bars at cumulative horizontal ``spacings`` [m], optional ``heights`` [m].

        Args:
            spacings: Horizontal distance from each bar to the next (B - 1 values).
            heights: Height of each bar (B values); default all 0.
        """
        spacings = [float(s) for s in spacings]
        if any(s <= 0 for s in spacings):
            raise InvalidParameter(f"bar spacings must be > 0 [m], got {spacings}")
        x = np.concatenate([[0.0], np.cumsum(spacings)])
        z = np.zeros_like(x) if heights is None else np.asarray(heights, dtype=float)
        if z.shape != x.shape:
            raise InvalidParameter(
                f"{len(x)} bars need {len(x)} heights, got {len(z)}")
        return cls(tuple(zip(x, z, strict=True)))

    @classmethod
    def equal(cls, spacing: float, n_bars: int,
              heights: Sequence[float] | None = None) -> BarLayout:
        """``n_bars`` bars ``spacing`` [m] apart."""
        if not isinstance(n_bars, int) or n_bars < 2:
            raise InvalidParameter(f"n_bars must be an integer >= 2, got {n_bars!r}")
        return cls.from_spacings([spacing] * (n_bars - 1), heights)

    @property
    def array(self) -> NDArray[np.float64]:
        """Bars as a (B, 2) array [m]."""
        return np.asarray(self.bars, dtype=float)

    def __len__(self) -> int:
        return len(self.bars)
