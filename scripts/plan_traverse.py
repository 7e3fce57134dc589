"""Plan a multi-bar traverse from Python and save it with its plots."""

from __future__ import annotations

import argparse
from pathlib import Path

from monkeybar_pin import BarLayout, TraverseSpec, nominal_robot, plan_traverse


def main(argv: list[str] | None = None) -> int:
    """Plan, print the summary, save trajectory and plots."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("out/script"), help="output folder")
    parser.add_argument("--spacing", type=float, default=1.5, help="bar spacing [m]")
    parser.add_argument("--quick", action="store_true", help="three bars only")
    args = parser.parse_args(argv)
    layout = BarLayout.equal(args.spacing, 3 if args.quick else 6)
    traj = plan_traverse(TraverseSpec(nominal_robot(), layout))
    print(f"{traj.n_phases} phases, {traj.duration:.2f} s, effort "
          f"{traj.stats['total_effort']:.1f} N^2 m^2 s, verified error "
          f"{traj.verification['max_state_error']:.1e}")
    traj.save(args.out / "trajectory.npz")
    from monkeybar_pin.viz.plots import save_all

    save_all(traj, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
