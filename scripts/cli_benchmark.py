"""Wall and CPU time of the default ``monkeybar plan``, every output included.

Runs the README's default command, ``monkeybar plan --out DIR``, in a fresh
interpreter each time and prints, per run, the wall time and the CPU time (user +
system of the command and of its drawing workers) [s], with the load average before
and after the runs (wall times grow with the load of a shared machine; CPU times
much less). Two kinds of run:

* cold: the first run on a machine, with empty cache folders
  (``MONKEYBAR_CACHE_DIR``, ``MPLCONFIGDIR`` and ``PYTHONPYCACHEPREFIX`` pointing at
  a new temporary folder: the generated dynamics, matplotlib's font list and the
  bytecode of every Python module, the dependencies' included, are built again, more
  than on a fresh install);
* warm: the repeated run, with the caches the cold run left.

Python's bytecode cache is on in every run, as in a default Python
(``PYTHONDONTWRITEBYTECODE`` is removed from the runs' environment): without it each
run compiles the package's modules again, about 0.13 s of the command's start.

Every run must exit 0 and write every output (``trajectory.npz``,
``trajectory.csv``, ``summary.json``, the three plots and ``animation.html``) with a
verified summary; a run that does not is reported and fails ``--check``. The target
of issue 25 is a median warm wall time of 1.2 s or less on two cores.

    python scripts/cli_benchmark.py [--repeat 5] [--cold 1] [--markdown docs/cli_benchmark.md]
    python scripts/cli_benchmark.py --check     # exit 1 if the median warm wall exceeds 1.2 s
    python scripts/cli_benchmark.py --against /tmp/old-checkout   # before and after

``--against DIR`` also times the package in the source tree ``DIR`` (``git archive
REV | tar -x -C DIR``; it runs with ``PYTHONPATH=DIR``), each of its runs right
after the same run of this one, so that both see the same load.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

from study_checks import Claim, guard_line, verdict  # scripts/, next to this one

TARGET = 1.2
"""Largest median wall time of the warm default command [s] (issue 25)."""
CHECK = "python scripts/cli_benchmark.py --check"
OUTPUTS = ("trajectory.npz", "trajectory.csv", "summary.json", "plots/joint_angles.png",
           "plots/torque.png", "plots/strobe.png", "animation.html")
"""What the default command writes (docs/file_formats.md)."""


@dataclass(frozen=True)
class Run:
    """One run of the command.

    Attributes:
        kind: ``"cold"`` or ``"warm"``.
        wall: Wall time [s].
        cpu: User + system CPU time of the command and its workers [s].
        ok: Exit 0, every output written, and the summary verified.
        note: Why not, when not ``ok``.
        source: The source tree run (``--against``), "" for this checkout.
    """

    kind: str
    wall: float
    cpu: float
    ok: bool
    note: str = ""
    source: str = ""


def _outputs_ok(out: Path) -> str:
    """"" when every output is there and the summary says verified, else what is wrong."""
    missing = [name for name in OUTPUTS if not (out / name).is_file()]
    if missing:
        return "missing " + ", ".join(missing)
    record = json.loads((out / "summary.json").read_text())
    ver = record.get("verification") or {}
    if not (record.get("success") and ver.get("max_state_error", float("inf"))
            <= ver.get("tolerance", -1.0)):
        return "summary not verified"
    return ""


def _loads_from(source: str) -> bool:
    """Whether ``PYTHONPATH=source`` makes this interpreter import that tree's package."""
    env = {**os.environ, "PYTHONPATH": source}
    out = subprocess.run([sys.executable, "-c", "import monkeybar_pin; print(monkeybar_pin."
                          "__file__)"], capture_output=True, text=True, env=env, cwd=source,
                         check=False).stdout.strip()
    return Path(out).resolve().is_relative_to(Path(source))


def run_once(kind: str, out: Path, cache: Path | None, source: str = "") -> Run:
    """The default command once, in a fresh interpreter (``cache``: its cache folder).

    ``cache`` ``None`` runs it with the user's own cache folder; ``source`` runs the
    package of that source tree instead of this checkout's.
    """
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # Python's own bytecode cache, as installed
    if cache is not None:
        env["MONKEYBAR_CACHE_DIR"] = str(cache)
        env["MPLCONFIGDIR"] = str(cache / "matplotlib")  # its font list, built on first use
        env["PYTHONPYCACHEPREFIX"] = str(cache / "pycache")  # every module compiled anew
    if source:
        env["PYTHONPATH"] = os.pathsep.join([source, *filter(None, [env.get("PYTHONPATH")])])
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "monkeybar_pin", "plan", "--out", str(out)],
                          capture_output=True, text=True, env=env, check=False,
                          cwd=out.parent)  # not a checkout: ``-m`` puts the folder first
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    note = (f"exit {proc.returncode}: {proc.stderr.strip()[-200:]}" if proc.returncode
            else _outputs_ok(out))
    return Run(kind, wall, cpu, not note, note, source)


def measure(repeat: int, cold: int, sources: tuple[str, ...] = ("",)) -> list[Run]:
    """``cold`` runs each with a new empty cache, then ``repeat`` warm runs on one cache.

    Args:
        repeat: Warm runs.
        cold: Cold runs (each on its own new cache folder; the last one's cache is the
            warm runs' cache; without a cold run, the user's own cache, filled first).
        sources: The source trees to run, one after the other in each run ("" this
            checkout).
    """
    runs: list[Run] = []
    with tempfile.TemporaryDirectory(prefix="mbp-cli-bench-") as tmp:
        root = Path(tmp)
        for n, src in enumerate(sources):
            if not cold:
                run_once("warm", root / f"prime{n}", None, src)
        caches: dict[str, Path | None] = dict.fromkeys(sources)
        for i in range(cold):
            for n, src in enumerate(sources):
                caches[src] = root / f"cache{n}_{i}"
                runs.append(run_once("cold", root / f"cold{n}_{i}", caches[src], src))
        for i in range(repeat):
            for n, src in enumerate(sources):
                runs.append(run_once("warm", root / f"warm{n}_{i}", caches[src], src))
    return runs


def table(runs: list[Run]) -> list[str]:
    """Markdown table: per kind (and source), runs, wall best / median / worst, CPU median [s]."""
    rows = ["| runs | count | wall best [s] | wall median [s] | wall worst [s] | "
            "CPU median [s] | every output, verified |", "|---|---|---|---|---|---|---|"]
    sources = list(dict.fromkeys(r.source for r in runs))
    for kind, src in [(k, s) for k in ("cold", "warm") for s in sources]:
        sel = [r for r in runs if r.kind == kind and r.source == src]
        if not sel:
            continue
        wall = [r.wall for r in sel]
        name = kind + (f" ({src})" if src else "")
        rows.append(f"| {name} | {len(sel)} | {min(wall):.2f} | {statistics.median(wall):.2f} | "
                    f"{max(wall):.2f} | {statistics.median(r.cpu for r in sel):.2f} | "
                    f"{sum(r.ok for r in sel)} of {len(sel)} |")
    return rows


def claims(runs: list[Run], target: float = TARGET) -> list[Claim]:
    """The report's claims: every run complete and verified; the median warm wall <= target."""
    runs = [r for r in runs if not r.source]  # this checkout's
    warm = [r.wall for r in runs if r.kind == "warm"]
    bad = [r for r in runs if not r.ok]
    out = [Claim(f"every run exits 0 and writes every output, verified: "
                 f"{len(runs) - len(bad)} of {len(runs)}"
                 + (f" ({bad[0].note})" if bad else ""), bool(runs) and not bad)]
    if warm:
        med = statistics.median(warm)
        out.append(Claim(f"median wall time of the warm default command {med:.2f} s <= "
                         f"{target:g} s", med <= target))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run, print the runs and the table; write the report; check the claims."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="warm runs (default 5)")
    parser.add_argument("--cold", type=int, default=1,
                        help="cold runs, each with a new empty cache (default 1)")
    parser.add_argument("--against", metavar="DIR", default="",
                        help="also time the package in this source tree (before and after)")
    parser.add_argument("--label", default="",
                        help="the name of --against's tree in the report (e.g. its commit)")
    parser.add_argument("--markdown", type=Path, default=None, help="write the report here")
    parser.add_argument("--check", action="store_true",
                        help=f"exit 1 unless the median warm wall is <= {TARGET:g} s and every "
                        "run is complete")
    args = parser.parse_args(argv)
    if args.repeat < 1 or args.cold < 0:
        parser.error("--repeat must be >= 1 and --cold >= 0")
    load0 = os.getloadavg()
    subprocess.run([sys.executable, "-m", "monkeybar_pin", "--help"], capture_output=True,
                   check=False)  # the interpreter and the package in the file cache
    against = str(Path(args.against).resolve()) if args.against else ""
    if against and not _loads_from(against):
        parser.error(f"--against {against}: python does not import monkeybar_pin from it "
                     "(an editable install's finder comes before PYTHONPATH); use a virtual "
                     "environment whose monkeybar_pin is a plain path entry")
    runs = measure(args.repeat, args.cold, ("", against) if against else ("",))
    if against and args.label:
        runs = [replace(r, source=args.label) if r.source else r for r in runs]
    load1 = os.getloadavg()
    print(f"load average (1, 5, 15 min): before {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, "
          f"after {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}; {os.cpu_count()} cores")
    for r in runs:
        print(f"  {r.kind:<5} wall {r.wall:6.3f} s  CPU {r.cpu:6.3f} s"
              + (f"  ({r.source})" if r.source else "")
              + ("" if r.ok else f"  NOT OK: {r.note}"))
    rows = table(runs)
    print("\n".join(rows))
    if args.markdown is not None:
        text = ["# Time of the default `monkeybar plan`", "",
                "Generated by `python scripts/cli_benchmark.py --markdown docs/cli_benchmark.md"
                + (f" --against DIR --label '{args.label}'" if against else "")
                + f" --repeat {args.repeat} --cold {args.cold}`; do not edit by hand. Method: "
                "the script's docstring" + (f"; `DIR` holds the package at "
                f"{args.label or 'another revision'} (`git archive REV | tar -x -C DIR`), "
                "each of its runs right after the same run of this checkout" if against
                else "") + ".", "",
                "The README's default command, `monkeybar plan --out DIR` (the default "
                "traverse: nominal robot, dead hang, 6 bars 1.5 m apart; every output "
                "written: trajectory, CSV, summary, three plots, the animation page), each "
                "run in a fresh interpreter, with Python's bytecode cache on as in a "
                "default Python. Cold: the first run on a machine (empty cache folders: the "
                "generated dynamics, matplotlib's font list and every module's bytecode are "
                "built again); warm: the repeated run. CPU is the command's and its "
                f"drawing workers' user + system time. {os.cpu_count()} cores; load "
                f"average {load0[0]:.2f} before the runs and {load1[0]:.2f} after "
                "(other work on the machine lengthens the wall times).", "", *rows, "",
                "Claims, as measured here:", "",
                *(f"- {'holds' if c.holds else 'does not hold'}: {c.text}"
                  for c in claims(runs)), "",
                guard_line(CHECK) + f" The claims: every run writes every output, "
                f"verified, and the median warm wall time is at most {TARGET:g} s.", ""]
        args.markdown.write_text("\n".join(text))
    return verdict(claims(runs)) if args.check else 0


if __name__ == "__main__":
    sys.exit(main())
