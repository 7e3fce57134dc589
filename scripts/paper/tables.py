"""Markdown tables of the studies: traverse metrics per case, cost-study aggregates."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from .studies import CaseResult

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


def case_table(cases: Sequence[CaseResult], columns: Sequence[str],
               extra: Sequence[tuple[str, Callable[[CaseResult], Any]]] = ()) -> str:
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
