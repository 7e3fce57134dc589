"""``monkeybar sweep``: plan every case of a design sweep, resumably, in parallel if asked."""

from __future__ import annotations

import argparse
from collections import Counter
from typing import Any

from monkeybar_pin.cli._common import EXIT_OK, EXIT_UNVERIFIED
from monkeybar_pin.cli._interrupt import default_termination
from monkeybar_pin.errors import ScenarioError


def add_parser(sub: Any) -> None:
    """The ``sweep`` subcommand."""
    cmd = sub.add_parser("sweep", help="plan a design sweep (link parameters x layouts x "
                         "catch): results table (CSV, Parquet), heat map and success map")
    cmd.add_argument("sweep_file", help="sweep TOML (a scenario plus a [sweep] table)")
    cmd.add_argument("--out", required=True, help="output directory (re-runs resume in it)")
    par = cmd.add_mutually_exclusive_group()
    par.add_argument("--workers", type=int, default=0,
                     help="plan on a local Dask cluster of N processes (default 0: this process)")
    par.add_argument("--scheduler", metavar="ADDRESS",
                     help="plan on a running Dask scheduler, e.g. tcp://10.0.0.5:8786")
    cmd.add_argument("--metric", default="effort",
                     help="column of the heat map (default effort)")
    cmd.add_argument("--axes", metavar="X,Y", help="the two parameters of the maps "
                     "(default: the first two swept)")
    cmd.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    cmd.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the sweep; once every case has its row, exit 0 if every case is ``"ok"``, else 1."""
    from monkeybar_pin.design.runner import sweep  # Dask and Arrow load only for a sweep
    from monkeybar_pin.design.sweep_file import load_sweep

    spec = load_sweep(args.sweep_file)
    if args.workers < 0:
        raise ScenarioError(f"--workers must be >= 0, got {args.workers}")
    axes = None
    if args.axes:
        parts = [a.strip() for a in args.axes.split(",")]
        if len(parts) != 2:
            raise ScenarioError(f"--axes takes two comma-separated columns, got {args.axes!r}")
        axes = (parts[0], parts[1])
    with default_termination():  # a local cluster's processes stay killable
        rows = sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                     progress=not args.quiet, metric=args.metric, axes=axes)
    if not args.quiet:
        counts = Counter(r["status"] for r in rows)
        print(f"{len(rows)} cases: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
              + f"; results in {args.out}/results.csv and results.parquet")
    return EXIT_OK if all(r["status"] == "ok" for r in rows) else EXIT_UNVERIFIED
