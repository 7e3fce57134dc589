"""Bar layouts: where the bars are, in the plane of motion."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._fields import check_types, shown
from monkeybar_pin.errors import InvalidParameter

PAPER_MIXED_SPACINGS = (1.3, 1.5, 1.1, 1.9, 1.4)

MAX_BARS = 1000
"""Largest number of bars of a layout (documented in ``docs/usage.md``).

Checked before anything that grows with the bar count is built. In graph mode the
NLP size limit (``monkeybar_pin.ocp.planning.graph.MAX_NLP_VARIABLES``) already stops near
360 bars at the default knots; in sequential mode each phase is its own small NLP
(0.1 to 1 s), so 1000 bars are a long but finite run, and more is almost surely
a typing error (``--count 10000``) or a layout in the wrong unit.
"""


MAX_COORDINATE = 1e6
"""Largest bar coordinate [m] (a thousand kilometres; far beyond any traverse, and far
below where squared distances lose their precision)."""


def _check_count(n_bars: int, what: str) -> None:
    if n_bars > MAX_BARS:
        raise InvalidParameter(f"{what}: a layout of {n_bars:,} bars is above the limit of "
                               f"{MAX_BARS:,} bars (monkeybar_pin.ocp.planning.layout.MAX_BARS); "
                               "plan the traverse in parts")


def _numbers(what: str, values: object) -> NDArray[np.float64]:
    """``values`` as a 1-D float array: a sequence of real numbers (not booleans, not text)."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)) or any(
            isinstance(v, (bool, np.bool_, str, bytes)) for v in values):
        raise InvalidParameter(f"{what} must be a sequence of numbers [m], got {shown(values)}")
    try:
        return np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{what} must be a sequence of numbers [m], got "
                               f"{shown(values)}") from None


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
        _check_count(len(self.bars), "BarLayout.bars")
        try:
            arr = np.asarray(self.bars, dtype=float)
        except (TypeError, ValueError):
            arr = np.zeros(0)
        if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 2 or not np.all(np.isfinite(arr)):
            raise InvalidParameter("a bar layout needs at least two finite (x, z) positions "
                                   f"[m], got {shown(self.bars)}")
        if np.abs(arr).max() > MAX_COORDINATE:
            raise InvalidParameter(f"a bar is {np.abs(arr).max():.4g} m from bar 0's origin, "
                                   f"beyond {MAX_COORDINATE:g} m: are the bars in metres?")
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

        Raises:
            InvalidParameter: More than :data:`MAX_BARS` bars, a spacing that is not a
                number > 0, or not one height per bar.
        """
        if isinstance(spacings, (str, bytes)) or not hasattr(spacings, "__len__"):
            raise InvalidParameter(f"spacings must be a sequence of numbers [m], got "
                                   f"{shown(spacings)}")
        _check_count(len(spacings) + 1, "spacings")
        if any(isinstance(s, (bool, str, bytes)) for s in spacings):
            raise InvalidParameter(f"bar spacings must be numbers [m], got {shown(spacings)}")
        try:
            values = [float(s) for s in spacings]
        except (TypeError, ValueError):
            raise InvalidParameter(f"bar spacings must be numbers [m], got "
                                   f"{shown(spacings)}") from None
        if not all(math.isfinite(s) for s in values):
            raise InvalidParameter(f"bar spacings must be finite numbers [m], got "
                                   f"{shown(spacings)}")
        spacings = values
        if any(s <= 0 for s in spacings):
            raise InvalidParameter(f"bar spacings must be > 0 [m], got {spacings}")
        x = np.concatenate([[0.0], np.cumsum(spacings)])
        z = np.zeros_like(x) if heights is None else _numbers("heights", heights)
        if z.shape != x.shape:
            raise InvalidParameter(
                f"{len(x)} bars need {len(x)} heights, got {len(z)}")
        return cls(tuple(zip(x, z, strict=True)))

    @classmethod
    def equal(cls, spacing: float, n_bars: int,
              heights: Sequence[float] | None = None) -> BarLayout:
        """``n_bars`` bars ``spacing`` [m] apart.

        Raises:
            InvalidParameter: ``n_bars`` not an integer from 2 to :data:`MAX_BARS`, or
                a bad spacing.
        """
        if isinstance(n_bars, bool) or not isinstance(n_bars, int) or n_bars < 2:
            raise InvalidParameter(f"n_bars must be an integer >= 2, got {n_bars!r}")
        _check_count(n_bars, "n_bars")
        return cls.from_spacings([spacing] * (n_bars - 1), heights)

    @property
    def array(self) -> NDArray[np.float64]:
        """Bars as a (B, 2) array [m]."""
        return np.asarray(self.bars, dtype=float)

    def __len__(self) -> int:
        return len(self.bars)
