"""``monkeybar export``: a saved plan at a fixed rate, as CSV or JSON, for a real robot."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from monkeybar_pin.cli._common import EXIT_OK, load_trajectory
from monkeybar_pin.errors import ScenarioError


def add_parser(sub: Any) -> None:
    """The ``export`` subcommand."""
    export = sub.add_parser(
        "export", help="write a saved plan at a fixed rate (time, joint positions, velocities, "
        "feed-forward torques, TVLQR gains) as CSV or JSON",
        description="Sample the plan every 1/RATE s with its own interpolant. Angles are the "
        "source URDF's coordinates with the plane of motion as the world; each row names the "
        "hand that grips (see docs/file_formats.md).")
    export.add_argument("trajectory", help="trajectory .npz")
    export.add_argument("--rate", type=float, default=500.0,
                        help="samples per second (default 500)")
    export.add_argument("--out", required=True, help="output file, .csv or .json")
    export.add_argument("--no-gains", dest="gains", action="store_false",
                        help="leave out the TVLQR gains (no Riccati sweep)")
    export.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the export; print its path and size."""
    if not (math.isfinite(args.rate) and args.rate > 0.0):
        raise ScenarioError(f"--rate must be a positive number of samples per second, "
                            f"got {args.rate:g}")
    out = Path(args.out)
    if out.suffix.lower() not in (".csv", ".json"):
        raise ScenarioError(f"--out must end in .csv or .json, got {args.out!r}")
    if out.is_dir():
        raise ScenarioError(f"--out {args.out!r} is a directory; give a .csv or .json file")
    traj = load_trajectory(args.trajectory)
    from monkeybar_pin.tracking.export import export_plan

    plan = export_plan(traj, args.rate, gains=args.gains)
    plan.write(out)
    print(f"wrote {out}: {len(plan.time)} samples at {args.rate:g} Hz, joints "
          f"{', '.join(plan.joints)}, actuated {', '.join(plan.actuated)}"
          f"{', with TVLQR gains' if plan.gains is not None else ''}")
    return EXIT_OK
