"""Benchmark the RicMonk ladder traverse: wall time, IPOPT iterations, knots, accuracy.

RicMonk (``robots/ricmonk.urdf`` as shipped, BSD-3-Clause, ``robots/LICENSE.ricmonk``)
from dead hang over ``--bars`` bars 0.34 m apart within 6 N m, 12 rad/s and its joint
limits: ``scenarios/ricmonk.toml`` (five-node Lobatto, 20 ms steps, sequential mode
with verified refinement). The wall time includes building the solvers (the bridge's
symbolic dynamics are cached on disk after the first run). Prints one table row, or
JSON with ``--json``. ``--physical`` plans it with RicMonk's physical data only
(torque, speed and joint limits; step, scheme, weights and knots from its scales).

``--per-iteration`` instead measures the cost of one IPOPT iteration on RicMonk's
swing-up phase (three links, five-node Lobatto, ``--knots`` knots, physical data
only): a fixed number of iterations from a fixed noise guess, the wall and CPU time
per iteration; CPU time is the number to compare on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from monkeybar_pin import BarLayout, load_scenario, plan_traverse

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "ricmonk.toml"


def _cpu() -> float:
    """CPU time of this process so far [s]."""
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


def per_iteration(knots: int, iterations: int, repeats: int = 3) -> dict[str, object]:
    """The cost of one IPOPT iteration on RicMonk's swing-up phase (physical data only)."""
    from monkeybar_pin import ricmonk_robot
    from monkeybar_pin.errors import PlanningFailed
    from monkeybar_pin.ocp.planning.graph import TraverseSpec, build_graph
    from monkeybar_pin.ocp.planning.guess import seed_guess
    from monkeybar_pin.ocp.planning.phase import build_phase
    from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
    from monkeybar_pin.ocp.transcription.solve import solve_nlp

    # RicMonk's own scales' scheme and step (as its physical data give them), set here so
    # that trees before the scales were derived measure the same phase
    tr = Transcription(scheme="lobatto5", dt_goal=0.02, joint_limits=True, max_speed=12.0)
    spec = TraverseSpec(ricmonk_robot(), BarLayout.equal(0.34, 2), swing_up_knots=knots,
                        transcription=tr)
    phase = build_graph(spec).phases[0]
    t0 = time.perf_counter()
    nlp, block = build_phase(phase, spec.transcription)
    options = SolverOptions(max_iter=iterations)
    rows = []
    for rep in range(repeats + 1):  # the first solve also builds the solver
        seed_guess(nlp, block, "noise", 1)
        wall, cpu = time.perf_counter(), _cpu()
        try:
            _, report = solve_nlp(nlp, options)
            its, solve = report.iterations, report.solve_time
        except PlanningFailed as err:
            its, solve = err.stats["report"]["iterations"], err.stats["report"]["solve_time"]
        if rep == 0:
            build = time.perf_counter() - t0
            continue
        rows.append((its, solve, _cpu() - cpu, time.perf_counter() - wall))
    its = sum(r[0] for r in rows)
    return {"knots": knots, "scheme": spec.transcription.scheme,
            "variables": nlp.n_variables, "constraints": nlp.n_constraints,
            "build_s": build, "iterations": its,
            "wall_ms_per_iteration": 1e3 * sum(r[1] for r in rows) / its,
            "cpu_ms_per_iteration": 1e3 * sum(r[2] for r in rows) / its,
            "load": os.getloadavg()[0]}


def run(bars: int, physical: bool = False) -> dict[str, object]:
    """Plan the traverse once; its numbers (a refusal as its reason and plan)."""
    from monkeybar_pin import TraverseSpec, ricmonk_robot
    from monkeybar_pin.errors import PlanningFailed
    from monkeybar_pin.ocp.transcription.problem import Transcription

    if physical:  # its physical data only: everything else from its scales
        spec = TraverseSpec(ricmonk_robot(), BarLayout.equal(0.34, bars),
                            transcription=Transcription(joint_limits=True, max_speed=12.0))
    else:
        spec = replace(load_scenario(SCENARIO), layout=BarLayout.equal(0.34, bars))
    t0, cpu = time.perf_counter(), _cpu()
    outcome = "verified"
    try:
        traj = plan_traverse(spec)
    except PlanningFailed as err:
        if err.trajectory is None:
            return {"bars": bars, "outcome": f"refused: {err}", "wall_s":
                    time.perf_counter() - t0, "cpu_s": _cpu() - cpu}
        traj, outcome = err.trajectory, f"refused: {err}"
    wall = time.perf_counter() - t0
    return {"bars": bars, "outcome": outcome, "cpu_s": _cpu() - cpu,
            "phases": traj.n_phases, "wall_s": wall,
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
    parser.add_argument("--physical", action="store_true",
                        help="RicMonk's physical data only (no scenario settings)")
    parser.add_argument("--per-iteration", action="store_true",
                        help="measure the cost of one IPOPT iteration of the swing-up phase")
    parser.add_argument("--knots", type=int, default=100, help="knots (with --per-iteration)")
    parser.add_argument("--iterations", type=int, default=30,
                        help="IPOPT iterations per measured solve (with --per-iteration)")
    args = parser.parse_args(argv)
    if args.per_iteration:
        cost = per_iteration(args.knots, args.iterations)
        if args.json:
            print(json.dumps(cost))
            return 0
        print("| phase | variables | constraints | build [s] | iterations | wall [ms/it] | "
              "CPU [ms/it] | load |")
        print("|---|---|---|---|---|---|---|---|")
        print(f"| RicMonk swing-up, {cost['scheme']}, {cost['knots']} knots | "
              f"{cost['variables']} | {cost['constraints']} | {cost['build_s']:.1f} | "
              f"{cost['iterations']} | {cost['wall_ms_per_iteration']:.1f} | "
              f"{cost['cpu_ms_per_iteration']:.1f} | {cost['load']:.1f} |")
        return 0
    row = run(args.bars, args.physical)
    if args.json or "phases" not in row:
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
