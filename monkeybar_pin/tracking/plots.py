"""Plots of tracked traverses (matplotlib, Agg backend, headless).

:func:`plot_tracking` draws, for each controller, the free hand's distance to
its target bar and the applied torque over a simulated run, and (given a
:class:`~monkeybar_pin.tracking.perturb.RobustnessReport`) the Monte-Carlo catch and miss
distances per catch. It returns the figure and, given ``path``, writes a PNG.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from monkeybar_pin.tracking.results import SimResult  # noqa: E402

if TYPE_CHECKING:
    from monkeybar_pin.tracking.perturb import RobustnessReport
    from monkeybar_pin.tracking.robustness import RobustnessScores

_COLORS = {"tvlqr": "tab:blue", "open_loop": "tab:orange", "mpc": "tab:green"}


def plot_tracking(runs: Mapping[str, SimResult], report: RobustnessReport | None = None,
                  path: str | os.PathLike[str] | None = None,
                  capture_radius: float = 0.02) -> Figure:
    """Hand-to-bar distance [m] and torque [N m] vs time [s] per run; MC distances.

    Args:
        runs: Simulated runs by controller name (e.g. ``{"tvlqr": ..., "open_loop": ...}``).
        report: Optional Monte-Carlo report: adds a panel of the per-catch distances
            (at the catch, or closest approach on a miss) of every trial.
        path: Write the figure here as PNG.
        capture_radius: Drawn as a horizontal line on the distance panels [m].

    Returns:
        The figure; ``axes[0]`` holds one distance line per run and phase.
    """
    n = 3 if report is not None else 2
    fig, axes = plt.subplots(n, 1, figsize=(9, 3.0 * n))
    for name, run in runs.items():
        color = _COLORS.get(name, None)
        for k, (ph, t0) in enumerate(zip(run.phases, run.start_times, strict=True)):
            label = name if k == 0 else None
            axes[0].semilogy(t0 + ph.time, np.maximum(ph.distance, 1e-6), color=color,
                             label=label)
            axes[1].plot(t0 + ph.time, ph.u[:, 0], color=color, label=label)
            marker = "o" if ph.caught else "x"
            axes[0].plot(t0 + ph.end_time, max(ph.distance[-1], 1e-6), marker, color=color)
    axes[0].axhline(capture_radius, color="0.4", ls="--", lw=1, label="capture radius")
    axes[0].set_ylabel("hand to target bar [m]")
    axes[0].legend(loc="upper right")
    axes[1].set_ylabel("torque [N m]")
    axes[1].set_xlabel("time [s]")
    axes[1].legend(loc="upper right")
    if report is not None:
        ax = axes[2]
        width = 0.35
        for j, (name, m) in enumerate(report.modes.items()):
            for c in range(m.distance.shape[1]):
                d = m.distance[:, c]
                d = d[np.isfinite(d)]
                x = c + 1 + (j - 0.5) * width + np.linspace(-0.1, 0.1, len(d))
                ax.semilogy(x, np.maximum(d, 1e-6), ".", color=_COLORS.get(name),
                            label=name if c == 0 else None)
        ax.axhline(capture_radius, color="0.4", ls="--", lw=1)
        ax.set_xlabel("catch")
        ax.set_ylabel("catch / miss distance [m]")
        ax.set_title(f"{report.trials} perturbed trials")
        ax.legend(loc="upper right")
    return _save(fig, path)


def plot_robustness(scores: RobustnessScores,
                    path: str | os.PathLike[str] | None = None) -> Figure:
    """Bar plot of the robustness score of each controller per sweep and overall.

    Returns:
        The figure; its one axis holds one bar group per sweep (and ``overall``).
    """
    names = [*scores.options.sweeps, "overall"]
    fig, ax = plt.subplots(figsize=(9, 3.5))
    width = 0.8 / max(len(scores.results), 1)
    for j, (ctl, res) in enumerate(scores.results.items()):
        vals = [res[n].score for n in scores.options.sweeps] + [scores.overall(ctl)]
        ax.bar(np.arange(len(names)) + (j - (len(scores.results) - 1) / 2) * width, vals,
               width, label=ctl, color=_COLORS.get(ctl))
    ax.set_xticks(np.arange(len(names)), names, rotation=20)
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("fraction of levels passed")
    ax.legend(loc="upper right")
    return _save(fig, path)


def _save(fig: Figure, path: str | os.PathLike[str] | None) -> Figure:
    """Lay out ``fig`` and, given ``path``, write it as PNG."""
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
    return fig
