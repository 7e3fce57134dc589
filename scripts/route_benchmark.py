"""Route search on a large seeded field: 25 bars, start to goal, planned and verified.

Builds ``seeded_field(robot, 25, seed, spacing=0.6, band=0.5)`` for the nominal robot
(or ``--urdf``), chooses the route (:func:`monkeybar_pin.ocp.planning.route.plan_route`) and
plans it as one traverse, and prints the numbers: feasible steps, phases planned for
the search (cache misses) and answered from the cache, the search, plan and total wall
times, and the verification. Run it alone on the machine (one solver process).

    python scripts/route_benchmark.py                 # 25 bars, seed 0
    python scripts/route_benchmark.py --bars 12 --seed 3
    python scripts/route_benchmark.py --limit 60      # exit 1 above 60 s total wall
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from monkeybar_pin.ocp.planning.field import seeded_field
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.route import STEP_KINDS, feasible_steps, plan_route
from monkeybar_pin.robot.model import load_robot, nominal_robot


def main(argv: list[str] | None = None) -> int:
    """Plan the field; print the numbers; exit 1 if ``--limit`` is exceeded or unverified."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bars", type=int, default=25)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--spacing", type=float, default=0.6, help="in reaches")
    parser.add_argument("--band", type=float, default=0.5, help="in reaches")
    parser.add_argument("--urdf", help="robot (default: robots/brachiator.urdf)")
    parser.add_argument("--limit", type=float, help="exit 1 above this total wall time [s]")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    robot = load_robot(args.urdf) if args.urdf else nominal_robot()
    field = seeded_field(robot, args.bars, args.seed, spacing=args.spacing, band=args.band)
    steps = sum(len(v) for v in feasible_steps(robot, field, (STEP_KINDS["swing"],)).values())
    spec = TraverseSpec(robot, BarLayout((field.bars[field.start], field.bars[field.goal])))
    planned = plan_route(field, spec)
    wall = time.perf_counter() - t0
    ver = planned.trajectory.verification
    print(f"robot {robot.name} (reach {robot.reach:.3g} m), {len(field)} bars, seed {args.seed}, "
          f"{os.cpu_count()} cores")
    print(f"feasible steps (directed)   {steps}")
    print(f"route                        {' -> '.join(map(str, planned.route.bars))} "
          f"({len(planned.route.bars) - 1} phases)")
    print(f"phases planned for search   {planned.primitives} (cache hits {planned.hits})")
    print(f"search wall [s]              {planned.search_time:.1f}")
    print(f"route plan wall [s]          {planned.plan_time:.1f}")
    print(f"total wall [s]               {wall:.1f}")
    print(f"summed phase cost            {planned.route.cost:.3f}")
    print(f"route plan cost              {planned.cost:.3f}")
    print(f"verified                     {ver['verified']} (max state error "
          f"{ver['max_state_error']:.2e}, tolerance {ver['tolerance']:g})")
    ok = bool(ver["verified"]) and (args.limit is None or wall <= args.limit)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
