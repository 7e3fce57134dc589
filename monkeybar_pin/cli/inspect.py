"""``monkeybar view``, ``verify`` and ``robot``: look at a saved plan or a robot."""

from __future__ import annotations

import argparse
import signal
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from monkeybar_pin._xml import indented
from monkeybar_pin.cli._common import (
    EXIT_OK,
    EXIT_UNVERIFIED,
    add_robot_options,
    load_trajectory,
    robot_options,
)
from monkeybar_pin.cli._interrupt import consume
from monkeybar_pin.errors import ScenarioError
from monkeybar_pin.io.outputs import write_text_atomic
from monkeybar_pin.io.scenario import load_options
from monkeybar_pin.ocp.planning.flight_assemble import phase_kinds, release_tension
from monkeybar_pin.ocp.result.verify import DEFAULT_TOLERANCE, judge, verify_trajectory
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import Robot, load_robot
from monkeybar_pin.robot.urdf import parse_urdf

_SET_TABLES = {"mass": "masses", "inertia": "inertias", "length": "arm_lengths",
               "effort": "efforts"}


def add_parsers(sub: Any) -> None:
    """The ``view``, ``verify`` and ``robot`` subcommands."""
    view = sub.add_parser("view", help="show a saved trajectory in MeshCat")
    view.add_argument("trajectory", help="trajectory .npz")
    view.add_argument("--html", help="write a self-contained HTML file instead")
    view.add_argument("--host", default="127.0.0.1",
                      help="address the page is served on (default 127.0.0.1: this machine "
                      "only; 0.0.0.0: every interface)")
    view.add_argument("--port", type=int, default=None,
                      help="web port (default: the first free one from 7000)")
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


class _Stop(Exception):
    """SIGTERM or SIGHUP reached ``view``."""


@contextmanager
def _stopped_by_signals() -> Iterator[None]:
    """Turn SIGTERM and SIGHUP into :class:`_Stop` in the block (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: object) -> None:
        raise _Stop(signal.Signals(signum).name)

    old = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def view_cmd(args: argparse.Namespace) -> int:
    """Serve the plan in MeshCat until Ctrl-C, SIGTERM or SIGHUP, or write an HTML page.

    The server ends with the command, however it is stopped.
    """
    if args.port is not None and not 0 < args.port < 65536:
        raise ScenarioError(f"--port must be in 1..65535, got {args.port}")
    traj = load_trajectory(args.trajectory)
    from monkeybar_pin.viz.viewer import TrajectoryViewer, static_html  # meshcat loads here

    if args.html:
        print(static_html(traj, args.html))
        return EXIT_OK
    with _stopped_by_signals(), TrajectoryViewer(traj, host=args.host,
                                                 port=args.port) as viewer:
        print(f"MeshCat viewer at {viewer.url} (Ctrl-C to stop)", flush=True)
        try:
            while True:
                viewer.play()
                time.sleep(1.0)
        except (KeyboardInterrupt, _Stop):
            consume()  # stopping the viewer is how it ends: clean up (on leaving), exit 0
    return EXIT_OK


def verify_cmd(args: argparse.Namespace) -> int:
    """Re-integrate every phase; exit 1 if one misses the plan's own tolerances.

    The state tolerance is the one the plan was held to (recorded in the file; the
    default :data:`~monkeybar_pin.ocp.result.verify.DEFAULT_TOLERANCE` for files that
    predate it), so ``plan`` and ``verify`` agree on every file.
    """
    traj = load_trajectory(args.trajectory)
    tol = float(traj.verification.get("tolerance", DEFAULT_TOLERANCE))
    reports = verify_trajectory(traj)
    bars = [(int(b[0]), int(b[1])) for b in traj.phase_bars]
    verdict = judge(reports, tol, traj.robot().reach, bars)
    for p, rep in enumerate(reports):
        good = rep.max_state_error <= tol and rep.hand_error <= verdict.hand_tolerance
        grip, target = bars[p]
        print(f"phase {p}: bar {grip} -> {target}  state error {rep.max_state_error:.2e}  "
              f"hand error {rep.hand_error:.2e} m  torque margin {rep.torque_margin:.3f} N m  "
              f"{'ok' if good else 'FAILED'}")
    verified, message = verdict.verified, verdict.message
    if "flight" in phase_kinds(traj):  # a release must pull on the bar up to the release
        least = release_tension(traj)
        print(f"arm tension before each release >= {least:.3g} N")
        if not least >= 0.0:
            verified = False
            message = "; ".join(m for m in (message, f"the hand pushes on the bar before a "
                                            f"release (arm tension {least:.3g} N)") if m)
    print(f"verified (state error <= {tol:g}, hand error <= {verdict.hand_tolerance:.3g} m)"
          if verified else f"NOT verified: {message}")
    return EXIT_OK if verified else EXIT_UNVERIFIED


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


def arm_lines(robot: Robot) -> list[str]:
    """One line per arm: its length and the moving body it carries (fixed links merged).

    Each moving joint's body is the child link with everything welded to it (a point
    mass at the hand, a motor at the shoulder): its mass [kg], the distance of its
    centre of mass from the joint [m], and its inertia about the plane normal at the
    centre of mass and at the joint [kg m^2], as the dynamics use them.
    """
    m = robot.model
    data = m.createData()
    pin.forwardKinematics(m, data, np.zeros(robot.nq))
    tree = parse_urdf(robot.urdf)
    out = []
    lengths = robot.link_lengths
    for j in robot.chain_joints:
        jid = m.getJointId(j)
        body = m.inertias[jid]
        n = data.oMi[jid].rotation.T @ robot.plane.normal  # plane normal, joint frame
        c = np.asarray(body.lever)
        d = float(np.linalg.norm(c - (c @ n) * n))
        i_com = float(n @ np.asarray(body.inertia) @ n)
        child = tree.joints[j].child
        welded = [f.name for f in m.frames if f.parentJoint == jid and f.name != child
                  and f.type == pin.FrameType.BODY]
        parts = f" + {', '.join(welded)}" if welded else ""
        length = f"length {lengths[child]:.4f} m, " if child in lengths else ""
        out.append(f"arm {child}: {length}body ({child}{parts}) mass {body.mass:.4g} kg, "
                   f"centre of mass {d:.4f} m from joint {j}, inertia about the plane "
                   f"normal {i_com:.4g} kg m^2 at the centre of mass, "
                   f"{i_com + body.mass * d * d:.4g} kg m^2 at the joint")
    return out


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
    links = parse_urdf(robot.urdf).links
    for name, link in links.items():
        diag = ", ".join(f"{x:.4g}" for x in np.diag(link.inertia))
        print(f"  link {name}: mass {link.mass:.4g} kg, inertia diagonal [{diag}] kg m^2 "
              "(about its centre of mass, inertial frame)")
    for line in arm_lines(robot):
        print(f"  {line}")
    print(f"reach {robot.reach:.4f} m")
    if args.out:
        write_text_atomic(Path(args.out), indented(robot.urdf))
        print(f"wrote {args.out}")
    return EXIT_OK
