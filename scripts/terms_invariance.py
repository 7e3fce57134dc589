"""Plans without user terms are unchanged: this tree against an earlier one, same run.

Plans the paper's nine 6-bar traverses (``scripts/paper/cases.py``) with the code of
this tree and with the code of ``--base`` (a checkout of an earlier commit, e.g.
``git worktree add /tmp/base <commit>`` or ``git archive <commit> | tar -x -C /tmp/base``),
each in its own process, and compares every knot array bit for bit. With
``--benchmark`` it also runs ``scripts/benchmark.py --quick`` of both trees one after
the other and compares the summed wall times. Prints Markdown.

    python scripts/terms_invariance.py --base /tmp/base [--benchmark]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
_PLAN = """
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[2])
from paper.cases import traverse_cases
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.planner import plan_traverse
arrays, times = {}, {}
for name, (robot, layout) in traverse_cases().items():
    t0 = time.perf_counter()
    traj = plan_traverse(TraverseSpec(robot, layout))
    times[name] = time.perf_counter() - t0
    for key in ("time", "q", "v", "tau", "tau_mid"):
        arrays[f"{name}/{key}"] = getattr(traj, key)
np.savez(sys.argv[1], **arrays)
print(json.dumps(times))
"""


def _run(tree: Path, args: list[str]) -> str:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, *args], env=env, cwd=tempfile.gettempdir(),
                         capture_output=True, text=True, check=True)
    return out.stdout


def _walls(text: str) -> float:
    return sum(float(m) for m in re.findall(r"wall\s+([0-9.]+) ms", text))


def main() -> None:
    """Compare the trees and print the report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, required=True, help="the earlier tree")
    parser.add_argument("--benchmark", action="store_true",
                        help="also compare scripts/benchmark.py --quick")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        files, times = {}, {}
        for label, tree in (("base", args.base.resolve()), ("this", ROOT)):
            files[label] = Path(tmp) / f"{label}.npz"
            times[label] = json.loads(_run(tree, ["-c", _PLAN, str(files[label]),
                                                  str(tree / "scripts")]).splitlines()[-1])
        a, b = np.load(files["base"]), np.load(files["this"])
        differ = [k for k in a.files if a[k].shape != b[k].shape
                  or not np.array_equal(a[k], b[k], equal_nan=True)]
    lines = ["| traverse | base [s] | this [s] |", "| --- | --- | --- |"]
    lines += [f"| {n} | {times['base'][n]:.2f} | {times['this'][n]:.2f} |" for n in times["base"]]
    lines += ["", f"{len(a.files)} knot arrays compared, {len(differ)} differ"
              + (f": {', '.join(differ)}" if differ else " (bit for bit identical).")]
    if args.benchmark:
        walls = {label: _walls(_run(tree, [str(tree / "scripts" / "benchmark.py"), "--quick"]))
                 for label, tree in (("base", args.base.resolve()), ("this", ROOT))}
        lines += ["", f"`scripts/benchmark.py --quick`, summed wall times: base "
                  f"{walls['base'] / 1e3:.1f} s, this {walls['this'] / 1e3:.1f} s "
                  f"(ratio {walls['this'] / walls['base']:.2f})."]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
