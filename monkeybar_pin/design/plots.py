"""Sweep plots: a heat map of a metric over two design parameters, and a success map.

Where several cases share a point of the two parameters (other parameters, layouts
or catches swept too), the heat map shows the best (lowest) metric among the
successful ones and the success map the fraction of successful cases. A grid is
drawn as cells; scattered (random) samples as coloured points.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from monkeybar_pin.errors import InvalidParameter

SUCCESS = ("ok",)
"""Row statuses counted as a success."""


def _points(rows: Sequence[dict[str, Any]], x: str, y: str, metric: str,
            ) -> dict[tuple[float, float], tuple[float, float]]:
    """(x, y) -> (best metric of the successful cases or nan, success fraction)."""
    for name in (x, y, metric):
        if rows and name not in rows[0]:
            raise InvalidParameter(f"the results have no column {name!r}; columns: "
                                   f"{sorted(rows[0])}")
    groups: dict[tuple[float, float], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((float(r[x]), float(r[y])), []).append(r)
    out = {}
    for key, group in groups.items():
        good = [float(r[metric]) for r in group if r["status"] in SUCCESS
                and r[metric] is not None and math.isfinite(float(r[metric]))]
        out[key] = (min(good) if good else math.nan, len(good) / len(group))
    return out


def _draw(points: dict[tuple[float, float], tuple[float, float]], which: int, x: str, y: str,
          label: str, path: Path, cmap: str, vmin: float | None = None,
          vmax: float | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs = sorted({k[0] for k in points})
    ys = sorted({k[1] for k in points})
    fig, ax = plt.subplots(figsize=(6.0, 4.6))
    if len(points) == len(xs) * len(ys) and len(xs) > 1 and len(ys) > 1:
        grid = np.array([[points[(a, b)][which] for a in xs] for b in ys])
        mesh: Any = ax.pcolormesh(xs, ys, np.ma.masked_invalid(grid), shading="nearest", cmap=cmap,
                             vmin=vmin, vmax=vmax)
    else:
        keys = list(points)
        mesh = ax.scatter([k[0] for k in keys], [k[1] for k in keys],
                          c=[points[k][which] for k in keys], cmap=cmap, vmin=vmin, vmax=vmax,
                          s=40, edgecolors="k", linewidths=0.3)
    fig.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def heat_map(rows: Sequence[dict[str, Any]], x: str, y: str, metric: str,
             path: str | os.PathLike[str]) -> Path:
    """Heat map of ``metric`` (e.g. ``"effort"``) over the parameters ``x`` and ``y`` (PNG).

    Raises:
        InvalidParameter: A column is missing.
    """
    return _draw(_points(rows, x, y, metric), 0, x, y, metric, Path(path), "viridis")


def success_map(rows: Sequence[dict[str, Any]], x: str, y: str,
                path: str | os.PathLike[str]) -> Path:
    """Fraction of successful (verified) cases over ``x`` and ``y`` (PNG).

    Raises:
        InvalidParameter: A column is missing.
    """
    return _draw(_points(rows, x, y, "effort"), 1, x, y,
                 "fraction planned and verified", Path(path), "RdYlGn", 0.0, 1.0)
