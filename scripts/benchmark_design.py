"""Benchmark parametric robots: variants against layouts, build share of a sweep, a big sweep.

Rows, measured side by side in one process:

1. ``variant``: a 6-bar plan (1.5 m) of a new robot variant (``edit_robot``: other
   shoulder mass and arm length) against ``layout``: a 6-bar plan of the nominal robot
   on a new layout (spacings drawn in [1.35, 1.65] m), alternating, after one warm-up
   plan; medians and their ratio.
2. ``build share``: a serial sweep of random variants in this process, with the time
   spent building symbolic functions (bridge, parametric dynamics), NLPs (phase and
   traverse transcription, solution extractors) and solvers timed; reported as a share
   of the sweep's wall time after the first case.
3. ``sweep``: a sweep of random variants (default 200) on a Dask LocalCluster of two
   worker processes: per-variant wall time and peak memory (each worker's maximum
   resident set after the case), statuses, total wall time.

Prints a table, or writes it as Markdown (``--markdown``). ``--check`` exits 1 when
a claim of the report no longer holds (:func:`claims`: a variant plans within
:data:`MAX_RATIO` of a new layout's time, every case of both sweeps is ``ok``).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from study_checks import Claim, count_claim, guard_line, verdict

from monkeybar_pin.design.runner import run_sweep
from monkeybar_pin.design.sweep import SweepSpec
from monkeybar_pin.ocp.planning import phase as phase_mod
from monkeybar_pin.ocp.planning import planner as planner_mod
from monkeybar_pin.ocp.planning import sequential as sequential_mod
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.transcription import solve as solve_mod
from monkeybar_pin.robot import parametric as parametric_mod
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import nominal_robot

PARAMETERS = {"shoulder.mass": (2.0, 4.0), "arm2.length": (0.9, 1.1)}
MAX_RATIO = 1.3
"""The claim: a new robot variant plans in at most this times a new layout's time."""
QUICK = ["--repeats", "1", "--share-cases", "2", "--samples", "2", "--workers", "0",
         "--bars", "3"]
"""The arguments of ``--quick``."""


def side_by_side(repeats: int, seed: int = 0) -> dict[str, Any]:
    """Alternate new-variant and new-layout 6-bar plans; medians and ratio."""
    robot = nominal_robot()
    plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 6)))  # builds everything once
    rng = np.random.default_rng(seed)
    variant, layout = [], []
    for _ in range(repeats):
        spacings = rng.uniform(1.35, 1.65, 5)
        t0 = time.perf_counter()
        plan_traverse(TraverseSpec(robot, BarLayout.from_spacings(spacings)))
        layout.append(time.perf_counter() - t0)
        mass, length = rng.uniform(2.0, 4.0), rng.uniform(0.9, 1.1)
        t0 = time.perf_counter()
        edited = edit_robot(robot, masses={"shoulder": mass}, arm_lengths={"arm2": length})
        plan_traverse(TraverseSpec(edited, BarLayout.equal(1.5, 6)))
        variant.append(time.perf_counter() - t0)
    return {"variant_s": statistics.median(variant), "layout_s": statistics.median(layout),
            "ratio": statistics.median(variant) / statistics.median(layout),
            "repeats": repeats}


class _Timer:
    """Wraps module functions and adds their (outermost) wall time to one total."""

    def __init__(self) -> None:
        self.total, self._depth = 0.0, 0

    def wrap(self, module: Any, name: str) -> None:
        inner: Callable[..., Any] = getattr(module, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            self._depth += 1
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self._depth -= 1
                if self._depth == 0:
                    self.total += time.perf_counter() - t0

        setattr(module, name, timed)


def build_share(cases: int, bars: int) -> dict[str, Any]:
    """Serial sweep of ``cases`` random variants with the build steps timed."""
    timer = _Timer()
    for module, name in ((planner_mod, "build_traverse"), (sequential_mod, "build_phase"),
                         (phase_mod, "build_phase"), (phase_mod, "extract"),
                         (solve_mod, "_solver"), (parametric_mod, "parametric_dynamics_of")):
        timer.wrap(module, name)
    base = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, bars))
    spec = SweepSpec(base, PARAMETERS, kind="random", samples=cases, seed=1)
    marks: list[tuple[float, float]] = []
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        rows = run_sweep(spec, out, progress=False,
                         on_case=lambda r: marks.append((time.perf_counter(), timer.total)))
    first_t, first_build = marks[0]
    wall = marks[-1][0] - first_t
    build = marks[-1][1] - first_build
    return {"cases": cases, "bars": bars, "first_case_s": first_t - t_start,
            "wall_after_first_s": wall, "build_after_first_s": build,
            "share": build / wall, "statuses": dict(Counter(r["status"] for r in rows))}


def big_sweep(samples: int, workers: int, bars: int) -> dict[str, Any]:
    """``samples`` random variants on a LocalCluster of ``workers`` processes."""
    base = TraverseSpec(nominal_robot(), BarLayout.equal(1.5, bars))
    spec = SweepSpec(base, PARAMETERS, kind="random", samples=samples, seed=2)
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        rows = run_sweep(spec, Path(out), workers=workers, progress=False)
        total = time.perf_counter() - t0
    walls = sorted(r["wall_time"] for r in rows)
    later = [r["wall_time"] for r in rows if r["solver_builds"] == 0]
    return {"cases": len(rows), "workers": workers, "bars": bars, "total_s": total,
            "wall_median_s": statistics.median(walls),
            "wall_p90_s": walls[int(0.9 * (len(walls) - 1))], "wall_max_s": walls[-1],
            "wall_median_no_build_s": statistics.median(later) if later else float("nan"),
            "peak_rss_max_mb": max(r["peak_rss_mb"] for r in rows),
            "peak_rss_median_mb": statistics.median(r["peak_rss_mb"] for r in rows),
            "statuses": dict(Counter(r["status"] for r in rows)),
            "cases_with_solver_builds": sum(r["solver_builds"] > 0 for r in rows)}


def report(side: dict[str, Any], share: dict[str, Any], big: dict[str, Any]) -> str:
    """The three results as Markdown."""
    return "\n".join([
        "| row | value |", "|---|---|",
        f"| variant 6-bar plan, median of {side['repeats']} [s] | {side['variant_s']:.3f} |",
        f"| new-layout 6-bar plan, median of {side['repeats']} [s] | {side['layout_s']:.3f} |",
        f"| variant / layout | {side['ratio']:.2f} |",
        f"| build share of a serial sweep after the first case ({share['cases']} variants, "
        f"{share['bars']} bars) | {100 * share['share']:.1f} % "
        f"({share['build_after_first_s']:.2f} of {share['wall_after_first_s']:.1f} s) |",
        f"| first case of that sweep (builds) [s] | {share['first_case_s']:.2f} |",
        f"| sweep of {big['cases']} variants on {big['workers']} workers ({big['bars']} bars): "
        f"total [s] | {big['total_s']:.1f} |",
        f"| per-variant wall median / p90 / max [s] | {big['wall_median_s']:.2f} / "
        f"{big['wall_p90_s']:.2f} / {big['wall_max_s']:.2f} |",
        f"| per-variant wall median without solver builds [s] | "
        f"{big['wall_median_no_build_s']:.2f} |",
        f"| cases that built a solver | {big['cases_with_solver_builds']} |",
        f"| peak RSS per worker median / max [MB] | {big['peak_rss_median_mb']:.0f} / "
        f"{big['peak_rss_max_mb']:.0f} |",
        f"| statuses | {big['statuses']} |", ""])


def claims(side: dict[str, Any], share: dict[str, Any], big: dict[str, Any]) -> list[Claim]:
    """The report's claims, from its results.

    The variant/layout ratio is at most :data:`MAX_RATIO`, and every case of the
    serial and the parallel sweep is planned and verified (``ok``).
    """
    return [Claim(f"variant / layout plan time {side['ratio']:.2f}, at most {MAX_RATIO:g}",
                  side["ratio"] <= MAX_RATIO),
            count_claim("cases of the serial sweep ok", share["statuses"].get("ok", 0),
                        sum(share["statuses"].values())),
            count_claim("cases of the parallel sweep ok", big["statuses"].get("ok", 0),
                        big["cases"])]


def main(argv: list[str] | None = None) -> int:
    """Run the three benchmarks and print (or write) the table."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5, help="variant/layout pairs")
    parser.add_argument("--share-cases", type=int, default=20, help="cases of the serial sweep")
    parser.add_argument("--samples", type=int, default=200, help="variants of the big sweep")
    parser.add_argument("--workers", type=int, default=2, help="workers of the big sweep")
    parser.add_argument("--bars", type=int, default=4, help="bars of the sweeps")
    parser.add_argument("--markdown", metavar="PATH", help="also write the table here")
    parser.add_argument("--quick", action="store_true",
                        help="smoke run: " + " ".join(QUICK))
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when a claim of the report no longer holds")
    args = parser.parse_args(argv)
    if args.quick:
        args = parser.parse_args([*QUICK, *(argv if argv is not None else sys.argv[1:])])
    side = side_by_side(args.repeats)
    share = build_share(args.share_cases, args.bars)
    big = big_sweep(args.samples, args.workers, args.bars)
    text = report(side, share, big)
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(
            "# Parametric robots: benchmark\n\nGenerated by `python scripts/benchmark_design.py"
            f" --markdown {args.markdown}`; do not edit.\n\n"
            + guard_line("python scripts/benchmark_design.py --check",
                         "python scripts/benchmark_design.py --quick --check") + "\n\n" + text)
    return verdict(claims(side, share, big)) if args.check else 0


if __name__ == "__main__":
    raise SystemExit(main())
