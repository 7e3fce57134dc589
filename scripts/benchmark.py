"""Benchmark planning: solve times, iterations, NLP sizes and verification errors.

Cases: the swing-up (30 knots) and bar-to-bar swings at 1.1, 1.5, 1.8 m (20 knots)
for both schemes, and the 6-bar traverse at 1.5 m in both modes with both catch
edges. Solve time is the wall time of the IPOPT call (median over repeats); the
traverse also reports the total wall time including NLP construction.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from monkeybar_pin.dircol import PhaseSpec  # noqa: E402
from monkeybar_pin.layout import BarLayout  # noqa: E402
from monkeybar_pin.model import nominal_robot  # noqa: E402
from monkeybar_pin.phase import solve_phase  # noqa: E402
from monkeybar_pin.planner import TraverseSpec, plan_traverse  # noqa: E402
from monkeybar_pin.problem import Transcription  # noqa: E402


def _start(robot, spacing: float):  # noqa: ANN001, ANN202
    from conftest import hanging_from_two_bars

    return hanging_from_two_bars(robot, spacing)


def phase_cases(robot, repeats: int) -> list[dict]:  # noqa: ANN001
    """Single phases, both schemes."""
    rows = []
    cases = [("swing-up 1.5 m", 1.5, 30, (np.zeros(2), np.zeros(2)))]
    cases += [(f"swing {d} m", d, 20, _start(robot, d)) for d in (1.1, 1.5, 1.8)]
    for scheme in ("hermite_simpson", "trapezoidal"):
        for name, d, knots, start in cases:
            spec = PhaseSpec(robot, (d, 0.0), knots, start)
            runs = [solve_phase(spec, Transcription(scheme=scheme)) for _ in range(repeats)]
            r = runs[-1]
            rows.append({"case": name, "scheme": scheme,
                         "median_solve_ms": 1e3 * statistics.median(x.report.solve_time for x in runs),
                         "build_ms": 1e3 * statistics.median(x.report.build_time for x in runs),
                         "iterations": r.report.iterations, "variables": r.report.n_variables,
                         "constraints": r.report.n_constraints,
                         "max_state_error": r.verification.max_state_error,
                         "hand_error": r.verification.hand_error})
    return rows


def traverse_cases(robot, repeats: int) -> list[dict]:  # noqa: ANN001
    """The 6-bar traverse, both modes and both catch edges."""
    rows = []
    for mode in ("graph", "sequential"):
        for catch in ("rest", "impact"):
            runs, walls = [], []
            for _ in range(repeats):
                t0 = time.perf_counter()
                runs.append(plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 6),
                                                       mode=mode, catch=catch)))
                walls.append(time.perf_counter() - t0)
            s = runs[-1].stats
            seed_ms = 1e3 * statistics.median(x.stats.get("seed_solve_time", 0.0) for x in runs)
            rows.append({"case": "6 bars at 1.5 m", "mode": mode, "catch": catch,
                         "median_solve_ms": 1e3 * statistics.median(x.stats["solve_time"]
                                                                    for x in runs),
                         "median_seed_solve_ms": seed_ms,
                         "median_wall_ms": 1e3 * statistics.median(walls),
                         "iterations": s["iterations"], "total_effort": s["total_effort"],
                         "duration_s": s["duration"],
                         "max_state_error": runs[-1].verification["max_state_error"]})
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print a table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=7, help="runs per case (median)")
    parser.add_argument("--quick", action="store_true", help="one run per case")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    robot = nominal_robot()
    rows = phase_cases(robot, repeats) + traverse_cases(robot, repeats)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for row in rows:
        print("  ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                        for k, v in row.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
