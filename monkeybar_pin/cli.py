"""The ``monkeybar`` command line: plan, view, verify a traverse, inspect a robot.

Exit codes: 0 success, 1 verification failed (``verify``; ``track``: TVLQR
misses a bar on the exact model), 2 bad input (one line on stderr), 3 planning
failed (``plan``; the summary and the last iterate are still written).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from monkeybar_pin.errors import MonkeybarError, PlanningFailed, ScenarioError

EXIT_OK, EXIT_UNVERIFIED, EXIT_BAD_INPUT, EXIT_FAILED = 0, 1, 2, 3
STATE_TOL = 1e-2  #: Verification bound on the re-integrated state error [rad, rad/s].
HAND_TOL = 1e-6  #: Verification bound on the final hand-to-bar distance [m].


class _UsageError(Exception):
    """argparse error, raised instead of exiting so main() can map it to exit 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(f"{self.prog}: {message}")


def _floats(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError as err:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}") from err


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return str(obj)


def _write_json(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(data), indent=2) + "\n")


# --- plan ------------------------------------------------------------------------


def _scenario_dict(args: argparse.Namespace) -> tuple[dict[str, Any], Path]:
    """The scenario dictionary with the command-line overrides applied."""
    from monkeybar_pin.io.scenario import default_scenario, read_scenario

    if args.scenario:
        d, base = read_scenario(args.scenario), Path(args.scenario).resolve().parent
    else:
        d, base = default_scenario(), Path.cwd()

    def set_plan(key: str, value: Any) -> None:  # where the scenario has it, else [plan]
        (d if key in d else d.setdefault("plan", {}))[key] = value

    if args.urdf:
        d.setdefault("robot", {})["urdf"] = str(Path(args.urdf).resolve())
    bars = d.get("bars", {})
    if args.spacing is not None or args.bars is not None:
        heights = bars.get("heights")
        count = bars.get("count", len(bars["spacings"]) + 1 if "spacings" in bars else 6)
        bars = ({"spacing": args.spacing, "count": count} if args.bars is None
                else {"spacings": args.bars})
        if heights is not None:
            bars["heights"] = heights
    if args.heights is not None:
        bars = {k: v for k, v in bars.items() if k != "positions"} or {"spacing": 1.5, "count": 6}
        bars["heights"] = args.heights
    if bars:
        d["bars"] = bars
    for key in ("mode", "catch", "seed"):
        if getattr(args, key) is not None:
            set_plan(key, getattr(args, key))
    if args.knots is not None:
        set_plan("swing_knots", args.knots)
    if args.scheme is not None:
        d.setdefault("transcription", {})["scheme"] = args.scheme
    solver = d.setdefault("solver", {})
    if args.max_iter is not None:
        solver["max_iter"] = args.max_iter
    if args.verbose:
        solver["print_level"] = 5
    return d, base


def _phase_line(traj: Any, p: int) -> str:
    grip, target = (int(i) for i in traj.phase_bars[p])
    dur = traj.stats.get("phase_durations", [math.nan] * traj.n_phases)[p]
    eff = traj.stats.get("phase_efforts", [math.nan] * traj.n_phases)[p]
    phases = traj.verification.get("phases", [])
    err = phases[p]["max_state_error"] if p < len(phases) else math.nan
    return (f"phase {p}: bar {grip} -> {target}  duration {dur:7.3f} s  "
            f"effort {eff:9.3f} N^2 m^2 s  verified error {err:.2e}")


def _summary(traj: Any, spec: Any) -> dict[str, Any]:
    st, ver = traj.stats, traj.verification
    report = st.get("report")
    phases = []
    for p in range(traj.n_phases):
        rep = (st["phases"][p] if "phases" in st else report) or {}
        phases.append({"index": p, "bars": [int(i) for i in traj.phase_bars[p]],
                       "grip_hand": traj.grip_hand[p], "status": rep.get("status"),
                       "iterations": rep.get("iterations"), "solve_time": rep.get("solve_time"),
                       "cost": rep.get("cost"),
                       "duration": st.get("phase_durations", [None] * traj.n_phases)[p],
                       "effort": st.get("phase_efforts", [None] * traj.n_phases)[p],
                       "verification": {k: v for k, v in
                                        (ver.get("phases") or [{}] * traj.n_phases)[p].items()
                                        if k != "interval_errors"}})
    cost = (report or {}).get("cost") if report else sum(
        (ph.get("cost") or 0.0) for ph in phases)
    return {"success": True, "mode": st.get("mode", spec.mode), "status": "Solve_Succeeded",
            "scenario": spec.to_dict(), "phases": phases, "cost": cost,
            "total_effort": st.get("total_effort"), "duration": st.get("duration"),
            "iterations": st.get("iterations"), "solve_time": st.get("solve_time"),
            "wall_time": st.get("wall_time"),
            "verification": {k: v for k, v in ver.items() if k != "phases"},
            "versions": traj.versions}


def _cmd_plan(args: argparse.Namespace) -> int:
    from monkeybar_pin.ocp.planner import plan_traverse
    from monkeybar_pin.io.scenario import scenario_from_dict
    from monkeybar_pin.ocp.trajectory import package_versions

    d, base = _scenario_dict(args)
    spec = scenario_from_dict(d, base)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda *_: None) if args.quiet else print
    say(f"planning {len(spec.layout) - 1} phases over {len(spec.layout)} bars "
        f"({spec.mode}, {spec.catch} catch, {spec.transcription.scheme})")
    t0 = time.perf_counter()
    try:
        traj = plan_traverse(spec, progress=say)
    except PlanningFailed as err:
        if err.best_iterate is not None:
            np.save(out / "failed_iterate.npy", np.asarray(err.best_iterate, dtype=float))
        _write_json(out / "summary.json", {
            "success": False, "mode": spec.mode, "status": err.status, "message": str(err),
            "scenario": spec.to_dict(), "stats": err.stats,
            "wall_time": time.perf_counter() - t0, "versions": package_versions()})
        print(f"monkeybar plan: {err}", file=sys.stderr)
        return EXIT_FAILED
    traj.save(out / "trajectory.npz")
    traj.to_csv(out / "trajectory.csv")
    summary = _summary(traj, spec)
    _write_json(out / "summary.json", summary)
    from monkeybar_pin.viz.plots import save_all

    save_all(traj, out)
    if not args.no_html:
        from monkeybar_pin.viz.viewer import static_html

        with contextlib.redirect_stdout(io.StringIO()):  # MeshCat announces its URL
            static_html(traj, out / "animation.html")
    for p in range(traj.n_phases):
        say(_phase_line(traj, p))
    ver = summary["verification"]
    rows = [("mode", summary["mode"]), ("phases", traj.n_phases),
            ("duration [s]", f"{summary['duration']:.3f}"),
            ("total effort", f"{summary['total_effort']:.3f}"),
            ("iterations", summary["iterations"]),
            ("solve time [s]", f"{summary['solve_time']:.3f}"),
            ("max state error", f"{ver.get('max_state_error', math.nan):.2e}"),
            ("max hand error [m]", f"{ver.get('max_hand_error', math.nan):.2e}"),
            ("min torque margin [N m]", f"{ver.get('min_torque_margin', math.nan):.3f}"),
            ("output", str(out))]
    say("-" * 40)
    for name, value in rows:
        say(f"{name:<24} {value}")
    return EXIT_OK


# --- view / verify ---------------------------------------------------------------


def _load_traj(path: str) -> Any:
    from monkeybar_pin.ocp.trajectory import Trajectory

    if not Path(path).is_file():
        raise ScenarioError(f"trajectory file not found: {path!r}")
    try:
        return Trajectory.load(path)
    except (OSError, ValueError, KeyError) as err:
        if isinstance(err, MonkeybarError):
            raise
        raise ScenarioError(f"cannot read trajectory {path!r}: {err}") from err


def _cmd_view(args: argparse.Namespace) -> int:
    traj = _load_traj(args.trajectory)
    if args.html:
        from monkeybar_pin.viz.viewer import static_html

        print(static_html(traj, args.html))
        return EXIT_OK
    from monkeybar_pin.viz.viewer import TrajectoryViewer

    with TrajectoryViewer(traj) as viewer:
        print(f"MeshCat viewer at {viewer.url} (Ctrl-C to stop)", flush=True)
        try:
            while True:
                viewer.play()
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return EXIT_OK


def verify_trajectory(traj: Any) -> list[Any]:
    """Re-run :func:`~monkeybar_pin.ocp.verify.verify_phase` on every phase of ``traj``.

    Phase p uses the source robot if it grips with the source robot's grip frame,
    else the re-rooted robot.

    Returns:
        One :class:`~monkeybar_pin.ocp.verify.VerificationReport` per phase.
    """
    from monkeybar_pin.robot.model import load_robot
    from monkeybar_pin.robot.rerooting import rooted_at
    from monkeybar_pin.ocp.verify import verify_phase

    source = load_robot(traj.urdf)
    reports = []
    for p in range(traj.n_phases):
        robot = rooted_at(source, traj.grip_hand[p])
        s = traj.phase_slice(p)
        grip, target = (int(i) for i in traj.phase_bars[p])
        mid = traj.tau_mid[s][:-1] if traj.scheme != "trapezoidal" else None
        reports.append(verify_phase(robot, traj.scheme, traj.q[s], traj.v[s], traj.tau[s],
                                    np.diff(traj.time[s]), traj.bars[target] - traj.bars[grip],
                                    mid))
    return reports


def _cmd_verify(args: argparse.Namespace) -> int:
    traj = _load_traj(args.trajectory)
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


# --- track -----------------------------------------------------------------------


def _cmd_track(args: argparse.Namespace) -> int:
    from monkeybar_pin.tracking.perturb import PerturbationSpec, exact_model_runs, monte_carlo
    from monkeybar_pin.tracking.simulate import SimOptions

    traj = _load_traj(args.trajectory)
    if args.trials < 1:
        raise ScenarioError(f"--trials must be >= 1, got {args.trials}")
    spec = PerturbationSpec(args.mass_error, args.inertia_error, args.length_error,
                            args.damping, args.initial_error_deg, 0.0, args.torque_noise,
                            args.angle_noise_deg, args.velocity_noise)
    options = SimOptions(capture_radius=args.capture_radius)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda *_: None) if args.quiet else print
    runs = exact_model_runs(traj, options)
    for name, run in runs.items():
        say(f"exact model, {name:<9}: {run.summary()}")
    report = monte_carlo(traj, spec, trials=args.trials, seed=args.seed, options=options)
    say(f"{args.trials} perturbed trials (seed {args.seed}, capture radius "
        f"{1e3 * args.capture_radius:g} mm; distance at the catch, or closest approach "
        "on a miss):")
    say(report.table())
    _write_json(out / "tracking.json",
                {"exact": {k: r.to_dict() for k, r in runs.items()}, **report.to_dict()})
    from monkeybar_pin.tracking.plots import plot_tracking

    plot_tracking(runs, report, out / "tracking.png", args.capture_radius)
    say(f"wrote {out / 'tracking.json'} and {out / 'tracking.png'}")
    return EXIT_OK if runs["tvlqr"].success else EXIT_UNVERIFIED


# --- robot -----------------------------------------------------------------------

_SET_TABLES = {"mass": "masses", "inertia": "inertias", "length": "arm_lengths",
               "effort": "efforts"}


def _parse_sets(items: Sequence[str]) -> dict[str, dict[str, float]]:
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
        edits.setdefault(_SET_TABLES[attr], {})[name] = number
    return edits


def _cmd_robot(args: argparse.Namespace) -> int:
    from monkeybar_pin.robot.editing import edit_robot
    from monkeybar_pin.robot.model import load_robot

    robot = load_robot(args.urdf)
    edits = _parse_sets(args.set or [])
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
        Path(args.out).write_text(robot.urdf)
        print(f"wrote {args.out}")
    return EXIT_OK


# --- entry point -----------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``monkeybar`` command."""
    parser = _Parser(prog="monkeybar", description=__doc__,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    plan = sub.add_parser("plan", help="plan a traverse from a scenario file")
    plan.add_argument("scenario", nargs="?", help="scenario TOML (default: the built-in default)")
    plan.add_argument("--out", default="out", help="output directory (default: out)")
    plan.add_argument("--urdf", help="robot URDF (overrides the scenario)")
    plan.add_argument("--spacing", type=float, help="equal bar spacing [m]")
    plan.add_argument("--bars", type=_floats, help="bar spacings [m], e.g. 1.3,1.5,1.1")
    plan.add_argument("--heights", type=_floats, help="bar heights [m], one per bar")
    plan.add_argument("--mode", choices=("graph", "sequential"))
    plan.add_argument("--catch", choices=("rest", "impact"))
    plan.add_argument("--scheme", choices=("hermite_simpson", "trapezoidal", "lobatto5"))
    plan.add_argument("--knots", type=int, help="knots per bar-to-bar swing")
    plan.add_argument("--seed", type=int, help="seed of the noise guess")
    plan.add_argument("--max-iter", type=int, help="IPOPT iteration limit")
    plan.add_argument("--no-html", action="store_true", help="skip animation.html")
    plan.add_argument("--quiet", action="store_true", help="print nothing but errors")
    plan.add_argument("--verbose", action="store_true", help="IPOPT log (print_level 5)")
    plan.set_defaults(func=_cmd_plan)

    view = sub.add_parser("view", help="show a saved trajectory in MeshCat")
    view.add_argument("trajectory", help="trajectory .npz")
    view.add_argument("--html", help="write a self-contained HTML file instead")
    view.set_defaults(func=_cmd_view)

    verify = sub.add_parser("verify", help="re-integrate a saved trajectory phase by phase")
    verify.add_argument("trajectory", help="trajectory .npz")
    verify.set_defaults(func=_cmd_verify)

    track = sub.add_parser("track", help="track a saved plan with TVLQR vs open loop in a "
                           "hybrid simulation with model error (Monte Carlo)")
    track.add_argument("trajectory", help="trajectory .npz")
    track.add_argument("--trials", type=int, default=20, help="perturbed trials (default 20)")
    track.add_argument("--mass-error", type=float, default=0.1,
                       help="relative bound of each link mass factor (default 0.1)")
    track.add_argument("--inertia-error", type=float, default=0.1,
                       help="relative bound of each link inertia factor (default 0.1)")
    track.add_argument("--length-error", type=float, default=0.0,
                       help="relative bound of each arm length factor (default 0)")
    track.add_argument("--damping", type=float, default=0.0,
                       help="joint damping added to every joint [N m s/rad]")
    track.add_argument("--initial-error-deg", type=float, default=1.0,
                       help="bound of each initial joint-angle error [deg] (default 1)")
    track.add_argument("--torque-noise", type=float, default=0.0, help="torque noise std [N m]")
    track.add_argument("--angle-noise-deg", type=float, default=0.0,
                       help="angle sensing noise std [deg]")
    track.add_argument("--velocity-noise", type=float, default=0.0,
                       help="velocity sensing noise std [rad/s]")
    track.add_argument("--capture-radius", type=float, default=0.02,
                       help="catch radius of the free hand [m] (default 0.02)")
    track.add_argument("--seed", type=int, default=0, help="Monte-Carlo seed")
    track.add_argument("--out", default="out/track", help="output directory")
    track.add_argument("--quiet", action="store_true", help="print nothing but errors")
    track.set_defaults(func=_cmd_track)

    robot = sub.add_parser("robot", help="inspect (and edit) a robot URDF")
    robot.add_argument("urdf", help="URDF file")
    robot.add_argument("--set", action="append", metavar="NAME.ATTR=VALUE",
                       help="edit: link.mass, link.inertia, link.length, joint.effort")
    robot.add_argument("--out", help="write the (edited) URDF here")
    robot.set_defaults(func=_cmd_robot)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``monkeybar`` command.

    Args:
        argv: Arguments without the program name (default: ``sys.argv[1:]``).

    Returns:
        The exit code (0 ok, 1 not verified, 2 bad input, 3 planning failed).
    """
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except _UsageError as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit as err:  # --help
        return int(err.code or 0) if isinstance(err.code, int) else EXIT_BAD_INPUT
    except MonkeybarError as err:
        print(f"monkeybar: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as err:
        print(f"monkeybar: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
