"""Wall time of the default ``monkeybar plan``, every output included, and where it goes.

Runs ``monkeybar plan --out <tmp> --quiet`` ``--repeat`` times in a fresh interpreter
and prints the best and median wall time and the best CPU time (user + system of
the command and its drawing worker) [s], with the load average before the runs
(wall times grow with the load of a shared machine; CPU times much less). Then,
in this process, the stages of one run [s]: the command's imports, the plan
(solve and verification), the files (``.npz``, CSV, summary), the plots and the
page. The target is 1.2 s wall on two idle cores.

    python scripts/plan_benchmark.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def command_times(repeat: int) -> tuple[list[float], list[float]]:
    """Wall and CPU time of ``monkeybar plan`` per run [s]."""
    wall, cpu = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "monkeybar_pin", "plan", "--quiet",
                            "--out", str(Path(tmp) / f"run{i}")], check=True)
            wall.append(time.perf_counter() - t0)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return wall, cpu


def stages() -> dict[str, float]:
    """Time of each stage of one plan, in this process [s]."""
    out: dict[str, float] = {}
    t = time.perf_counter()
    from monkeybar_pin.cli import build_parser  # the command's imports
    from monkeybar_pin.io.outputs import summary
    from monkeybar_pin.io.scenario import default_scenario, scenario_from_dict
    from monkeybar_pin.ocp.planning.planner import plan_traverse

    out["import monkeybar_pin.cli"] = time.perf_counter() - t
    build_parser()
    spec = scenario_from_dict(default_scenario())
    t = time.perf_counter()
    traj = plan_traverse(spec)
    out["plan_traverse (solve, verify)"] = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        stage = Path(tmp)
        t = time.perf_counter()
        traj.save(stage / "trajectory.npz")
        traj.to_csv(stage / "trajectory.csv")
        summary(traj, spec)
        out["trajectory.npz, .csv, summary"] = time.perf_counter() - t
        t = time.perf_counter()
        from monkeybar_pin.viz.plots import save_all

        out["import matplotlib (viz.plots)"] = time.perf_counter() - t
        t = time.perf_counter()
        save_all(traj, stage)
        out["three plots"] = time.perf_counter() - t
        t = time.perf_counter()
        from monkeybar_pin.viz.viewer import static_html

        out["import meshcat, pinocchio.visualize"] = time.perf_counter() - t
        t = time.perf_counter()
        static_html(traj, stage / "animation.html")
        out["animation.html"] = time.perf_counter() - t
    return out


def main() -> None:
    """Print both tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of the command")
    args = parser.parse_args()
    load = os.getloadavg()
    subprocess.run([sys.executable, "-m", "monkeybar_pin", "--help"], capture_output=True,
                   check=False)  # warm the file cache
    wall, cpu = command_times(args.repeat)
    print(f"load average before: {load[0]:.2f} (1 min), {os.cpu_count()} cores")
    print(f"{'command':<42} {'wall best':>9} {'median':>7} {'CPU best':>9}  [s]")
    print(f"{'monkeybar plan (default, every output)':<42} {min(wall):9.3f} "
          f"{statistics.median(wall):7.3f} {min(cpu):9.3f}")
    print("stages of one plan in one process [s]:")
    for name, seconds in stages().items():
        print(f"  {name:<40} {seconds:7.3f}")


if __name__ == "__main__":
    main()
