"""``monkeybar track``: a saved plan followed by TVLQR, MPC or open loop in a hybrid simulation."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from monkeybar_pin.cli._common import (
    EXIT_OK,
    EXIT_UNVERIFIED,
    TRACK_HELP,
    add_field_options,
    load_trajectory,
    write_json,
)
from monkeybar_pin.cli._track_checks import check_args, given_options
from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.rerooting import rooted_at
from monkeybar_pin.tracking.estimation import Filtered, FilterOptions
from monkeybar_pin.tracking.perturb import (
    CONTROLLERS,
    PerturbationSpec,
    exact_model_runs,
    monte_carlo,
    mpc_options,
)
from monkeybar_pin.tracking.protocols import Controller
from monkeybar_pin.tracking.robustness import (
    NOISE_WEIGHTS,
    SWEEPS,
    ScoreOptions,
    filter_for,
    noisy_sensor,
    score,
)
from monkeybar_pin.tracking.simulate import SimOptions
from monkeybar_pin.tracking.tvlqr import TrackingWeights

MPC_CONTROL_DT = 0.005
"""Control period [s] of ``--controller mpc`` and ``--filter`` unless ``--control-dt`` is given
(a re-plan changes the torque at once: continuous control would follow every jump)."""


def add_parser(sub: Any) -> None:
    """The ``track`` subcommand; perturbation options derived from :class:`PerturbationSpec`."""
    track = sub.add_parser("track", help=TRACK_HELP)
    track.add_argument("trajectory", help="trajectory .npz")
    track.add_argument("--controller", "--controllers", dest="controller", default=None,
                       metavar="NAME[,NAME]",
                       help=f"controllers to run, comma-separated, from {', '.join(CONTROLLERS)} "
                       "(default: tvlqr,open_loop; with --robustness: open_loop,tvlqr,mpc)")
    track.add_argument("--trials", type=int, default=20, help="perturbed trials (default 20)")
    group = track.add_argument_group("perturbation (PerturbationSpec)")
    add_field_options(group, PerturbationSpec, defaults=True, dest_prefix="perturb.")
    sim = track.add_argument_group("simulation (SimOptions)")
    add_field_options(sim, SimOptions, ("capture_radius", "control_dt", "delay", "torque_lag"),
                      defaults=True, dest_prefix="sim.")
    track.add_argument("--seed", type=int, default=0, help="Monte-Carlo seed")
    track.add_argument("--filter", action="store_true",
                       help="TVLQR sees the EKF estimate (angles only, and the lower noise "
                       "weights, when the sensors are noisy); needs --control-dt > 0 "
                       "(default 0.005 s with --filter)")
    track.add_argument("--robustness", action="store_true",
                       help="robustness scores instead: 21 levels of six perturbations, "
                       "--trials per level; writes robustness.json and robustness.png")
    track.add_argument("--levels", type=int, default=21, help="levels per sweep (--robustness)")
    track.add_argument("--sweeps", default=None, metavar="NAME[,NAME]",
                       help="perturbations to sweep, comma-separated, from "
                       f"{', '.join(s.name for s in SWEEPS)} (--robustness; default all)")
    track.add_argument("--out", default="out/track", help="output directory")
    track.add_argument("--quiet", action="store_true", help="print nothing but errors")
    track.set_defaults(func=run)
    track.set_defaults(track_defaults={a.dest: a.default for a in track._actions})


def _spec(args: argparse.Namespace, cls: type, prefix: str) -> Any:
    given = {k[len(prefix):]: v for k, v in vars(args).items() if k.startswith(prefix)}
    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: v for k, v in given.items() if k in names})


def _names(text: str | None, default: tuple[str, ...], allowed: tuple[str, ...],
           flag: str) -> tuple[str, ...]:
    """Comma-separated names given to ``flag``, checked against ``allowed``."""
    if text is None:
        return default
    names = tuple(c.strip() for c in text.split(",") if c.strip())
    unknown = [n for n in names if n not in allowed]
    if unknown or not names:
        raise ScenarioError(f"{flag}: unknown {', '.join(unknown) or 'empty list'}; "
                            f"choose from {', '.join(allowed)}")
    if len(set(names)) != len(names):
        raise ScenarioError(f"{flag}: each name once, got {text!r}")
    return names


@contextmanager
def _progress(total: int, quiet: bool, unit: str) -> Iterator[Any]:
    """A tqdm bar on stderr shown once a run passes 2 s (none with ``--quiet``)."""
    from tqdm import tqdm

    bar = tqdm(total=total, unit=unit, delay=2.0, file=sys.stderr, disable=quiet,
               dynamic_ncols=True, leave=False)
    try:
        yield bar
    finally:
        bar.close()


def run_robustness(args: argparse.Namespace, traj: Trajectory) -> int:
    """Score the controllers; print the table, write ``robustness.json`` and the plot."""
    controllers = _names(args.controller, ("open_loop", "tvlqr", "mpc"), CONTROLLERS,
                         "--controller")
    sweeps = _names(args.sweeps, tuple(s.name for s in SWEEPS),
                    tuple(s.name for s in SWEEPS), "--sweeps")
    rate = ({"control_dt": getattr(args, "sim.control_dt")}
            if "sim.control_dt" in given_options(args) else {})
    try:
        options = ScoreOptions(levels=args.levels, trials=args.trials, seed=args.seed,
                               sweeps=sweeps, **rate)
    except InvalidParameter as err:
        raise ScenarioError(str(err).replace("levels >= 1", "--levels >= 1")) from err
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with _progress(len(controllers) * len(sweeps) * args.levels, args.quiet, "level") as bar:
        say = (lambda *_: None) if args.quiet else bar.write
        try:
            scores = score(traj, controllers, options, progress=say, tick=bar.update)
        except InvalidParameter as err:
            raise ScenarioError(str(err)) from err
    say = (lambda *_: None) if args.quiet else print
    rows = scores.rows()
    for row in rows:
        say("  ".join(cell.ljust(14) for cell in row))
    write_json(out / "robustness.json", scores.to_dict())
    from monkeybar_pin.tracking.plots import plot_robustness  # matplotlib loads only here

    plot_robustness(scores, out / "robustness.png")
    say(f"wrote {out / 'robustness.json'} and {out / 'robustness.png'}")
    return EXIT_OK


def _filtered(traj: Trajectory, spec: PerturbationSpec, options: SimOptions,
              ) -> tuple[SimOptions, Callable[[Controller], Controller], TrackingWeights | None,
                         FilterOptions]:
    """``--filter``: sampled control, a fresh EKF per run, noise weights if noisy."""
    if options.control_dt == 0.0:
        options = dataclasses.replace(options, control_dt=MPC_CONTROL_DT)
    source = traj.robot()
    robots = tuple(rooted_at(source, traj.grip_hand[p]) for p in range(traj.n_phases))
    fo = filter_for(spec, options.control_dt)

    def wrap(ctl: Controller) -> Controller:
        return Filtered(ctl, robots, fo)

    return options, wrap, NOISE_WEIGHTS if noisy_sensor(spec) else None, fo


def _setup(args: argparse.Namespace, controllers: tuple[str, ...], spec: PerturbationSpec,
           options: SimOptions, weights: TrackingWeights | None,
           filter_options: FilterOptions | None, traj: Trajectory) -> dict[str, Any]:
    """Everything a run depends on, as ``tracking.json`` records it."""
    return {
        "plan": str(Path(args.trajectory).resolve()),
        "controllers": list(controllers), "trials": args.trials, "seed": args.seed,
        "perturbation": vars(spec).copy(),
        "control_dt": options.control_dt, "sim_options": vars(options).copy(),
        "filter": filter_options is not None,
        "filter_options": None if filter_options is None else vars(filter_options).copy(),
        "weights": vars(weights or TrackingWeights()).copy(),
        "weights_name": "noise" if weights is NOISE_WEIGHTS else "default",
        "mpc": vars(mpc_options(traj)).copy() if "mpc" in controllers else None,
    }


def run(args: argparse.Namespace) -> int:
    """Exact-model runs, then the Monte-Carlo report; exit 1 if TVLQR misses on the exact model."""
    traj = load_trajectory(args.trajectory)
    check_args(args, traj)
    if args.robustness:
        return run_robustness(args, traj)
    controllers = _names(args.controller, ("tvlqr", "open_loop"), CONTROLLERS, "--controller")
    if args.sweeps is not None:
        raise ScenarioError("--sweeps selects the sweeps of --robustness; give both")
    spec = _spec(args, PerturbationSpec, "perturb.")
    options = _spec(args, SimOptions, "sim.")
    wrap, weights, fo = None, None, None
    if "mpc" in controllers and options.control_dt == 0.0:  # re-plans need sampled control
        options = dataclasses.replace(options, control_dt=MPC_CONTROL_DT)
    if args.filter:
        options, wrap, weights, fo = _filtered(traj, spec, options)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda *_: None) if args.quiet else print
    with _progress(len(controllers) * (args.trials + 1), args.quiet, "run") as bar:
        def tick(_: str) -> None:
            bar.update()

        runs = exact_model_runs(traj, options, controllers, weights=weights, wrap=wrap,
                                progress=tick)
        for name, run_ in runs.items():
            if not args.quiet:
                bar.write(f"exact model, {name:<9}: {run_.summary()}")
        report = monte_carlo(traj, spec, trials=args.trials, seed=args.seed, options=options,
                             weights=weights, wrap=wrap, modes=controllers, progress=tick)
    say(f"{args.trials} perturbed trials (seed {args.seed}, capture radius "
        f"{1e3 * options.capture_radius:g} mm; distance at the catch, or closest approach "
        "on a miss; peak |u|: median / max over the trials):")
    say(report.table())
    write_json(out / "tracking.json",
               {"setup": _setup(args, controllers, spec, options, weights, fo, traj),
                "exact": {k: r.to_dict() for k, r in runs.items()}, **report.to_dict()})
    from monkeybar_pin.tracking.plots import plot_tracking  # matplotlib loads only here

    plot_tracking(runs, report, out / "tracking.png", options.capture_radius)
    say(f"wrote {out / 'tracking.json'} and {out / 'tracking.png'}")
    feedback = [c for c in controllers if c != "open_loop"] or list(controllers)
    return EXIT_OK if all(runs[c].success for c in feedback) else EXIT_UNVERIFIED
