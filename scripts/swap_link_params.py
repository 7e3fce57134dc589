"""Swap link parameters (yourdfpy editing) and compare the plans."""

from __future__ import annotations

import argparse

from monkeybar_pin import BarLayout, TraverseSpec, edit_robot, nominal_robot, plan_traverse


def main(argv: list[str] | None = None) -> int:
    """Plan the nominal robot and a heavier-shoulder variant; print both efforts."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--shoulder-mass", type=float, default=3.0, help="shoulder mass [kg]")
    parser.add_argument("--quick", action="store_true", help="three bars only")
    args = parser.parse_args(argv)
    layout = BarLayout.equal(1.5, 3 if args.quick else 6)
    for label, robot in (("nominal", nominal_robot()),
                         (f"shoulder {args.shoulder_mass} kg",
                          edit_robot(nominal_robot(), masses={"shoulder": args.shoulder_mass}))):
        traj = plan_traverse(TraverseSpec(robot, layout))
        print(f"{label}: effort {traj.stats['total_effort']:.1f} N^2 m^2 s, "
              f"duration {traj.duration:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
