"""Reproduce the paper's studies (mass ratio, bar spacing, cost function) and go past them.

Writes ``<out>/results.md`` (tables, claims checked against the measured numbers,
the command and versions), ``<out>/figures/*.png`` and every planned trajectory
as ``<data>/<case>.npz`` (plus ``cost_study.json``, one record per solve), so the
tables can be recomputed from the saved plans. Headless; ``--quick`` runs a
reduced set (fewer bars, ratios, spacings and seeds) in about a minute.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from monkeybar_pin import studies as st
from monkeybar_pin.robot.model import nominal_robot
from monkeybar_pin.ocp.trajectory import package_versions

REPO = Path(__file__).resolve().parents[1]

# --- figures ----------------------------------------------------------------------


def overlay(cases: Sequence[st.CaseResult], path: Path, title: str) -> None:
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
    for j, scheme in enumerate(st.SCHEMES):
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


def bisection_figure(probes: Sequence[st.CaseResult], reach: float, path: Path) -> None:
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


def strobe(case: st.CaseResult, path: Path) -> None:
    """Stroboscopic side view of a converged plan."""
    if case.ok:
        import matplotlib.pyplot as plt

        from monkeybar_pin.viz.plots import plot_strobe

        fig = plot_strobe(case.trajectory, path)
        fig.axes[0].set_title(f"{case.label}: stroboscopic view (every 2 knots)")
        fig.savefig(path, dpi=100)
        plt.close(fig)


# --- tables -----------------------------------------------------------------------

METRIC_COLUMNS = {
    "peak abs theta1 [rad]": ("peak_theta1", "{:.3f}"),
    "peak abs theta2 [rad]": ("peak_theta2", "{:.3f}"),
    "turning-point peak abs theta1 [rad]": ("turn_theta1", "{:.3f}"),
    "mean abs theta1 [rad]": ("mean_theta1", "{:.3f}"),
    "mean abs theta2 [rad]": ("mean_theta2", "{:.3f}"),
    "theta2 travel [rad]": ("theta2_travel", "{:.2f}"),
    "peak abs torque [N m]": ("peak_torque", "{:.2f}"),
    "effort [N^2 m^2 s]": ("effort", "{:.1f}"),
    "duration [s]": ("duration", "{:.3f}"),
    "swing-up straight-arm time [%]": ("swingup_straight", "{:.0%}"),
    "swing-up mean abs theta2 [rad]": ("swingup_mean_theta2", "{:.3f}"),
    "IPOPT time [s]": ("ipopt_time", "{:.3f}"),
    "wall time [s]": ("wall_time", "{:.2f}"),
    "iterations": ("iterations", "{:.0f}"),
    "re-integration error": ("state_error", "{:.1e}"),
}
"""Table header -> (:func:`traverse_metrics` key, format). tests/test_reproduce_paper.py
recomputes each of these from the saved trajectory by its header."""

TRAVERSE = ["peak abs theta1 [rad]", "turning-point peak abs theta1 [rad]",
            "peak abs theta2 [rad]", "mean abs theta1 [rad]",
            "mean abs theta2 [rad]", "theta2 travel [rad]",
            "peak abs torque [N m]", "effort [N^2 m^2 s]", "duration [s]", "IPOPT time [s]",
            "wall time [s]", "iterations", "re-integration error"]


def md_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A markdown table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(str(x) for x in row) + " |" for row in rows]
    return "\n".join(lines)


def case_table(cases: Sequence[st.CaseResult], columns: Sequence[str],
               extra: Sequence[tuple[str, Callable[[st.CaseResult], Any]]] = ()) -> str:
    """Rows: label, extra columns, status, metric columns, trajectory file."""
    headers = ["case", *(h for h, _ in extra), "status", *columns, "file"]
    rows = []
    for c in cases:
        vals = [METRIC_COLUMNS[h][1].format(c.metrics[METRIC_COLUMNS[h][0]]) if c.ok else "-"
                for h in columns]
        rows.append([c.label, *(f(c) for _, f in extra), c.status, *vals,
                     f"{c.key}.npz" if c.ok else "-"])
    return md_table(headers, rows)


def cost_table(summary: Sequence[dict[str, Any]], by: Sequence[str]) -> str:
    """Aggregated cost-study rows."""
    def num(x: Any, fmt: str) -> str:
        return "-" if x is None else fmt.format(x)

    headers = [*by, "seeds", "converged", "rate [%]", "best objective [%]",
               "median iterations", "median solve [ms]", "median build [ms]", "failures"]
    rows = [[*(r[b] for b in by), r["seeds"], r["converged"], f"{100 * r['rate']:.0f}",
             f"{100 * r['best_rate']:.0f}", num(r["median_iterations"], "{:.1f}"),
             num(r["median_solve_ms"], "{:.1f}"), f"{r['median_build_ms']:.1f}", r["failures"]]
            for r in summary]
    return md_table(headers, rows)


# --- claims -----------------------------------------------------------------------


def spearman(x: Sequence[float], y: Sequence[float]) -> float:
    """Spearman rank correlation (no ties expected); nan for fewer than 3 points."""
    if len(x) < 3:
        return float("nan")
    rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
    return float(np.corrcoef(rx, ry)[0, 1])


def monotone(values: Sequence[float], decreasing: bool) -> bool:
    """Strictly monotone in the given direction."""
    d = np.diff(values)
    return bool(np.all(d < 0) if decreasing else np.all(d > 0))


def trend_verdict(xs: Sequence[float], ys: Sequence[float], decreasing: bool) -> str:
    """``holds`` (strictly monotone), ``holds partly`` (rank trend only), ``does not hold``."""
    if len(xs) < 2:
        return "not tested (fewer than two converged cases)"
    order = np.argsort(xs)
    y = [ys[i] for i in order]
    if monotone(y, decreasing):
        return "holds"
    rho = spearman([xs[i] for i in order], y)
    if np.isfinite(rho) and (rho < 0 if decreasing else rho > 0):
        return f"holds partly (not monotone; Spearman rho = {rho:+.2f})"
    return "does not hold" + (f" (Spearman rho = {rho:+.2f})" if np.isfinite(rho) else "")


def listing(pairs: Sequence[tuple[str, float]], fmt: str) -> str:
    """``a: 1.0, b: 2.0``."""
    return ", ".join(f"{k}: {fmt.format(v)}" for k, v in pairs)


def objective(case: st.CaseResult) -> float:
    """Total objective of a plan: the graph NLP's, or the sum over sequential phases."""
    stats = case.trajectory.stats
    try:
        if stats["mode"] == "graph":
            return float(stats["report"]["cost"])
        return float(sum(p["cost"] for p in stats["phases"]))
    except (KeyError, TypeError):
        return float("nan")


def ratio_value(label: str) -> float:
    """Shoulder mass over hand mass of a ratio label."""
    m = st.MASS_RATIOS[label]
    return m["shoulder"] / m["hand1"]


def claims(res: dict[str, Any], period: float) -> list[str]:
    """Paper claims checked against the measured numbers, one markdown bullet each."""
    out = []
    mass = [c for c in res["mass"] if c.ok]
    mass.sort(key=lambda c: ratio_value(c.label))
    xs = [ratio_value(c.label) for c in mass]
    th1 = [c.metrics["peak_theta1"] for c in mass]
    th2 = [c.metrics["peak_theta2"] for c in mass]
    trav = [c.metrics["theta2_travel"] for c in mass]
    m1 = [c.metrics["mean_theta1"] for c in mass]
    m2 = [c.metrics["mean_theta2"] for c in mass]
    tp = [c.metrics["turn_theta1"] for c in mass]
    out.append(f"**Heavier shoulder -> smaller theta1 peaks** (Sec. V, Fig. 8): by peak |theta1| "
               f"{trend_verdict(xs, th1, True)}; by the turning-point peak (swing amplitude) "
               f"{trend_verdict(xs, tp, True)}; by time-mean |theta1| "
               f"{trend_verdict(xs, m1, True)}. Peak |theta1| [rad] by shoulder:hand ratio: "
               f"{listing([(c.label, c.metrics['peak_theta1']) for c in mass], '{:.3f}')}; "
               f"turning-point peak [rad]: {listing([(c.label, c.metrics['turn_theta1']) for c in mass], '{:.3f}')}; "
               f"mean |theta1| [rad]: {listing([(c.label, c.metrics['mean_theta1']) for c in mass], '{:.3f}')}. "
               "(With rest catches the catch poses are fixed by the geometry, so the overall "
               "peak is usually a catch pose, the same for every ratio.)")
    if mass:
        for name, key in (("turning-point peak", "turn_theta1"), ("overall peak", "peak_theta1")):
            vals = {c.label: c.metrics[key] for c in mass}
            lo_v, hi_v = min(vals.values()), max(vals.values())
            lows = [k for k, v in vals.items() if v - lo_v < 5e-4]
            highs = [k for k, v in vals.items() if hi_v - v < 5e-4]
            if "5:1" in vals and "1:2" in vals:
                verdict = ("holds" if lows == ["5:1"] and highs == ["1:2"] else
                           "does not hold: 5:1 only ties for the smallest"
                           if "5:1" in lows and highs == ["1:2"] else "does not hold")
            else:
                verdict = "not tested (5:1 or 1:2 missing)"
            out.append(f"**5:1 has much smaller theta1 peaks than the others, the largest at 1:2** "
                       f"(Sec. V), by the {name}: {verdict} (smallest {lo_v:.3f} rad at "
                       f"{', '.join(lows)}; largest {hi_v:.3f} rad at {', '.join(highs)}).")
    out.append(f"**Heavier shoulder -> theta2 used more** (Sec. V, Fig. 8): by peak |theta2| "
               f"{trend_verdict(xs, th2, False)}; by time-mean |theta2| "
               f"{trend_verdict(xs, m2, False)}; by theta2 travel (total variation) "
               f"{trend_verdict(xs, trav, False)}. Peak |theta2| [rad]: "
               f"{listing([(c.label, c.metrics['peak_theta2']) for c in mass], '{:.3f}')}; "
               f"mean |theta2| [rad]: {listing([(c.label, c.metrics['mean_theta2']) for c in mass], '{:.3f}')}; "
               f"travel [rad]: {listing([(c.label, c.metrics['theta2_travel']) for c in mass], '{:.2f}')}.")
    eq = [c for c in res["spacing"] if c.ok and not c.label.startswith("mixed")]
    ds = [float(c.label.split()[0]) for c in eq]
    frac = [c.metrics["swingup_straight"] for c in eq]
    if eq:
        closest = eq[int(np.argmin(ds))]
        trend = trend_verdict(ds, frac, True)
        if closest.metrics["swingup_straight"] < 0.5:
            verdict = (f"does not hold (at {closest.label} the arms are straight for only "
                       f"{closest.metrics['swingup_straight']:.0%} of the swing-up; trend with "
                       f"spacing: {trend})")
        else:
            verdict = f"holds for the closest bars; trend with spacing: {trend}"
        out.append(f"**Close bars -> swing up into a single-pendulum-like pose** (Sec. V, "
                   f"Fig. 9): {verdict}. Share of swing-up time with |theta2| < "
                   f"{st.STRAIGHT_ARMS} rad: {listing([(c.label, c.metrics['swingup_straight']) for c in eq], '{:.0%}')}; "
                   f"time-mean |theta2| [rad]: {listing([(c.label, c.metrics['swingup_mean_theta2']) for c in eq], '{:.2f}')}.")
        out.append(f"**Farther bars need more torque** (Sec. V): by peak torque "
                   f"{trend_verdict(ds, [c.metrics['peak_torque'] for c in eq], False)}; by effort "
                   f"{trend_verdict(ds, [c.metrics['effort'] for c in eq], False)}. Peak |torque| "
                   f"[N m]: {listing([(c.label, c.metrics['peak_torque']) for c in eq], '{:.2f}')}; "
                   f"effort [N^2 m^2 s]: {listing([(c.label, c.metrics['effort']) for c in eq], '{:.1f}')}.")
    nominal = next((c for c in res["spacing"] if c.ok and c.label == "1.5 m"), None)
    if nominal is not None:
        halves = st.swingup_half_periods(nominal.trajectory)
        if halves:
            med = float(np.median(halves))
            rel = med / (period / 2) - 1
            verdict = "holds" if abs(rel) <= 0.2 else "does not hold"
            out.append(f"**The swing-up follows the natural frequency of the extended pendulum** "
                       f"(Sec. IV): {verdict} within 20 %: the median time between theta1 extremes "
                       f"in the 1.5 m swing-up is {med:.3f} s against a half period of "
                       f"{period / 2:.3f} s for the straight-arm pendulum ({rel:+.0%}), from "
                       f"{len(halves)} interval(s) between extremes: "
                       f"{', '.join(f'{h:.2f}' for h in halves)} s (knot resolution 25-100 ms).")
    summ = st.summarize_costs(res["cost"], ("cost", "scheme"))
    for scheme in st.SCHEMES:
        rows = {r["cost"]: r for r in summ if r["scheme"] == scheme}
        free = rows.get("free time, dt tracking")
        if free is None:
            continue
        others = {k: v for k, v in rows.items() if k != "free time, dt tracking"}
        if others:
            tied = [k for k, v in others.items() if v["rate"] == free["rate"]]
            beaten = [k for k, v in others.items() if v["rate"] < free["rate"]]
            better = [k for k, v in others.items() if v["rate"] > free["rate"]]
            verdict = ("does not hold" if better else "holds only as a tie" if tied else "holds")
            out.append(f"**Free time with dt tracking converges best** (Sec. IV, VI), {scheme}: "
                       f"{verdict}: {free['rate']:.0%} of {free['seeds']} seeded guesses"
                       + (f"; better than {listing([(k, others[k]['rate']) for k in beaten], '{:.0%}')}"
                          if beaten else "")
                       + (f"; tied with {', '.join(tied)}" if tied else "")
                       + (f"; worse than {listing([(k, others[k]['rate']) for k in better], '{:.0%}')}"
                          if better else "") + ".")
        cold = rows.get("min time (cold)")
        warm = rows.get("min time (continuation)")
        if cold is not None:
            by_case = {(r["cost"], r["case"]): r for r in st.summarize_costs(
                [x for x in res["cost"] if x["scheme"] == scheme], ("cost", "case"))}
            drops = [(case, by_case[("min time (cold)", case)], by_case[(free["cost"], case)])
                     for (cost, case) in by_case if cost == "min time (cold)"
                     and (free["cost"], case) in by_case]
            overall = (cold["rate"] < free["rate"] - 0.05
                       or cold["best_rate"] < free["best_rate"] - 0.1)
            worst = min(drops, key=lambda d: (d[1]["rate"] - d[2]["rate"],
                                              d[1]["best_rate"] - d[2]["best_rate"]),
                        default=None)
            partly = worst is not None and (worst[1]["rate"] < worst[2]["rate"] - 0.1
                                            or worst[1]["best_rate"] < worst[2]["best_rate"] - 0.1)
            verdict = "holds" if overall else "holds partly" if partly else "does not hold"
            out.append(f"**Minimum time is unreliable from a cold start** (Sec. IV), {scheme}: "
                       f"{verdict}: started from zeros + noise it converged on {cold['rate']:.0%} "
                       f"and reached the best objective on {cold['best_rate']:.0%} (free time: "
                       f"{free['rate']:.0%} / {free['best_rate']:.0%})"
                       + (f"; its worst case, {worst[0]}: {worst[1]['rate']:.0%} / "
                          f"{worst[1]['best_rate']:.0%} (free time {worst[2]['rate']:.0%} / "
                          f"{worst[2]['best_rate']:.0%})" if worst else "")
                       + (f"; with continuation from the quadratic solution {warm['rate']:.0%} / "
                          f"{warm['best_rate']:.0%}" if warm else "") + ".")
    stairs = [c for c in res["stairs"] if c.label != "flat"]
    if stairs:
        ok = all(c.ok for c in stairs)
        out.append(f"**Bars must be at one height, or DIRCOL fails** (Sec. III-C): "
                   f"{'does not hold for this formulation' if ok else 'holds here too'}: "
                   + ", ".join(f"{c.label}: {c.status}" for c in stairs)
                   + " (the reset map is the exact root swap, no inverse trigonometry).")
    impacts = [c for c in res["catch"] if c.extra["catch"] == "impact"]
    if impacts:
        ok = all(c.ok for c in impacts)
        out.append(f"**Zero velocity at each catch is critical for feasibility** (Sec. III-B): "
                   f"{'does not hold for this formulation' if ok else 'holds partly'}: impact "
                   f"catches (inelastic impact map at the new grip) "
                   + ", ".join(f"{c.label}: {c.status}" for c in impacts) + ".")
    modes = {(c.label.rsplit(", ", 1)[0], c.extra["mode"]): c for c in res["mode"]}
    for name in dict.fromkeys(k[0] for k in modes):
        g, q = modes.get((name, "graph")), modes.get((name, "sequential"))
        if g is not None and q is not None and g.ok and q.ok:
            out.append(f"*Beyond the paper*: graph vs sequential (the paper's Algorithm 1), "
                       f"{name}: total eq. 12 objective {objective(g):.3f} (graph) vs "
                       f"{objective(q):.3f} (sequential); effort {g.metrics['effort']:.1f} vs "
                       f"{q.metrics['effort']:.1f} N^2 m^2 s; duration "
                       f"{g.metrics['duration']:.2f} vs {q.metrics['duration']:.2f} s; wall time "
                       f"{g.metrics['wall_time']:.2f} vs {q.metrics['wall_time']:.2f} s.")
        elif g is not None and q is not None:
            out.append(f"*Beyond the paper*: graph vs sequential, {name}: graph {g.status}, "
                       f"sequential {q.status}.")
    return out


# --- report -----------------------------------------------------------------------


def git_state() -> str:
    """Commit of the repository and whether tracked code had uncommitted changes.

    Only what produces the numbers counts (package, scripts, robots, bridge, build
    files); generated documents such as ``docs/`` do not.
    """
    import subprocess

    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, text=True,
                              capture_output=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                "monkeybar_pin", "scripts", "robots", "bridge", "scenarios",
                                "CMakeLists.txt", "pyproject.toml"],
                               cwd=REPO, text=True, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "not a git checkout"
    return f"git commit {head}" + (" with uncommitted code changes" if dirty else "")


def write_report(out: Path, data: Path, res: dict[str, Any], timings: dict[str, float],
                 quick: bool, argv: Sequence[str]) -> Path:
    """Write results.md from the study results."""
    cfg = st.QUICK if quick else st.FULL
    period = st.locked_pendulum_period(nominal_robot())
    try:
        data_rel = os.path.relpath(data, out)
    except ValueError:
        data_rel = str(data)
    L: list[str] = []
    add = L.append
    add("# Results: the paper's studies, reproduced and extended\n")
    add("Generated by `scripts/reproduce_paper.py`; do not edit by hand. "
        f"{'**Quick mode: reduced case set, for smoke tests only.**' if quick else ''}\n")
    add("Paper: J. Kyle, H. Luo, D. Ologan, *Hybrid Trajectory Optimization for Monkey Bar "
        "Robot Using DIRCOL*. Our model differs where the paper slips: the dynamics come "
        "from the URDF through Pinocchio (the paper's G uses l2 where l1 belongs), the catch "
        "map is the exact root swap (the paper's reset map, eq. 11, has a sign error), and "
        "both mass ratios the paper used are run (2:1 in its table, 3:1 in its code).\n")
    add("## How this was produced\n")
    add(f"- Command: `python scripts/reproduce_paper.py{' ' + ' '.join(argv) if argv else ''}`")
    vers = package_versions()
    add(f"- Versions: python {platform.python_version()}, "
        + ", ".join(f"{k} {v}" for k, v in vers.items()) + f"; {platform.platform()}, "
        f"{os.cpu_count()} CPUs.")
    add(f"- Wall time: {timings['total']:.0f} s in all ("
        + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items() if k != "total") + ").")
    add(f"- Source: {git_state()}.")
    add(f"- Trajectories: every converged plan is saved as `{data_rel}/<file>` "
        "(`Trajectory.load`; not committed, the command regenerates them); the cost-study "
        f"solves are in `{data_rel}/cost_study.json`, one record per solve.")
    add("- Plans: `plan_traverse` with defaults unless stated: dead-hang start, rest "
        "catches, graph mode seeded phase by phase, Hermite-Simpson, free time steps "
        "(dt_goal 0.05 s, bounded to [0.025, 0.1] s), quadratic cost of eq. 12 "
        "(Q = 1, Q_v = 0.1, R_tau = 0.01, R_dt = 100), 30 swing-up and 20 swing knots, "
        "torque limit 25 N m. Nominal robot: 1 kg shoulder, 1 kg per hand, 1 m arms "
        "with 0.2 kg m^2 each.")
    add("- Metrics, all recomputed from the saved trajectory (`monkeybar_pin.studies."
        "traverse_metrics`): angles are phase-local (each phase rooted at its gripping "
        "hand: theta1 the gripping arm from the downward vertical, theta2 the shoulder), "
        "peaks over the knots; theta2 travel is the total variation of theta2 within "
        "phases; peak torque over knots and Hermite-Simpson midpoints; effort is the "
        "scheme's quadrature of the integral of tau^2 dt; IPOPT time sums every IPOPT call "
        "(graph-mode seeding included); wall time is the whole `plan_traverse` call "
        "(NLP construction included); re-integration error is the largest state error of "
        "the numeric re-integration (Pinocchio ABA) of the plan [rad, rad/s].")
    add("- A case that fails is listed with its IPOPT status; none is dropped.\n")

    n = cfg.n_bars
    add("## 1. Mass ratio (Table I, Fig. 8)\n")
    add(f"{n} bars 1.5 m apart. Shoulder:hand mass ratios with hands of 1 kg each, except "
        "1:2 (shoulder 1 kg, hands 2 kg).\n")
    add(case_table(res["mass"], TRAVERSE))
    add("\n![Fig. 8: joint angles per mass ratio](figures/fig8_mass_ratio.png)\n")
    add("## 2. Bar spacing (Table II, Fig. 9)\n")
    add(f"Nominal robot, {n} bars at equal spacings"
        + (" and the paper's mixed spacings [1.3, 1.5, 1.1, 1.9, 1.4] m" if cfg.mixed else "")
        + f". The swing-up columns measure the single-pendulum claim: the share of the "
        f"swing-up time with the arms straight (|theta2| < {st.STRAIGHT_ARMS} rad) and the "
        "time-mean |theta2| over the swing-up.\n")
    add(case_table(res["spacing"], ["swing-up straight-arm time [%]",
                                    "swing-up mean abs theta2 [rad]", *TRAVERSE]))
    add("\n![Fig. 9: joint angles per spacing](figures/fig9_spacing.png)\n")
    add("## 3. Cost function (Sec. IV, VI)\n")
    cases = ", ".join(st.cost_cases(cfg))
    add(f"Single phases with `solve_phase(..., guess=\"noise\", seed=s)`, s = 0..{cfg.seeds - 1} "
        f"(zeros + N(0, 0.1) noise, the paper's guess), for each cost and scheme on: {cases} "
        "(swings start at rest holding two bars). Costs: *free time, dt tracking* is eq. 12 "
        "with a time step per interval (the paper's choice); *shared duration* is the same "
        "cost with one phase duration split evenly; *min time (continuation)* is "
        "`objective=\"min_time\"` as the library solves it (the quadratic problem first, "
        "then minimum time from its solution; solve time and iterations of the second stage "
        "only); *min time (cold)* starts the minimum-time problem directly from the noise "
        "guess (steps at dt_goal), as the paper did; *min effort* minimises the integral of "
        "tau^2 dt plus the dt term. Converged = IPOPT `Solve_Succeeded` (or "
        "`Solved_To_Acceptable_Level`); best objective = converged within 1 % of the best "
        "objective found for that cost, scheme and case (the other seeds found a different "
        "local optimum). Medians over converged solves; build = CasADi/IPOPT set-up of the "
        "solve (the planner reuses a built solver when the problem structure repeats, so "
        "after the first solve of a case it is near zero).\n")
    summ = st.summarize_costs(res["cost"], ("cost", "scheme"))
    add(cost_table(summ, ("cost", "scheme")))
    add("\n![cost study](figures/cost_convergence.png)\n")
    add("Per case:\n")
    add(cost_table(st.summarize_costs(res["cost"], ("cost", "scheme", "case")),
                   ("cost", "scheme", "case")))
    add("\n## 4. Beyond the paper\n")
    add(f"### Bars at different heights\n\nNominal robot, {n} bars 1.5 m apart horizontally, "
        "each 0.3 m above (or below) the previous one. The paper left this to future work.\n")
    add(case_table(res["stairs"], TRAVERSE))
    for c in res["stairs"]:
        if c.ok and c.label != "flat":
            add(f"\n![{c.label}](figures/strobe_{c.key}.png)")
    add("\n### Asymmetric robot\n\n`edit_robot(nominal, masses={\"hand2\": 2.0}, "
        "arm_lengths={\"arm2\": 0.8})`: the phases alternate between the model rooted at "
        f"hand 1 and its re-rooted twin, so every other swing moves the heavy short arm. "
        f"{n} bars 1.5 m apart.\n")
    add(case_table(res["asym"], TRAVERSE))
    add("\n![asymmetric robot](figures/fig_asymmetric.png)")
    if res["asym"][1].ok:
        add("\n![asymmetric strobe](figures/strobe_asym_edit.png)")
    add("\n### Impact catches vs rest catches\n\nRest: zero velocity at every catch (the "
        "paper). Impact: the hand arrives with velocity and an inelastic impact map at the new "
        f"grip gives the next phase's start (the last phase still ends at rest). {n} bars, "
        "graph mode.\n")
    add(case_table(res["catch"], TRAVERSE))
    add("\n![rest vs impact](figures/fig_catch.png)\n")
    add("### Graph vs sequential planning\n\nSequential is the paper's Algorithm 1 (each phase "
        "alone, its start from the previous end); graph solves all phases and catch edges as "
        "one NLP, seeded from the rest-catch phases solved one by one (its IPOPT time "
        "includes that seeding). With rest catches every catch state is fixed by the "
        "geometry (hand on the bar, zero velocity), so the phases decouple and both modes "
        "solve the same problems; with impact catches the catch velocity is free and only "
        "the graph trades it between phases.\n")
    add(case_table(res["mode"], TRAVERSE))
    probes, lo, hi, reach = res["bisection"]
    add("\n### Largest spacing within the torque limit\n\n3 bars (swing-up + one swing), "
        f"nominal robot (25 N m). Bisection between 1.5 m and the reach minus 1 mm "
        f"({reach - 1e-3:.3f} m); at each probe the guesses "
        + ", ".join(f"{g}" + (f" seed {s}" if g == "noise" else "") for g, s in st.BISECTION_GUESSES)
        + " are tried in turn and the probe fails only if all fail. Sweep probes add points "
        "to the peak-torque curve.\n")
    add(case_table(probes, ["peak abs torque [N m]", "effort [N^2 m^2 s]", "duration [s]",
                            "wall time [s]"],
                   [("spacing [m]", lambda c: f"{c.extra['spacing']:.4f}"),
                    ("role", lambda c: c.extra["role"]),
                    ("guess", lambda c: c.extra["guess"])]))
    if np.isnan(lo):
        add(f"\n**Bracket**: even 1.5 m failed ({probes[0].status}).")
    elif lo == hi:
        add(f"\n**Bracket**: the plan converges at {lo:.3f} m, within {reach - lo:.3f} m of the "
            f"{reach:g} m reach, with a peak torque of "
            f"{probes[1].metrics['peak_torque']:.2f} N m: the torque limit does not bind "
            "before the reach does; the largest spacing lies in "
            f"[{lo:.3f}, {reach:.3f}) m.")
    else:
        add(f"\n**Bracket**: largest feasible spacing in [{lo:.4f}, {hi:.4f}) m.")
    add("\n![bisection](figures/fig_bisection.png)\n")
    if res.get("torque") is not None:
        tprobes, tlo, thi = res["torque"]
        add("### Smallest torque limit\n\nThe same 3-bar traverse at 1.5 m with the shoulder "
            "torque limit lowered (`edit_robot(efforts={\"shoulder_joint\": ...})`), bisected "
            "between 25 N m and 1 N m with the same guesses. With the time steps bounded "
            "to [0.025, 0.1] s the swing-up lasts at most 2.9 s, so this is the smallest "
            "torque that pumps enough energy within that time.\n")
        add(case_table(tprobes, ["peak abs torque [N m]", "effort [N^2 m^2 s]", "duration [s]",
                                 "wall time [s]"],
                       [("limit [N m]", lambda c: f"{c.extra['limit']:.3f}"),
                        ("guess", lambda c: c.extra["guess"])]))
        if np.isfinite(tlo) and tlo != thi:
            add(f"\n**Bracket**: the smallest workable limit lies in ({thi:.3f}, {tlo:.3f}] N m.\n")
        else:
            add(f"\n**Bracket**: ({thi:.3f}, {tlo:.3f}] N m.\n")
    add("### Closed-loop tracking (the paper's future work)\n\nTVLQR tracking of the nominal "
        "6-bar plan in a hybrid simulator with perturbed plants is reported in "
        "[tracking_results.md](tracking_results.md), generated by "
        "`scripts/tracking_study.py`.\n")
    add("## Agreement with the paper\n")
    add("Each verdict is computed by the script from the numbers above "
        "(\"holds\" = strictly monotone over the converged cases, \"holds partly\" = the rank "
        "correlation has the claimed sign).\n")
    for line in claims(res, period):
        add(f"- {line}")
    add("")
    path = out / "results.md"
    path.write_text("\n".join(L) + "\n", encoding="utf-8")
    return path


# --- main -------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    """Run every study, save plans, write figures and results.md."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="reduced case set (~1 minute)")
    parser.add_argument("--out", type=Path, default=REPO / "docs",
                        help="folder of results.md and figures/ (default docs/)")
    parser.add_argument("--data", type=Path, default=None,
                        help="folder of the saved trajectories (default <out>/trajectories, "
                             "or out/reproduce_paper for docs/)")
    parser.add_argument("--seeds", type=int, default=None, help="cost-study seeds per case")
    args = parser.parse_args(argv)
    argv_shown = sys.argv[1:] if argv is None else argv
    out = args.out.resolve()
    data = args.data or (REPO / "out" / "reproduce_paper" if out == (REPO / "docs").resolve()
                         else out / "trajectories")
    data = Path(data).resolve()
    cfg = st.QUICK if args.quick else st.FULL
    if args.seeds is not None:
        cfg = replace(cfg, seeds=args.seeds)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    data.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}
    res: dict[str, Any] = {}
    t_all = time.perf_counter()

    def timed(name: str, fn: Callable[[], Any]) -> Any:
        t0 = time.perf_counter()
        value = fn()
        timings[name] = time.perf_counter() - t0
        print(f"{name}: {timings[name]:.1f} s", flush=True)
        return value

    res["mass"] = timed("mass ratio", lambda: st.mass_ratio_study(cfg, data))
    res["spacing"] = timed("spacing", lambda: st.spacing_study(cfg, data))
    res["cost"] = timed("cost study", lambda: st.cost_study(cfg))
    (data / "cost_study.json").write_text(json.dumps(res["cost"], indent=1), encoding="utf-8")
    res["stairs"] = timed("staircase", lambda: st.staircase_study(cfg, data))
    res["asym"] = timed("asymmetric", lambda: st.asymmetric_study(cfg, data))
    res["catch"] = timed("catches", lambda: st.catch_study(cfg, data))
    res["mode"] = timed("modes", lambda: st.mode_study(cfg, data))
    res["bisection"] = timed("spacing bisection", lambda: st.spacing_bisection(cfg, data))
    res["torque"] = (timed("torque bisection", lambda: st.torque_bisection(cfg, data))
                     if cfg.torque_steps > 0 else None)

    def figures() -> None:
        overlay(res["mass"], figs / "fig8_mass_ratio.png",
                f"Mass ratio (shoulder:hand), {cfg.n_bars} bars at 1.5 m")
        overlay(res["spacing"], figs / "fig9_spacing.png", f"Bar spacing, {cfg.n_bars} bars")
        cost_figure(st.summarize_costs(res["cost"], ("cost", "scheme")),
                    figs / "cost_convergence.png")
        overlay(res["asym"], figs / "fig_asymmetric.png", "Nominal vs asymmetric robot")
        mid = [c for c in res["catch"] if c.extra["spacing"] == 1.5] or res["catch"][:2]
        overlay(mid, figs / "fig_catch.png", "Rest vs impact catches")
        bisection_figure(res["bisection"][0], res["bisection"][3], figs / "fig_bisection.png")
        for c in res["stairs"]:
            if c.label != "flat":
                strobe(c, figs / f"strobe_{c.key}.png")
        strobe(res["asym"][1], figs / "strobe_asym_edit.png")

    timed("figures", figures)
    timings["total"] = time.perf_counter() - t_all
    path = write_report(out, data, res, timings, args.quick, argv_shown)
    n_cases = sum(len(v) for k, v in res.items() if k not in ("cost", "bisection", "torque"))
    failed = [c.label for k, v in res.items() if k not in ("cost", "bisection", "torque")
              for c in v if not c.ok]
    print(f"wrote {path} ({n_cases} traverses, {len(failed)} failed: {failed}; "
          f"{len(res['cost'])} cost-study solves) in {timings['total']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
