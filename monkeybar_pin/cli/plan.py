"""``monkeybar plan``: a scenario (with command-line overrides) planned and written out."""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from monkeybar_pin._files import package_versions
from monkeybar_pin.cli._common import (
    EXIT_FAILED,
    EXIT_OK,
    add_field_options,
    add_robot_options,
    floats,
    robot_options,
    write_json,
)
from monkeybar_pin.cli._interrupt import check_interrupt, partial, uninterruptible
from monkeybar_pin.errors import FAILED_ITERATE_FILE, PlanningFailed
from monkeybar_pin.io.outputs import (
    check_output_dir,
    failure_dir,
    phase_line,
    publish,
    staging_dir,
    summary,
)
from monkeybar_pin.io.scenario import default_scenario, read_scenario, scenario_from_dict
from monkeybar_pin.ocp.edges import CATCH_EDGES
from monkeybar_pin.ocp.graph import TraverseSpec
from monkeybar_pin.ocp.planner import plan_traverse
from monkeybar_pin.ocp.problem import SolverOptions, Transcription
from monkeybar_pin.ocp.schemes import SCHEME_NAMES
from monkeybar_pin.ocp.trajectory import Trajectory

_PLAN_FIELDS = ("start", "catch", "mode", "swing_up_knots", "swing_knots", "max_impulse",
                "guess", "seed", "graph_seed", "max_state_error", "refinements",
                "retry_budget", "catch_poses")
_SECTION_OPTIONS: dict[str, tuple[type, tuple[str, ...]]] = {
    "transcription": (Transcription, ("scheme", "time_mode", "objective", "dynamics",
                                      "dt_goal", "joint_limits", "clearance")),
    "solver": (SolverOptions, ("max_iter", "tol", "codegen")),
}


def add_parser(sub: Any) -> None:
    """The ``plan`` subcommand: scenario, overrides derived from the spec fields, output."""
    plan = sub.add_parser("plan", help="plan a traverse from a scenario file")
    plan.add_argument("scenario", nargs="?", help="scenario TOML (default: the built-in default)")
    plan.add_argument("--out", default="out", help="output directory (default: out)")
    plan.add_argument("--urdf", help="robot URDF (overrides the scenario)")
    add_robot_options(plan.add_argument_group("robot (load_robot options; override [robot])"))
    bars = plan.add_argument_group("bars")
    bars.add_argument("--spacing", type=float, help="equal bar spacing [m]")
    bars.add_argument("--bars", type=floats, help="bar spacings [m], e.g. 1.3,1.5,1.1")
    bars.add_argument("--heights", type=floats, help="bar heights [m], one per bar")
    group = plan.add_argument_group("plan (TraverseSpec; overrides the scenario's [plan])")
    add_field_options(group, TraverseSpec, _PLAN_FIELDS, choices={"catch": tuple(CATCH_EDGES)})
    group.add_argument("--knots", type=int, dest="swing_knots",
                       help="knots per bar-to-bar swing (same as --swing-knots)")
    for section, (cls, names) in _SECTION_OPTIONS.items():
        g = plan.add_argument_group(f"{section} ({cls.__name__}; overrides [{section}])")
        add_field_options(g, cls, names, choices={"scheme": SCHEME_NAMES},
                          dest_prefix=f"{section}.")
    out = plan.add_argument_group("output")
    out.add_argument("--no-html", action="store_true", help="skip animation.html")
    out.add_argument("--quiet", action="store_true", help="print nothing but errors")
    out.add_argument("--verbose", action="store_true", help="IPOPT log (print_level 5)")
    plan.set_defaults(func=run)


def _bars(args: argparse.Namespace, bars: dict[str, Any]) -> dict[str, Any]:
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
    return bars


def scenario_dict(args: argparse.Namespace) -> tuple[dict[str, Any], Path]:
    """The scenario dictionary with the command-line overrides applied, and its folder."""
    if args.scenario:
        d, base = read_scenario(args.scenario), Path(args.scenario).resolve().parent
    else:
        d, base = default_scenario(), Path.cwd()
    if args.urdf:
        d.setdefault("robot", {})["urdf"] = str(Path(args.urdf).resolve())
    if robot_options(args):
        d.setdefault("robot", {}).update(robot_options(args))
    bars = _bars(args, d.get("bars", {}))
    if bars:
        d["bars"] = bars
    for key in _PLAN_FIELDS:  # where the scenario has it, else [plan]
        if getattr(args, key) is not None:
            (d if key in d else d.setdefault("plan", {}))[key] = getattr(args, key)
    for section, (_, names) in _SECTION_OPTIONS.items():
        for key in names:
            value = getattr(args, f"{section}.{key}")
            if value is not None:
                d.setdefault(section, {})[key] = value
    if args.verbose:
        d.setdefault("solver", {})["print_level"] = 5
    return d, base


def _failed(stage: Path, out: Path, spec: TraverseSpec, err: PlanningFailed, t0: float,
            say: Any) -> int:
    """Write the failure report into ``<out>.failed/``; ``out`` itself is left as it was."""
    written = ["summary.json"]
    if err.best_iterate is not None:
        np.save(stage / FAILED_ITERATE_FILE, np.asarray(err.best_iterate, dtype=float))
        written.append(FAILED_ITERATE_FILE)
    if err.trajectory is not None:  # converged but not verified: the plan, for inspection
        traj = err.trajectory
        traj.save(stage / "trajectory.npz")
        written.insert(0, "trajectory.npz")
        record = {**summary(traj, spec), "message": str(err)}
    else:
        record = {"success": False, "mode": spec.mode, "status": err.status,
                  "message": str(err), "scenario": spec.to_dict(), "stats": err.stats,
                  "versions": package_versions()}
    write_json(stage / "summary.json", {**record, "wall_time": time.perf_counter() - t0})
    report = failure_dir(out)
    with uninterruptible():
        publish(stage, report)
    say(f"failure report ({', '.join(written)}) in {report}; {out} is unchanged")
    print(f"monkeybar plan: {err}", file=sys.stderr)
    return EXIT_FAILED


def _write(stage: Path, traj: Trajectory, spec: TraverseSpec, html: bool) -> dict[str, Any]:
    """Write every output of a successful plan into ``stage``; return the summary record."""
    traj.save(stage / "trajectory.npz")
    traj.to_csv(stage / "trajectory.csv")
    result = summary(traj, spec)
    write_json(stage / "summary.json", result)
    from monkeybar_pin.viz.plots import save_all  # matplotlib loads only when drawing

    save_all(traj, stage)
    if html:
        from monkeybar_pin.viz.viewer import static_html  # meshcat, likewise

        with contextlib.redirect_stdout(io.StringIO()):  # MeshCat announces its URL
            static_html(traj, stage / "animation.html")
    return result


def run(args: argparse.Namespace) -> int:
    """Plan, then write the trajectory, summary, plots and animation into ``--out``.

    Everything is written into a hidden sibling of ``--out`` and swapped in only
    when complete; a failed or interrupted plan leaves ``--out`` as it was.
    """
    d, base = scenario_dict(args)
    spec = scenario_from_dict(d, base)
    out = Path(args.out).absolute()
    check_output_dir(out)
    say = (lambda *_: None) if args.quiet else print

    def progress(line: str) -> None:
        check_interrupt()  # a Ctrl-C that a library swallowed stops here
        say(line)

    n_phases = len(spec.layout) - (1 if spec.start == "dead_hang" else 2)
    tr = spec.transcription
    say(f"planning {n_phases} phase{'s' if n_phases != 1 else ''} over {len(spec.layout)} "
        f"bars ({spec.mode}, {spec.catch} catch, {tr.scheme}, {1e3 * tr.step:g} ms steps, "
        f"tolerance {spec.max_state_error:g})")
    t0 = time.perf_counter()
    with partial(staging_dir(out)) as stage:
        try:
            traj = plan_traverse(spec, progress=progress)
        except PlanningFailed as err:
            check_interrupt()  # a solve stopped by Ctrl-C is an interruption, not a failure
            return _failed(stage, out, spec, err, t0, say)
        check_interrupt()
        result = _write(stage, traj, spec, not args.no_html)
        with uninterruptible():
            publish(stage, out)
            shutil.rmtree(failure_dir(out), ignore_errors=True)  # stale after a success
    for p in range(traj.n_phases):
        say(phase_line(traj, p))
    _print_totals(say, traj, result, Path(args.out))
    return EXIT_OK


def _print_totals(say: Any, traj: Any, result: dict[str, Any], out: Path) -> None:
    ver = result["verification"]
    final = "graph NLP" if result["mode"] == "graph" else "phases"
    fallback = (result.get("ladder") or {}).get("fallback")
    mode = result["mode"] if fallback is None else \
        f"{result['mode']} (graph NLP failed; fallback: {fallback})"
    rows = [("mode", mode), ("phases", traj.n_phases),
            ("duration [s]", f"{result['duration']:.3f}"),
            ("total effort", f"{result['total_effort']:.3f}"),
            ("iterations", result["iterations"]),
            ("solve time [s]", f"{result['total_solve_time']:.3f} (seeding "
             f"{result['seed_solve_time']:.3f} + {final} {result['solve_time']:.3f})"),
            ("max state error", f"{ver.get('max_state_error', math.nan):.2e} "
             f"(tolerance {ver.get('tolerance', math.nan):g})"),
            ("max hand error [m]", f"{ver.get('max_hand_error', math.nan):.2e}"),
            ("min torque margin [N m]", f"{ver.get('min_torque_margin', math.nan):.3f}"),
            ("output", str(out))]
    if "path" in ver:  # user path terms, checked between knots (docs/terms.md)
        rows.insert(-1, ("max path violation", f"{ver['max_path_violation']:.2e} "
                                               f"({len(ver['path'])} checks)"))
    say("-" * 40)
    for name, value in rows:
        say(f"{name:<24} {value}")
