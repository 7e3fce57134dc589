"""Sweep plots: a heat map of a metric over two design parameters, and a success map.

Where several cases share a point of the two parameters (other parameters, layouts
or catches swept too), the heat map shows the best (lowest) metric among the
successful ones and the success map the fraction of successful cases. A grid is
drawn as one cell per grid value, ticked at the values themselves (an uneven grid
keeps equal cells); scattered (random) samples as coloured points. Axes and colour
bars carry units (:func:`axis_label`), and the title names the metric and how cells
with several cases are reduced.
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

_PARAM_UNITS = {"mass": "kg", "length": "m", "inertia": "kg m^2"}
_METRIC_UNITS = {"effort": "N^2 m^2 s", "duration": "s", "peak_torque": "N m",
                 "verified_error": "rad, rad/s", "wall_time": "s", "iterations": "",
                 "peak_memory": "MB"}


def axis_label(name: str) -> str:
    """``name`` with its unit: ``arm1.mass [kg]``, ``effort [N^2 m^2 s]``, ``layout (index)``."""
    if name == "layout":
        return "layout (index into the sweep's layouts)"
    attr = name.rpartition(".")[2]
    unit = _PARAM_UNITS.get(attr) if "." in name else _METRIC_UNITS.get(name)
    return f"{name} [{unit}]" if unit else name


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
          label: str, title: str, path: Path, cmap: str, vmin: float | None = None,
          vmax: float | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs = sorted({k[0] for k in points})
    ys = sorted({k[1] for k in points})
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if len(points) == len(xs) * len(ys):
        grid = np.array([[points[(a, b)][which] for a in xs] for b in ys])
        mesh: Any = ax.pcolormesh(np.arange(len(xs)), np.arange(len(ys)),
                                  np.ma.masked_invalid(grid), shading="nearest", cmap=cmap,
                                  vmin=vmin, vmax=vmax)
        ax.set_xticks(range(len(xs)), [f"{v:.4g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:.4g}" for v in ys])
        for i, b in enumerate(ys):  # the value in each cell
            for j, a in enumerate(xs):
                value = points[(a, b)][which]
                if math.isfinite(value):
                    ax.text(j, i, f"{value:.3g}", ha="center", va="center", fontsize=8,
                            color="w" if mesh.norm(value) < 0.5 else "k")
    else:
        keys = list(points)
        mesh = ax.scatter([k[0] for k in keys], [k[1] for k in keys],
                          c=[points[k][which] for k in keys], cmap=cmap, vmin=vmin, vmax=vmax,
                          s=40, edgecolors="k", linewidths=0.3)
    fig.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(axis_label(y))
    ax.set_title(title)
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
    points = _points(rows, x, y, metric)
    per = len(rows) / max(len(points), 1)
    how = f", best of {per:.3g} cases per point" if per > 1 else ""
    return _draw(points, 0, x, y, axis_label(metric),
                 f"{metric} of the verified plans{how}", Path(path), "viridis")


def success_map(rows: Sequence[dict[str, Any]], x: str, y: str,
                path: str | os.PathLike[str]) -> Path:
    """Fraction of successful (verified) cases over ``x`` and ``y`` (PNG).

    Raises:
        InvalidParameter: A column is missing.
    """
    points = _points(rows, x, y, "effort")
    per = len(rows) / max(len(points), 1)
    return _draw(points, 1, x, y, "fraction planned and verified",
                 f"Planned and verified ({per:.3g} cases per point)", Path(path),
                 "RdYlGn", 0.0, 1.0)
