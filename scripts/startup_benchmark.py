"""Start-up time of the ``monkeybar`` command: ``--help`` and an error path.

Runs each command ``--repeat`` times in a fresh interpreter and prints the best
and median wall time and the best CPU time (user + system) [s], and the import
time of ``monkeybar_pin.cli`` reported by ``python -X importtime`` (cumulative,
[s]). The target for an error path is 0.3 s; wall times depend on the machine's
load, CPU times much less.

    python scripts/startup_benchmark.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import re
import resource
import statistics
import subprocess
import sys
import time

COMMANDS = {"monkeybar --help": ["--help"],
            "monkeybar plan missing.toml (exit 2)": ["plan", "missing.toml"],
            "monkeybar verify missing.npz (exit 2)": ["verify", "missing.npz"]}


def times(argv: list[str], repeat: int) -> tuple[list[float], list[float]]:
    """Wall and CPU (user + system) time of ``python ARGV`` per run [s]."""
    wall, cpu = [], []
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *argv], capture_output=True, check=False)
        wall.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return wall, cpu


def import_time() -> float:
    """Cumulative import time of ``monkeybar_pin`` from ``-X importtime`` [s]."""
    err = subprocess.run([sys.executable, "-X", "importtime", "-c", "import monkeybar_pin.cli"],
                         capture_output=True, text=True, check=True).stderr
    times = [int(m.group(1)) for m in re.finditer(r"\|\s*(\d+) \|\s+monkeybar_pin(?:\.cli)?$", err,
                                                   re.MULTILINE)]
    return max(times) / 1e6


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs per command")
    args = parser.parse_args()
    times(["-m", "monkeybar_pin", "--help"], 1)  # warm the file cache
    rows = {name: ["-m", "monkeybar_pin", *argv] for name, argv in COMMANDS.items()}
    rows |= {"python -c pass (interpreter alone)": ["-c", "pass"],
             "import numpy, casadi, pinocchio": ["-c", "import numpy, casadi, pinocchio"]}
    print(f"{'command':<40} {'wall best':>9} {'median':>7} {'CPU best':>9}  [s]")
    for name, argv in rows.items():
        wall, cpu = times(argv, args.repeat)
        print(f"{name:<40} {min(wall):9.3f} {statistics.median(wall):7.3f} {min(cpu):9.3f}")
    print(f"import monkeybar_pin.cli (-X importtime): {import_time():.3f} s")


if __name__ == "__main__":
    main()
