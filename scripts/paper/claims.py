"""The paper's claims checked against the measured numbers, one markdown bullet each.

A trend "holds" when it is strictly monotone over the converged cases and "holds
partly" when only the rank correlation has the claimed sign (:func:`trend_verdict`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .cases import MASS_RATIOS, SCHEMES
from .metrics import STRAIGHT_ARMS, summarize_costs, swingup_half_periods
from .studies import CaseResult

FREE = "free time, dt tracking"
"""The cost the paper chose, against which the others are compared."""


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


def _values(cases: Sequence[CaseResult], key: str, fmt: str) -> str:
    """:func:`listing` of one metric over the cases, by label."""
    return listing([(c.label, c.metrics[key]) for c in cases], fmt)


def objective(case: CaseResult) -> float:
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
    m = MASS_RATIOS[label]
    return m["shoulder"] / m["hand1"]


def _extreme_claims(mass: Sequence[CaseResult]) -> list[str]:
    """5:1 smallest and 1:2 largest theta1 peaks, by turning-point and overall peak."""
    out = []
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
    return out


def mass_claims(cases: Sequence[CaseResult]) -> list[str]:
    """Sec. V / Fig. 8: theta1 peaks shrink and theta2 use grows with the shoulder mass."""
    mass = sorted((c for c in cases if c.ok), key=lambda c: ratio_value(c.label))
    xs = [ratio_value(c.label) for c in mass]

    def trend(key: str, decreasing: bool) -> str:
        return trend_verdict(xs, [c.metrics[key] for c in mass], decreasing)

    out = [f"**Heavier shoulder -> smaller theta1 peaks** (Sec. V, Fig. 8): by peak |theta1| "
           f"{trend('peak_theta1', True)}; by the turning-point peak (swing amplitude) "
           f"{trend('turn_theta1', True)}; by time-mean |theta1| "
           f"{trend('mean_theta1', True)}. Peak |theta1| [rad] by shoulder:hand ratio: "
           f"{_values(mass, 'peak_theta1', '{:.3f}')}; "
           f"turning-point peak [rad]: {_values(mass, 'turn_theta1', '{:.3f}')}; "
           f"mean |theta1| [rad]: {_values(mass, 'mean_theta1', '{:.3f}')}. "
           "(With rest catches the catch poses are fixed by the geometry, so the overall "
           "peak is usually a catch pose, the same for every ratio.)"]
    if mass:
        out += _extreme_claims(mass)
    out.append(f"**Heavier shoulder -> theta2 used more** (Sec. V, Fig. 8): by peak |theta2| "
               f"{trend('peak_theta2', False)}; by time-mean |theta2| "
               f"{trend('mean_theta2', False)}; by theta2 travel (total variation) "
               f"{trend('theta2_travel', False)}. Peak |theta2| [rad]: "
               f"{_values(mass, 'peak_theta2', '{:.3f}')}; "
               f"mean |theta2| [rad]: {_values(mass, 'mean_theta2', '{:.3f}')}; "
               f"travel [rad]: {_values(mass, 'theta2_travel', '{:.2f}')}.")
    return out


def spacing_claims(cases: Sequence[CaseResult]) -> list[str]:
    """Sec. V / Fig. 9: close bars swing up straight-armed; farther bars need more torque."""
    eq = [c for c in cases if c.ok and not c.label.startswith("mixed")]
    if not eq:
        return []
    ds = [float(c.label.split()[0]) for c in eq]
    closest = eq[int(np.argmin(ds))]
    trend = trend_verdict(ds, [c.metrics["swingup_straight"] for c in eq], True)
    if closest.metrics["swingup_straight"] < 0.5:
        verdict = (f"does not hold (at {closest.label} the arms are straight for only "
                   f"{closest.metrics['swingup_straight']:.0%} of the swing-up; trend with "
                   f"spacing: {trend})")
    else:
        verdict = f"holds for the closest bars; trend with spacing: {trend}"
    return [f"**Close bars -> swing up into a single-pendulum-like pose** (Sec. V, "
            f"Fig. 9): {verdict}. Share of swing-up time with |theta2| < "
            f"{STRAIGHT_ARMS} rad: {_values(eq, 'swingup_straight', '{:.0%}')}; "
            f"time-mean |theta2| [rad]: {_values(eq, 'swingup_mean_theta2', '{:.2f}')}.",
            f"**Farther bars need more torque** (Sec. V): by peak torque "
            f"{trend_verdict(ds, [c.metrics['peak_torque'] for c in eq], False)}; by effort "
            f"{trend_verdict(ds, [c.metrics['effort'] for c in eq], False)}. Peak |torque| "
            f"[N m]: {_values(eq, 'peak_torque', '{:.2f}')}; "
            f"effort [N^2 m^2 s]: {_values(eq, 'effort', '{:.1f}')}."]


def period_claims(cases: Sequence[CaseResult], period: float) -> list[str]:
    """Sec. IV: the 1.5 m swing-up pumps at the straight-arm pendulum's frequency."""
    nominal = next((c for c in cases if c.ok and c.label == "1.5 m"), None)
    halves = swingup_half_periods(nominal.trajectory) if nominal is not None else []
    if not halves:
        return []
    med = float(np.median(halves))
    rel = med / (period / 2) - 1
    verdict = "holds" if abs(rel) <= 0.2 else "does not hold"
    return [f"**The swing-up follows the natural frequency of the extended pendulum** "
            f"(Sec. IV): {verdict} within 20 %: the median time between theta1 extremes "
            f"in the 1.5 m swing-up is {med:.3f} s against a half period of "
            f"{period / 2:.3f} s for the straight-arm pendulum ({rel:+.0%}), from "
            f"{len(halves)} interval(s) between extremes: "
            f"{', '.join(f'{h:.2f}' for h in halves)} s (knot resolution 25-100 ms)."]


def _free_time_claim(scheme: str, rows: dict[str, dict[str, Any]]) -> list[str]:
    """Sec. IV, VI: free time with dt tracking converges best, for one scheme."""
    free = rows[FREE]
    others = {k: v for k, v in rows.items() if k != FREE}
    if not others:
        return []
    tied = [k for k, v in others.items() if v["rate"] == free["rate"]]
    beaten = [k for k, v in others.items() if v["rate"] < free["rate"]]
    better = [k for k, v in others.items() if v["rate"] > free["rate"]]
    verdict = ("does not hold" if better else "holds only as a tie" if tied else "holds")
    return [f"**Free time with dt tracking converges best** (Sec. IV, VI), {scheme}: "
            f"{verdict}: {free['rate']:.0%} of {free['seeds']} seeded guesses"
            + (f"; better than {listing([(k, others[k]['rate']) for k in beaten], '{:.0%}')}"
               if beaten else "")
            + (f"; tied with {', '.join(tied)}" if tied else "")
            + (f"; worse than {listing([(k, others[k]['rate']) for k in better], '{:.0%}')}"
               if better else "") + "."]


def _cold_claim(scheme: str, rows: dict[str, dict[str, Any]],
                records: Sequence[dict[str, Any]]) -> list[str]:
    """Sec. IV: minimum time from a cold start is unreliable, for one scheme."""
    free, cold, warm = rows[FREE], rows.get("min time (cold)"), rows.get("min time (continuation)")
    if cold is None:
        return []
    by_case = {(r["cost"], r["case"]): r for r in summarize_costs(
        [x for x in records if x["scheme"] == scheme], ("cost", "case"))}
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
    return [f"**Minimum time is unreliable from a cold start** (Sec. IV), {scheme}: "
            f"{verdict}: started from zeros + noise it converged on {cold['rate']:.0%} "
            f"and reached the best objective on {cold['best_rate']:.0%} (free time: "
            f"{free['rate']:.0%} / {free['best_rate']:.0%})"
            + (f"; its worst case, {worst[0]}: {worst[1]['rate']:.0%} / "
               f"{worst[1]['best_rate']:.0%} (free time {worst[2]['rate']:.0%} / "
               f"{worst[2]['best_rate']:.0%})" if worst else "")
            + (f"; with continuation from the quadratic solution {warm['rate']:.0%} / "
               f"{warm['best_rate']:.0%}" if warm else "") + "."]


def cost_claims(records: Sequence[dict[str, Any]]) -> list[str]:
    """The cost-study claims, per scheme of :data:`SCHEMES`."""
    summ = summarize_costs(records, ("cost", "scheme"))
    out = []
    for scheme in SCHEMES:
        rows = {r["cost"]: r for r in summ if r["scheme"] == scheme}
        if FREE in rows:
            out += _free_time_claim(scheme, rows) + _cold_claim(scheme, rows, records)
    return out


def feasibility_claims(res: dict[str, Any]) -> list[str]:
    """Sec. III: bars at one height and zero catch velocity are needed for feasibility."""
    out = []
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
    return out


def mode_claims(cases: Sequence[CaseResult]) -> list[str]:
    """Beyond the paper: graph vs sequential planning of the same layouts and catches."""
    out = []
    modes = {(c.label.rsplit(", ", 1)[0], c.extra["mode"]): c for c in cases}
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


def claims(res: dict[str, Any], period: float) -> list[str]:
    """Paper claims checked against the measured numbers, one markdown bullet each.

    ``period`` is the straight-arm pendulum's period [s]
    (:func:`~.metrics.locked_pendulum_period`).
    """
    return (mass_claims(res["mass"]) + spacing_claims(res["spacing"])
            + period_claims(res["spacing"], period) + cost_claims(res["cost"])
            + feasibility_claims(res) + mode_claims(res["mode"]))
