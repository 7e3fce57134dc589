"""Print the mass matrix and bias of the nominal brachiator at a few states.

The dynamics come from robots/brachiator.urdf through Pinocchio's algorithms on
CasADi symbols (the compiled bridge); nothing is derived by hand.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from monkeybar_pin.robot.dynamics import dynamics_of
from monkeybar_pin.robot.model import load_robot, nominal_robot


def main(argv: list[str] | None = None) -> int:
    """Load a robot and print M(q), b(q, v) at a few states."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("urdf", nargs="?", help="URDF file (default: the nominal robot)")
    args = parser.parse_args(argv)

    start = time.perf_counter()
    robot = load_robot(args.urdf) if args.urdf else nominal_robot()
    sym = dynamics_of(robot)
    elapsed = time.perf_counter() - start
    print(f"robot {robot.name!r}: grip joint {robot.grip_joint!r}, actuated "
          f"{', '.join(robot.actuated_joints)}, torque limits {robot.torque_limits} N m, "
          f"reach {robot.reach:.3f} m (loaded with symbolic dynamics in {elapsed:.2f} s)")
    np.set_printoptions(precision=4, suppress=True)
    states = {
        "dead hang": (np.zeros(sym.nq), np.zeros(sym.nv)),
        "arm1 at 45 deg, shoulder bent 90 deg": (np.array([np.pi / 4, np.pi / 2]),
                                                 np.zeros(sym.nv)),
        "swinging": (np.array([0.5, -0.3]), np.array([1.0, -2.0])),
    }
    for label, (q, v) in states.items():
        print(f"\n{label}: q = {q} rad, v = {v} rad/s")
        print("M(q) [kg m^2] =\n", np.array(sym.M(q)))
        print("b(q, v) [N m] =", np.array(sym.b(q, v)).ravel())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
