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

from monkeybar_pin._fields import field_table
from monkeybar_pin._files import package_versions
from monkeybar_pin.cli._common import (
    EXIT_FAILED,
    EXIT_OK,
    add_field_options,
    add_robot_options,
    floats,
    option_name,
    robot_options,
    write_json,
)
from monkeybar_pin.cli._interrupt import check_interrupt, partial, uninterruptible
from monkeybar_pin.cli._messages import for_command_line
from monkeybar_pin.cli.inspect import parse_sets
from monkeybar_pin.errors import FAILED_ITERATE_FILE, PlanningFailed, ScenarioError
from monkeybar_pin.io.outputs import (
    check_output_dir,
    failure_dir,
    phase_line,
    publish,
    staging_dir,
    summary,
)
from monkeybar_pin.io.scenario import default_scenario, read_scenario, scenario_from_dict
from monkeybar_pin.io.scenario_field import field_of
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.edges import CATCH_EDGES
from monkeybar_pin.ocp.transcription.problem import CostWeights, SolverOptions, Transcription
from monkeybar_pin.ocp.transcription.schemes import SCHEME_NAMES
from monkeybar_pin.viz.worker import DrawingWorker

_SECTION_OPTIONS: dict[str, tuple[type, str]] = {  # scenario section -> (spec, option prefix)
    "transcription": (Transcription, ""),
    "transcription.weights": (CostWeights, "weight_"),
    "solver": (SolverOptions, ""),
}
"""The scenario tables whose every scalar field is a ``plan`` option (``[solver]``'s
``print_level`` is ``--print-level``, ``[transcription.weights]``'s ``tau`` is
``--weight-tau``)."""


def _plan_fields() -> list[str]:
    """The scalar :class:`TraverseSpec` fields: each is a ``plan`` option.

    User terms are tables of their own (``[[terms]]``), not an option.
    """
    return [name for name, info in field_table(TraverseSpec).items()
            if info.nested is None and name != "terms"]


def add_parser(sub: Any) -> None:
    """The ``plan`` subcommand: scenario, overrides derived from the spec fields, output.

    Every key of a scenario has its option: ``--urdf``, the ``load_robot`` options
    and ``--set`` (``[robot]``), ``--spacing``, ``--count``, ``--bars``,
    ``--positions`` and ``--heights`` (``[bars]``), one option per field of
    :class:`TraverseSpec`, :class:`Transcription`, :class:`CostWeights` (``--weight-*``)
    and :class:`SolverOptions`, and ``--ipopt NAME=VALUE`` (``[solver.ipopt]``).
    """
    plan = sub.add_parser("plan", help="plan a traverse from a scenario file")
    plan.add_argument("scenario", nargs="?", help="scenario TOML (default: the built-in default)")
    plan.add_argument("--out", default="out", help="output directory (default: out)")
    robot = plan.add_argument_group("robot (load_robot options; override [robot])")
    robot.add_argument("--urdf", help="robot URDF (overrides the scenario)")
    add_robot_options(robot)
    robot.add_argument("--set", action="append", metavar="NAME.ATTR=VALUE", dest="robot_set",
                       help="edit the robot ([robot] tables): link.mass [kg], link.inertia "
                       "[kg m^2], link.length [m], joint.effort [N m] (repeatable)")
    bars = plan.add_argument_group("bars (override [bars]; one of --spacing, --bars, "
                                   "--positions)")
    bars.add_argument("--spacing", type=float, help="equal bar spacing [m] (keeps the bar "
                      "count unless --count is given)")
    bars.add_argument("--count", type=int, help="number of bars, with --spacing (or a "
                      "scenario's bars.spacing)")
    bars.add_argument("--bars", type=floats, help="bar spacings [m], e.g. 1.3,1.5,1.1")
    bars.add_argument("--positions", type=floats, metavar="X0,Z0,X1,Z1,...",
                      help="bar positions [m], (x, z) pairs")
    bars.add_argument("--heights", type=floats, help="bar heights [m], one per bar")
    group = plan.add_argument_group("plan (TraverseSpec; overrides the scenario's [plan])")
    add_field_options(group, TraverseSpec, _plan_fields(), choices={"catch": tuple(CATCH_EDGES)})
    group.add_argument("--knots", type=int, dest="knots",
                       help="knots per bar-to-bar swing (same as --swing-knots)")
    for section, (cls, prefix) in _SECTION_OPTIONS.items():
        g = plan.add_argument_group(f"{section} ({cls.__name__}; overrides [{section}])")
        add_field_options(g, cls, choices={"scheme": SCHEME_NAMES}, dest_prefix=f"{section}.",
                          option_prefix=prefix)
    plan.add_argument_group("solver").add_argument(
        "--ipopt", action="append", metavar="NAME=VALUE", dest="ipopt",
        help="an IPOPT option ([solver.ipopt]; repeatable), checked against IPOPT's list")
    out = plan.add_argument_group("output")
    out.add_argument("--no-html", action="store_true", help="skip animation.html")
    out.add_argument("--quiet", action="store_true", help="print nothing but errors")
    out.add_argument("--verbose", action="store_true", help="IPOPT log (print_level 5)")
    plan.set_defaults(func=run)


def _bars(args: argparse.Namespace, bars: dict[str, Any]) -> dict[str, Any]:
    """The ``[bars]`` table with the bar options applied; each combination honoured or refused.

    The options are ``--spacing``, ``--count``, ``--bars``, ``--positions`` and ``--heights``.

    Raises:
        ScenarioError: Two ways of giving the bars, ``--count`` without a spacing, an
            odd number of position values, or heights with positions.
    """
    given = [option_name(k) for k in ("spacing", "bars", "positions")
             if getattr(args, k) is not None]
    if len(given) > 1:
        raise ScenarioError(f"{' and '.join(given)} both give the bars; give one of "
                            "--spacing (with --count), --bars or --positions")
    bars = dict(bars)
    if args.spacing is not None:
        count = bars.get("count", len(bars["spacings"]) + 1 if "spacings" in bars
                         else len(bars["positions"]) if "positions" in bars else 6)
        bars = {"spacing": args.spacing, "count": count,
                **({"heights": bars["heights"]} if "heights" in bars else {})}
    elif args.bars is not None:
        bars = {"spacings": args.bars,
                **({"heights": bars["heights"]} if "heights" in bars else {})}
    elif args.positions is not None:
        values = args.positions
        if len(values) % 2:
            raise ScenarioError(f"--positions takes (x, z) pairs [m], got {len(values)} numbers")
        if args.heights is not None:
            raise ScenarioError("--heights cannot be combined with --positions (give z there)")
        bars = {"positions": [values[i:i + 2] for i in range(0, len(values), 2)]}
    if args.count is not None:
        if "spacings" in bars or "positions" in bars:
            raise ScenarioError("--count goes with an equal spacing (--spacing or "
                                "bars.spacing), not with bar spacings or positions")
        bars = {"spacing": bars.get("spacing", 1.5), **bars, "count": args.count}
    if args.heights is not None:
        if "positions" in bars:
            raise ScenarioError("--heights cannot be combined with the scenario's "
                                "bars.positions (give z there)")
        bars = {**(bars or {"spacing": 1.5, "count": 6}), "heights": args.heights}
    return bars


def _typed(text: str) -> Any:
    """An ``--ipopt`` value as TOML would read it: integer, number, or text."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _pairs(items: list[str] | None, option: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ScenarioError(f"{option} expects NAME=VALUE, got {item!r}")
        out[name.strip()] = _typed(value.strip())
    return out


def scenario_dict(args: argparse.Namespace) -> tuple[dict[str, Any], Path]:
    """The scenario dictionary with the command-line overrides applied, and its folder.

    Raises:
        ScenarioError: A combination of options that cannot all be honoured.
    """
    if args.scenario:
        d, base = read_scenario(args.scenario), Path(args.scenario).resolve().parent
    else:
        d, base = default_scenario(), Path.cwd()
    if args.urdf:
        d.setdefault("robot", {})["urdf"] = str(Path(args.urdf).resolve())
    if robot_options(args):
        d.setdefault("robot", {}).update(robot_options(args))
    for table, edits in parse_sets(args.robot_set or []).items():
        d.setdefault("robot", {}).setdefault(table, {}).update(edits)
    bars = _bars(args, d.get("bars", {}))
    if bars:
        d["bars"] = bars
    if args.knots is not None:
        if args.swing_knots is not None and args.swing_knots != args.knots:
            raise ScenarioError(f"--knots {args.knots} and --swing-knots {args.swing_knots} "
                                "disagree (they are the same option)")
        args.swing_knots = args.knots
    for key in _plan_fields():  # where the scenario has it, else [plan]
        if getattr(args, key) is not None:
            (d if key in d else d.setdefault("plan", {}))[key] = getattr(args, key)
    for section, (cls, _) in _SECTION_OPTIONS.items():
        for key in field_table(cls):
            value = getattr(args, f"{section}.{key}", None)
            if value is not None:
                node: dict[str, Any] = d
                for part in section.split("."):
                    node = node.setdefault(part, {})
                node[key] = value
    if args.ipopt:
        d.setdefault("solver", {}).setdefault("ipopt", {}).update(_pairs(args.ipopt, "--ipopt"))
    if args.verbose:
        level = getattr(args, "solver.print_level")
        if level is not None and level != 5:
            raise ScenarioError(f"--verbose (print_level 5) and --print-level {level} disagree")
        d.setdefault("solver", {})["print_level"] = 5
    return d, base


def output_dir(path: str) -> Path:
    """``--out`` as an absolute path; a symbolic link is resolved to its target.

    Raises:
        ScenarioError: A link whose target does not exist (it would be replaced by a
            folder, not written through).
    """
    out = Path(path).absolute()
    if out.is_symlink():
        target = out.resolve()
        if not target.is_dir():
            raise ScenarioError(f"--out {path!r} is a symbolic link to {str(target)!r}, which "
                                "is not a folder; give a folder or a link to one")
        return target
    return out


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
    print(f"monkeybar plan: {for_command_line(str(err))}", file=sys.stderr)
    return EXIT_FAILED


def _write(stage: Path, traj: Trajectory, spec: TraverseSpec, html: bool,
           worker: DrawingWorker | None = None) -> dict[str, Any]:
    """Write every output of a successful plan into ``stage``; return the summary record."""
    traj.save(stage / "trajectory.npz")
    if worker is not None:  # it draws while this process writes the rest
        worker.draw(stage / "trajectory.npz", stage, html)
    traj.to_csv(stage / "trajectory.csv")
    result = summary(traj, spec)
    write_json(stage / "summary.json", result)
    if worker is not None and worker.wait():
        return result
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
    out = output_dir(args.out)
    check_output_dir(out)
    spec = scenario_from_dict(d, base)
    say = (lambda *_: None) if args.quiet else print

    def progress(line: str) -> None:
        check_interrupt()  # a Ctrl-C that a library swallowed stops here
        say(line)

    field = field_of(d)
    if field is not None:
        field.check_spacing(spec.robot)  # bars inside each other: exit 2 before any solve
    n_phases = len(spec.layout) - (1 if spec.start == "dead_hang" else 2)
    tr = spec.transcription
    what = (f"a route over {len(field)} bars from bar {field.start} to bar {field.goal}"
            if field is not None else f"{n_phases} phase{'s' if n_phases != 1 else ''} over "
            f"{len(spec.layout)} bars")
    say(f"planning {what} ({spec.mode}, {spec.catch} catch, {tr.scheme}, {1e3 * tr.step:g} ms "
        f"steps, tolerance {spec.max_state_error:g})")
    t0 = time.perf_counter()
    worker = DrawingWorker(not args.no_html)  # imports the drawing libraries during the plan
    with partial(staging_dir(out)) as stage, worker:
        try:
            route: dict[str, Any] | None = None
            if field is None:
                traj = plan_traverse(spec, progress=progress)
            else:
                spec, traj, route = _plan_field(field, spec, progress, say)
        except PlanningFailed as err:
            check_interrupt()  # a solve stopped by Ctrl-C is an interruption, not a failure
            return _failed(stage, out, spec, err, t0, say)
        check_interrupt()
        result = _write(stage, traj, spec, not args.no_html, worker)
        if field is not None:  # the route drawn over the whole field, and recorded
            _strobe_over_field(stage, traj, field)
            result["route"] = route
            write_json(stage / "summary.json", result)
        with uninterruptible():
            publish(stage, out)
            shutil.rmtree(failure_dir(out), ignore_errors=True)  # stale after a success
    for p in range(traj.n_phases):
        say(phase_line(traj, p))
    _print_totals(say, traj, result, Path(args.out))
    return EXIT_OK


def _plan_field(field: Any, spec: TraverseSpec, progress: Any,
                say: Any) -> tuple[TraverseSpec, Trajectory, dict[str, Any]]:
    """The route over a field (``[bars] points``), planned.

    Returns:
        The route's traverse, its trajectory and the summary's ``route`` record (the
        field's bars, start, goal and the route as field indices).
    """
    from monkeybar_pin.ocp.planning.route import plan_route

    planned = plan_route(field, spec, progress=progress)
    flights = sum(k == "flight" for k in planned.route.kinds)
    say(f"route {' -> '.join(map(str, planned.route.bars))} (field bars"
        + (f", {flights} in flight" if flights else "") + "; search "
        f"{planned.search_time:.1f} s, {planned.primitives} phases planned, "
        f"{planned.hits} cached)")
    record = {"field": [list(b) for b in field.bars], "start_bar": field.start,
              "goal_bar": field.goal, "bars": list(planned.route.bars),
              "steps": list(planned.route.kinds), "summed_phase_cost": planned.route.cost,
              "search_time": planned.search_time, "phases_planned": planned.primitives,
              "cache_hits": planned.hits}
    return planned.spec, planned.trajectory, record


def _strobe_over_field(stage: Path, traj: Trajectory, field: Any) -> None:
    import matplotlib.pyplot as plt

    from monkeybar_pin.viz.plots import plot_strobe

    plt.close(plot_strobe(traj, stage / "plots" / "strobe.png", field=field.array))


def _print_totals(say: Any, traj: Any, result: dict[str, Any], out: Path) -> None:
    ver = result["verification"]
    final = "graph NLP" if result["mode"] == "graph" else "phases"
    fallback = (result.get("ladder") or {}).get("fallback")
    mode = result["mode"] if fallback is None else \
        f"{result['mode']} (after the graph NLP, fallback: {fallback})"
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
