"""Plan a short traverse and play it in a live MeshCat session."""

from __future__ import annotations

import argparse
import time

from monkeybar_pin import BarLayout, TraverseSpec, nominal_robot, plan_traverse


def main(argv: list[str] | None = None) -> int:
    """Open a MeshCat server, load the plan, play it (``--quick``: load and close)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="load, then shut down")
    args = parser.parse_args(argv)
    traj = plan_traverse(TraverseSpec(nominal_robot(), BarLayout.equal(1.5, 3)))
    from monkeybar_pin.viz.viewer import TrajectoryViewer

    with TrajectoryViewer(traj) as viewer:
        print(f"MeshCat at {viewer.url}")
        viewer.set_animation(play=not args.quick, loop=not args.quick)
        try:
            while not args.quick:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
