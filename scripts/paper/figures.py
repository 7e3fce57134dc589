"""Figures of the paper's studies: joint-angle overlays, cost convergence, bisection, strobes.

Headless: matplotlib is imported inside each function, and every figure is written to
a PNG file, never shown.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from monkeybar_pin.robot.model import nominal_robot

from .cases import SCHEMES, Config
from .metrics import summarize_costs
from .studies import CaseResult


def overlay(cases: Sequence[CaseResult], path: Path, title: str) -> None:
    """theta1, theta2 and the torque of several plans; catches dotted in each plan's colour."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True)
    ylabels = ("theta1 (gripping arm) [rad]", "theta2 (shoulder) [rad]", "shoulder torque [N m]")
    for i, case in enumerate(c for c in cases if c.ok):
        traj, color = case.trajectory, f"C{i}"
        for p in range(traj.n_phases):
            s = traj.phase_slice(p)
            for ax, y in zip(axes, (traj.q[s, 0], traj.q[s, 1], traj.tau[s, 0]), strict=True):
                ax.plot(traj.time[s], y, color=color, lw=1.4, label=case.label if p == 0 else None)
            if p > 0:
                for ax in axes:
                    ax.axvline(traj.time[s.start], color=color, ls=":", lw=0.9, alpha=0.7)
    limit = nominal_robot().torque_limits[0]
    for sign in (1, -1):
        axes[2].axhline(sign * limit, color="0.3", ls="--", lw=1,
                        label=f"limit +-{limit:g} N m" if sign > 0 else None)
    axes[0].plot([], [], color="0.4", ls=":", label="catch (phase boundary)")
    for ax, lab in zip(axes, ylabels, strict=True):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8, ncol=2)
    axes[2].legend(loc="upper left", fontsize=8)
    axes[0].set_title(title + "\n(angles phase-local: each phase rooted at its gripping hand)",
                      fontsize=10)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def cost_figure(summary: Sequence[dict[str, Any]], path: Path) -> None:
    """Convergence and best-basin rates per cost, one bar per scheme."""
    import matplotlib.pyplot as plt

    costs = list(dict.fromkeys(r["cost"] for r in summary))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    width = 0.38
    for j, scheme in enumerate(SCHEMES):
        rows = {r["cost"]: r for r in summary if r["scheme"] == scheme}
        x = np.arange(len(costs)) + (j - 0.5) * width
        conv = [100 * rows[c]["rate"] for c in costs]
        best = [100 * rows[c]["best_rate"] for c in costs]
        ax.bar(x, conv, width, color=f"C{j}", alpha=0.45, label=f"{scheme}: converged")
        ax.bar(x, best, width, color=f"C{j}", label=f"{scheme}: best objective (within 1 %)")
    ax.set_xticks(np.arange(len(costs)), costs, rotation=12)
    ax.set(ylabel="share of seeded noise guesses [%]", ylim=(0, 105),
           title="Cost study: convergence from zeros + noise (all single-phase cases)")
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def bisection_figure(probes: Sequence[CaseResult], reach: float, path: Path) -> None:
    """Peak torque of every probe against its spacing; failures on the axis."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    ok = [(c.extra["spacing"], c.metrics["peak_torque"]) for c in probes if c.ok]
    bad = [c.extra["spacing"] for c in probes if not c.ok]
    if ok:
        ax.plot(*zip(*sorted(ok), strict=True), "o-", label="converged: peak |torque|")
    if bad:
        ax.plot(bad, np.zeros(len(bad)), "rx", ms=9, label="failed (all guesses)")
    limit = nominal_robot().torque_limits[0]
    ax.axhline(limit, color="0.3", ls="--", label=f"torque limit {limit:g} N m")
    ax.axvline(reach, color="C3", ls=":", label=f"reach {reach:g} m")
    ax.set(xlabel="bar spacing [m]", ylabel="peak |shoulder torque| [N m]",
           title="Spacing bisection, 3 bars (swing-up + one swing), nominal robot")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def strobe(case: CaseResult, path: Path) -> None:
    """Stroboscopic side view of a converged plan."""
    if case.ok:
        import matplotlib.pyplot as plt

        from monkeybar_pin.viz.plots import plot_strobe

        fig = plot_strobe(case.trajectory, path)
        fig.axes[0].set_title(f"{case.label}: stroboscopic view (every 2 knots)")
        fig.savefig(path, dpi=100)
        plt.close(fig)


def write_figures(res: dict[str, Any], cfg: Config, figs: Path) -> None:
    """Every figure of ``results.md`` from the study results, into ``figs``."""
    overlay(res["mass"], figs / "fig8_mass_ratio.png",
            f"Mass ratio (shoulder:hand), {cfg.n_bars} bars at 1.5 m")
    overlay(res["spacing"], figs / "fig9_spacing.png", f"Bar spacing, {cfg.n_bars} bars")
    cost_figure(summarize_costs(res["cost"], ("cost", "scheme")),
                figs / "cost_convergence.png")
    overlay(res["asym"], figs / "fig_asymmetric.png", "Nominal vs asymmetric robot")
    mid = [c for c in res["catch"] if c.extra["spacing"] == 1.5] or res["catch"][:2]
    overlay(mid, figs / "fig_catch.png", "Rest vs impact catches")
    bisection_figure(res["bisection"][0], res["bisection"][3], figs / "fig_bisection.png")
    for c in res["stairs"]:
        if c.label != "flat":
            strobe(c, figs / f"strobe_{c.key}.png")
    strobe(res["asym"][1], figs / "strobe_asym_edit.png")
