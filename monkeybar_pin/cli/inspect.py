"""``monkeybar view``, ``verify`` and ``robot``: look at a saved plan or a robot."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from monkeybar_pin.cli._common import (
    EXIT_OK,
    EXIT_UNVERIFIED,
    add_robot_options,
    load_trajectory,
    robot_options,
)
from monkeybar_pin.errors import ScenarioError
from monkeybar_pin.io.outputs import write_text_atomic
from monkeybar_pin.io.scenario import load_options
from monkeybar_pin.ocp.verify import verify_trajectory
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import load_robot

STATE_TOL = 1e-2  #: Verification bound on the re-integrated state error [rad, rad/s].
HAND_TOL = 1e-6  #: Verification bound on the final hand-to-bar distance [m].
_SET_TABLES = {"mass": "masses", "inertia": "inertias", "length": "arm_lengths",
               "effort": "efforts"}


def add_parsers(sub: Any) -> None:
    """The ``view``, ``verify`` and ``robot`` subcommands."""
    view = sub.add_parser("view", help="show a saved trajectory in MeshCat")
    view.add_argument("trajectory", help="trajectory .npz")
    view.add_argument("--html", help="write a self-contained HTML file instead")
    view.set_defaults(func=view_cmd)

    verify = sub.add_parser("verify", help="re-integrate a saved trajectory phase by phase")
    verify.add_argument("trajectory", help="trajectory .npz")
    verify.set_defaults(func=verify_cmd)

    robot = sub.add_parser("robot", help="inspect (and edit) a robot URDF")
    robot.add_argument("urdf", help="URDF file")
    robot.add_argument("--set", action="append", metavar="NAME.ATTR=VALUE",
                       help="edit: link.mass, link.inertia, link.length, joint.effort")
    robot.add_argument("--out", help="write the (edited) URDF here")
    add_robot_options(robot.add_argument_group("load_robot options (as in plan and [robot])"))
    robot.set_defaults(func=robot_cmd)


def view_cmd(args: argparse.Namespace) -> int:
    """Serve the plan in MeshCat until Ctrl-C, or write a self-contained HTML page."""
    traj = load_trajectory(args.trajectory)
    from monkeybar_pin.viz.viewer import TrajectoryViewer, static_html  # meshcat loads here

    if args.html:
        print(static_html(traj, args.html))
        return EXIT_OK
    with TrajectoryViewer(traj) as viewer:
        print(f"MeshCat viewer at {viewer.url} (Ctrl-C to stop)", flush=True)
        try:
            while True:
                viewer.play()
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return EXIT_OK


def verify_cmd(args: argparse.Namespace) -> int:
    """Re-integrate every phase; exit 1 if one misses the state or hand bound."""
    traj = load_trajectory(args.trajectory)
    ok = True
    for p, rep in enumerate(verify_trajectory(traj)):
        good = rep.max_state_error < STATE_TOL and rep.hand_error < HAND_TOL
        ok &= good
        grip, target = (int(i) for i in traj.phase_bars[p])
        print(f"phase {p}: bar {grip} -> {target}  state error {rep.max_state_error:.2e}  "
              f"hand error {rep.hand_error:.2e} m  torque margin {rep.torque_margin:.3f} N m  "
              f"{'ok' if good else 'FAILED'}")
    print("verified" if ok else
          f"NOT verified (bounds: state error < {STATE_TOL:g}, hand error < {HAND_TOL:g} m)")
    return EXIT_OK if ok else EXIT_UNVERIFIED


def parse_sets(items: Sequence[str]) -> dict[str, dict[str, float]]:
    """``NAME.ATTR=VALUE`` edits as :func:`~monkeybar_pin.robot.editing.edit_robot` tables.

    Raises:
        ScenarioError: A malformed item, an unknown attribute or a non-number.
    """
    edits: dict[str, dict[str, float]] = {}
    for item in items:
        target, sep, value = item.partition("=")
        name, dot, attr = target.rpartition(".")
        if not sep or not dot or not name:
            raise ScenarioError(f"--set expects NAME.ATTR=VALUE, got {item!r}")
        if attr not in _SET_TABLES:
            raise ScenarioError(f"--set {item!r}: unknown attribute {attr!r}; "
                                f"allowed: {', '.join(_SET_TABLES)}")
        try:
            number = float(value)
        except ValueError as err:
            raise ScenarioError(f"--set {item!r}: {value!r} is not a number") from err
        table = edits.setdefault(_SET_TABLES[attr], {})
        if name in table:
            raise ScenarioError(f"--set {name}.{attr} is given twice; give it once")
        table[name] = number
    return edits


def robot_cmd(args: argparse.Namespace) -> int:
    """Print the robot's joints, links, lengths and reach; optionally write it edited."""
    robot = load_robot(args.urdf, **load_options(robot_options(args)))
    edits = parse_sets(args.set or [])
    if edits:
        robot = edit_robot(robot, **edits)
    m = robot.model
    print(f"robot {robot.name}: {robot.nq} joints, {robot.nu} actuated")
    print(f"plane: normal {np.round(robot.plane.normal, 6).tolist()}, "
          f"horizontal {np.round(robot.plane.horizontal, 6).tolist()}")
    print(f"grip joint {robot.grip_joint} (hand {robot.grip_frame}), "
          f"free hand {robot.free_hand_frame}")
    limits = dict(zip(robot.actuated_joints, np.asarray(robot.torque_limits).tolist(),
                      strict=True))
    for j in robot.chain_joints:
        jid = m.getJointId(j)
        idx = m.joints[jid].idx_q
        lo, hi = m.lowerPositionLimit[idx], m.upperPositionLimit[idx]
        kind = f"actuated, effort {limits[j]:g} N m" if j in limits else "passive"
        print(f"  joint {j}: {kind}, position [{lo:.4g}, {hi:.4g}] rad")
    for name, mass in robot.masses.items():
        print(f"  link {name}: mass {mass:g} kg")
    for name, length in robot.link_lengths.items():
        print(f"  arm {name}: length {length:.4f} m")
    print(f"reach {robot.reach:.4f} m")
    if args.out:
        write_text_atomic(Path(args.out), robot.urdf)
        print(f"wrote {args.out}")
    return EXIT_OK
