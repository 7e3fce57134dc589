"""``monkeybar track``: a saved plan followed by TVLQR and open loop in a hybrid simulation."""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from monkeybar_pin.cli._common import (
    EXIT_OK,
    EXIT_UNVERIFIED,
    add_field_options,
    load_trajectory,
    write_json,
)
from monkeybar_pin.cli._track_checks import check_args, given_options
from monkeybar_pin.errors import InvalidParameter, ScenarioError
from monkeybar_pin.ocp.trajectory import Trajectory
from monkeybar_pin.robot.rerooting import rooted_at
from monkeybar_pin.tracking.estimation import Filtered
from monkeybar_pin.tracking.perturb import PerturbationSpec, exact_model_runs, monte_carlo
from monkeybar_pin.tracking.protocols import Controller
from monkeybar_pin.tracking.robustness import (
    NOISE_WEIGHTS,
    ScoreOptions,
    filter_for,
    noisy_sensor,
    score,
)
from monkeybar_pin.tracking.simulate import SimOptions
from monkeybar_pin.tracking.tvlqr import TrackingWeights


def add_parser(sub: Any) -> None:
    """The ``track`` subcommand; perturbation options derived from :class:`PerturbationSpec`."""
    track = sub.add_parser("track", help="track a saved plan with TVLQR vs open loop in a "
                           "hybrid simulation with model error (Monte Carlo)")
    track.add_argument("trajectory", help="trajectory .npz")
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
    track.add_argument("--controllers", default="open_loop,tvlqr,mpc",
                       help="controllers to score, comma-separated (--robustness)")
    track.add_argument("--out", default="out/track", help="output directory")
    track.add_argument("--quiet", action="store_true", help="print nothing but errors")
    track.set_defaults(func=run)
    track.set_defaults(track_defaults={a.dest: a.default for a in track._actions})


def _spec(args: argparse.Namespace, cls: type, prefix: str) -> Any:
    given = {k[len(prefix):]: v for k, v in vars(args).items() if k.startswith(prefix)}
    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: v for k, v in given.items() if k in names})


def run_robustness(args: argparse.Namespace, traj: Trajectory) -> int:
    """Score the controllers; print the table, write ``robustness.json`` and the plot."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda *_: None) if args.quiet else print
    try:
        rate = ({"control_dt": getattr(args, "sim.control_dt")}
                if "sim.control_dt" in given_options(args) else {})
        options = ScoreOptions(levels=args.levels, trials=args.trials, seed=args.seed, **rate)
        controllers = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
        scores = score(traj, controllers, options, progress=say)
    except InvalidParameter as err:
        raise ScenarioError(str(err)) from err
    rows = scores.rows()
    for row in rows:
        say("  ".join(cell.ljust(14) for cell in row))
    write_json(out / "robustness.json", scores.to_dict())
    from monkeybar_pin.tracking.plots import plot_robustness  # matplotlib loads only here

    plot_robustness(scores, out / "robustness.png")
    say(f"wrote {out / 'robustness.json'} and {out / 'robustness.png'}")
    return EXIT_OK


def _filtered(traj: Trajectory, spec: PerturbationSpec, options: SimOptions,
              ) -> tuple[SimOptions, Callable[[Controller], Controller], TrackingWeights | None]:
    """``--filter``: sampled control, a fresh EKF per trial, noise weights if noisy."""
    if options.control_dt == 0.0:
        options = dataclasses.replace(options, control_dt=0.005)
    source = traj.robot()
    robots = tuple(rooted_at(source, traj.grip_hand[p]) for p in range(traj.n_phases))
    fo = filter_for(spec, options.control_dt)

    def wrap(ctl: Controller) -> Controller:
        return Filtered(ctl, robots, fo)

    return options, wrap, NOISE_WEIGHTS if noisy_sensor(spec) else None


def run(args: argparse.Namespace) -> int:
    """Exact-model runs, then the Monte-Carlo report; exit 1 if TVLQR misses on the exact model."""
    traj = load_trajectory(args.trajectory)
    check_args(args, traj)
    if args.robustness:
        return run_robustness(args, traj)
    spec = _spec(args, PerturbationSpec, "perturb.")
    options = _spec(args, SimOptions, "sim.")
    wrap, weights = None, None
    if args.filter:
        options, wrap, weights = _filtered(traj, spec, options)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda *_: None) if args.quiet else print
    runs = exact_model_runs(traj, options)
    for name, run_ in runs.items():
        say(f"exact model, {name:<9}: {run_.summary()}")
    report = monte_carlo(traj, spec, trials=args.trials, seed=args.seed, options=options,
                         weights=weights, wrap=wrap)
    say(f"{args.trials} perturbed trials (seed {args.seed}, capture radius "
        f"{1e3 * options.capture_radius:g} mm; distance at the catch, or closest approach "
        "on a miss):")
    say(report.table())
    write_json(out / "tracking.json",
               {"exact": {k: r.to_dict() for k, r in runs.items()}, **report.to_dict()})
    from monkeybar_pin.tracking.plots import plot_tracking  # matplotlib loads only here

    plot_tracking(runs, report, out / "tracking.png", options.capture_radius)
    say(f"wrote {out / 'tracking.json'} and {out / 'tracking.png'}")
    return EXIT_OK if runs["tvlqr"].success else EXIT_UNVERIFIED
