"""Benchmark the RicMonk ladder traverse: wall time, IPOPT iterations, knots, accuracy.

RicMonk (``robots/ricmonk.urdf`` as shipped, BSD-3-Clause, ``robots/LICENSE.ricmonk``)
from dead hang over ``--bars`` bars 0.34 m apart within 6 N m, 12 rad/s and its joint
limits: ``scenarios/ricmonk.toml`` (five-node Lobatto, 20 ms steps, sequential mode
with verified refinement). The wall time includes building the solvers (the bridge's
symbolic dynamics are cached on disk after the first run). Prints one table row, or
JSON with ``--json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from monkeybar_pin import BarLayout, load_scenario, plan_traverse

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "ricmonk.toml"


def run(bars: int) -> dict[str, object]:
    """Plan the traverse once; its numbers."""
    spec = load_scenario(SCENARIO)
    spec = replace(spec, layout=BarLayout.equal(0.34, bars))
    t0 = time.perf_counter()
    traj = plan_traverse(spec)
    wall = time.perf_counter() - t0
    return {"bars": bars, "phases": traj.n_phases, "wall_s": wall,
            "iterations": int(traj.stats["iterations"]),
            "solve_s": float(traj.stats["solve_time"]),
            "knots": [int(np.sum(traj.phase == p)) for p in range(traj.n_phases)],
            "max_state_error": float(traj.verification["max_state_error"]),
            "peak_torque": float(np.abs(traj.tau).max()),
            "peak_speed": float(np.abs(traj.v).max())}


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its row."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bars", type=int, default=5, help="bars of the ladder")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args(argv)
    row = run(args.bars)
    if args.json:
        print(json.dumps(row))
        return 0
    print("| case | phases | knots | wall [s] | IPOPT [s] | iterations | verified error | "
          "peak torque [N m] | peak speed [rad/s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    print(f"| RicMonk, {row['bars']} bars at 0.34 m | {row['phases']} | "
          f"{'+'.join(map(str, row['knots']))} | {row['wall_s']:.1f} | {row['solve_s']:.1f} | "
          f"{row['iterations']} | {row['max_state_error']:.1e} | {row['peak_torque']:.2f} | "
          f"{row['peak_speed']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
