"""Robustness scores of open loop, TVLQR and MPC; writes ``docs/robustness_control.md``.

Plans the default traverse (6 bars 1.5 m apart) and an uneven-height one, scores
each controller on the six standard sweeps (``monkeybar_pin.tracking.robustness``),
runs the velocity-noise row (:data:`NOISE`) with the state filter, counts the
recovered misses of the model-error and delay sweeps and times the MPC re-plans.
Generated; do not edit the Markdown by hand. ``--quick`` is a smoke run (one 3-bar
plan, 3 levels of the model-error sweep, 1 trial, the noise row's angles-only
controllers, no file unless ``--output``). ``--check`` exits 1 when a claim of
the report no longer holds (:func:`claims`: MPC scores at least TVLQR, TVLQR at
least open loop, the filtered noise-weighted controllers complete the noisy
traverses, every missed run is recovered); with ``--merge`` it checks the merged
results.
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from study_checks import Claim, guard_line, verdict

from monkeybar_pin import BarLayout, TraverseSpec, nominal_robot, plan_traverse
from monkeybar_pin.ocp.result.trajectory import Trajectory, package_versions
from monkeybar_pin.tracking.estimation import Filtered, FilterOptions
from monkeybar_pin.tracking.mpc import MPCController, MPCOptions
from monkeybar_pin.tracking.perturb import PerturbationSpec
from monkeybar_pin.tracking.recovery import RecoveryOptions
from monkeybar_pin.tracking.robustness import (
    NOISE_WEIGHTS,
    SWEEPS,
    RobustnessScores,
    ScoreOptions,
    filter_for,
    recover_misses,
    score,
)
from monkeybar_pin.tracking.simulate import SimOptions, simulate
from monkeybar_pin.tracking.tvlqr import TVLQRController

ROOT = Path(__file__).resolve().parents[1]
MPC = MPCOptions(budget=None)
"""The MPC of the scores: no wall-clock budget, so that they are reproducible."""
HEIGHTS = [0.0, 0.2, -0.1, 0.3, 0.0, 0.1]
NOISE = PerturbationSpec(velocity_noise=0.2, angle_noise_deg=1.0)
"""The velocity-noise row's sensor noise [rad/s, deg] (with the default model error)."""
RATES_ACCEL_STD = 1.0
"""Acceleration noise [rad/s^2] of the noise row's angles-and-rates filter."""
TIMING_KNOTS = 20
"""Knots of the timed MPC re-plans."""
ANGLES_ONLY = ("tvlqr, noise weights + EKF (angles only)",
               "mpc, noise weights + EKF (angles only)")
"""The noise row's controllers behind the scores' own filter."""


def plans(quick: bool) -> dict[str, Trajectory]:
    """The default plan and the uneven-height plan (``quick``: a 3-bar level plan only)."""
    robot = nominal_robot()
    if quick:
        return {"3 bars 1.5 m apart, level": plan_traverse(
                    TraverseSpec(robot, BarLayout.equal(1.5, 3)))}
    return {"6 bars 1.5 m apart, level": plan_traverse(
                TraverseSpec(robot, BarLayout.equal(1.5, 6))),
            f"4 bars 1.5 m apart, heights {HEIGHTS[:4]} m": plan_traverse(
                TraverseSpec(robot, BarLayout.equal(1.5, 4, HEIGHTS[:4])))}


def noise_row(traj: Trajectory, trials: int, dt: float,
              only: tuple[str, ...] | None = None) -> dict[str, float]:
    """Fraction of traverses completed under :data:`NOISE`, per controller.

    ``only`` restricts the row to those controllers (the quick run: :data:`ANGLES_ONLY`).

    The filters: angles and rates with ``accel_std = 1``, or the scores' own
    (:func:`~monkeybar_pin.tracking.robustness.filter_for`: angles only, ``accel_std =
    0.2``).
    """
    model = traj.robot()
    tvlqr = TVLQRController.from_trajectory(traj, model=model)
    robots = tuple(ph.robot for ph in tvlqr.phases)
    spec = replace(NOISE, noise_dt=dt)
    fo = FilterOptions(period=dt, angle_std=float(np.deg2rad(spec.angle_noise_deg)),
                       velocity_std=spec.velocity_noise, accel_std=RATES_ACCEL_STD)
    angles = filter_for(spec, dt)
    noisy = TVLQRController.from_trajectory(traj, NOISE_WEIGHTS, model=model)
    ctls = {"tvlqr (raw measurement)": lambda: tvlqr,
            "tvlqr + EKF (angles and rates)": lambda: Filtered(tvlqr, robots, fo),
            "tvlqr, noise weights + EKF (angles and rates)": lambda: Filtered(
                noisy, robots, fo),
            ANGLES_ONLY[0]: lambda: Filtered(noisy, robots, angles),
            ANGLES_ONLY[1]: lambda: Filtered(
                MPCController(noisy, MPCOptions(budget=None)), robots, angles)}
    out = {}
    for name, make in ctls.items():
        if only is not None and name not in only:
            continue
        ok = 0
        for i in range(trials):
            pert = spec.sample(model, np.random.default_rng([0, i]))
            res = simulate(traj, make(), pert.plant(model),
                           x0=tvlqr.start_state(0) + np.asarray(pert.initial_error),
                           options=SimOptions(control_dt=dt, rtol=1e-7, atol=1e-7),
                           noise=pert.noise)
            ok += res.success
        out[name] = ok / trials
        print(f"velocity-noise row, {name}: {100 * out[name]:.0f}%")
    return out


def mpc_timing(traj: Trajectory, dt: float) -> dict[str, float]:
    """Re-plan wall times of one exact-model run over whole swings (compiled IPOPT)."""
    tvlqr = TVLQRController.from_trajectory(traj)
    mpc = MPCController(tvlqr, MPCOptions(budget=None, window=None, knots=TIMING_KNOTS))
    simulate(traj, mpc, options=SimOptions(control_dt=dt, rtol=1e-7, atol=1e-7))
    mpc.stats.solve_times.clear()
    mpc.stats.iterations.clear()
    res = simulate(traj, mpc, options=SimOptions(control_dt=dt, rtol=1e-7, atol=1e-7))
    st = np.array(mpc.stats.solve_times)
    return {"n": float(len(st)), "median": float(np.median(st)),
            "p99": float(np.quantile(st, 0.99)), "max": float(st.max()),
            "iterations": float(np.median(mpc.stats.iterations)),
            "failures": float(mpc.stats.failures), "caught": float(sum(res.caught))}


def _score_table(scores: RobustnessScores) -> list[str]:
    rows = scores.rows()
    return (["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
            + ["| " + " | ".join(r) + " |" for r in rows[1:]])


def recovery_counts(trajs: dict[str, Trajectory], all_scores: dict[str, RobustnessScores],
                    mpc: MPCOptions) -> list[tuple[str, str, str, int, int]]:
    """Re-run the missed runs of TVLQR and MPC in the model-error and delay sweeps.

    Returns:
        ``(plan, controller, sweep, missed, completed with recovery)`` per group.
    """
    rows = []
    for plan, sc in all_scores.items():
        for c, res in sc.results.items():
            for name in ("model_error", "delay"):
                if c == "open_loop" or name not in res:
                    continue
                misses = res[name].misses
                done = recover_misses(trajs[plan], c, name, misses, sc.options,
                                      mpc=mpc) if misses else 0
                rows.append((plan, c, name, len(misses), done))
                print(f"recovery, {plan}, {c} {name}: {done} of {len(misses)}")
    return rows


def claims(all_scores: dict[str, RobustnessScores], row: dict[str, float],
           recovery: list[tuple[str, str, str, int, int]]) -> list[Claim]:
    """The report's claims, from its results.

    Per plan, MPC's overall score is at least TVLQR's and TVLQR's at least open
    loop's (where both were scored); behind the scores' own filter the noise-weighted
    controllers complete at least the protocol's pass fraction of the noisy
    traverses; every missed run of the recovery section is completed with recovery.
    """
    out = []
    for plan, sc in all_scores.items():
        o = {c: sc.overall(c) for c in sc.results}
        for better, worse in (("mpc", "tvlqr"), ("tvlqr", "open_loop")):
            if better in o and worse in o:
                out.append(Claim(f"{plan}: {better} scores at least {worse} "
                                 f"({o[better]:.3f} against {o[worse]:.3f})",
                                 o[better] >= o[worse]))
    threshold = next(iter(all_scores.values())).options.threshold if all_scores else 1.0
    for name in ANGLES_ONLY:
        if name in row:
            out.append(Claim(f"velocity-noise row, {name}: {100 * row[name]:.0f}% of the "
                             f"traverses with every catch, at least {100 * threshold:.0f}%",
                             row[name] >= threshold))
    missed, done = sum(r[3] for r in recovery), sum(r[4] for r in recovery)
    out.append(Claim(f"missed runs completed with recovery: {done} of {missed}", done == missed))
    return out


def check_command(args: argparse.Namespace) -> str:
    """The one-process command that re-runs the report's configuration and checks it."""
    if args.quick:
        return "python scripts/robustness_study.py --quick --check"
    return (f"python scripts/robustness_study.py --levels {args.levels} --trials {args.trials} "
            f"--noise-trials {args.noise_trials} --check")


def markdown(args: argparse.Namespace, all_scores: dict[str, RobustnessScores],
             row: dict[str, float], timing: dict[str, float], wall: float,
             recovery: list[tuple[str, str, str, int, int]]) -> str:
    """The generated report."""
    opt = next(iter(all_scores.values())).options
    lines = ["# Robustness of the controllers", "",
             "Generated by `scripts/robustness_study.py" + (" --quick" if args.quick else "")
             + "`; do not edit by hand. Method: [tracking.md](tracking.md) (robustness "
             "scores, state filter, MPC, recovery).", "",
             guard_line(check_command(args), "python scripts/robustness_study.py --quick "
                        "--check"), "",
             f"Produced by `{' '.join(['scripts/robustness_study.py', *args.argv])}`, a "
             f"configuration with {opt.levels} levels per sweep from none to the maximum "
             + ("(the protocol's number) " if opt.levels == ScoreOptions().levels else
                f"(fewer than the protocol's {ScoreOptions().levels}) ")
             + f"and {opt.trials} seeded trial(s) per "
             "level of a random sweep (one for the deterministic sweeps; "
             f"`ScoreOptions` defaults to {ScoreOptions().trials}), so that the study fits "
             "the CPU time of a shared two-core machine; a level passes when every catch "
             f"succeeds, without a miss, in >= {100 * opt.threshold:.0f}% of its trials "
             "(with so few trials: all of them), and a random sweep's score is itself a "
             "noisy estimate. Control "
             f"sampled every {1e3 * opt.control_dt:g} ms (zero-order hold); TVLQR and MPC "
             "see the state through the EKF (angles only at the noisy-sensor levels, where "
             "their gains are the lower noise weights); MPC re-plans at "
             f"{1 / MPCOptions().period:g} Hz in the last {MPCOptions().window:g} s before "
             "each catch, when the estimate's squared Mahalanobis distance from "
             f"the tracked reference exceeds {MPCOptions().trigger:g} (`MPCOptions.trigger`), "
             "the free hand arriving no faster than "
             f"{MPCOptions().catch_speed:g} m/s, and keeps its last re-plan when one fails "
             "(no wall-clock budget here, so that the scores are reproducible). The levels "
             "are scored without recovery; the missed runs are then run again with it "
             "(Recovery, below).", "",
             "| sweep | varied | maximum |", "|---|---|---|"]
    lines += [f"| {s.name} | {s.label} | {s.maximum:g} {s.unit} |" for s in SWEEPS]
    for name, sc in all_scores.items():
        lines += ["", f"## {name}", "", *_score_table(sc), "",
                  f"Wall time {sc.wall_time:.0f} s."]
    missed = sum(r[3] for r in recovery)
    recovered = sum(r[4] for r in recovery)
    angles = filter_for(replace(NOISE, noise_dt=opt.control_dt), opt.control_dt)
    lines += ["", f"## Velocity-measurement noise {NOISE.velocity_noise:g} rad/s + "
              f"{NOISE.angle_noise_deg:g} deg", "",
              f"{args.noise_trials} trials on the first plan, with the default "
              f"+-{100 * NOISE.mass_error:g}% mass and +-{100 * NOISE.inertia_error:g}% "
              f"inertia error and {NOISE.initial_error_deg:g} deg initial error of "
              "`monkeybar track`; noise "
              "independent per sample. Noise weights: q = "
              f"{NOISE_WEIGHTS.q}, qf = {NOISE_WEIGHTS.qf}, hand = {NOISE_WEIGHTS.hand:g} "
              "(lower final gains, which amplify the estimate's error less); the "
              f"angles-and-rates filter has accel_std = {RATES_ACCEL_STD:g} rad/s^2, the "
              f"angles-only one {angles.accel_std:g} rad/s^2. Traverses with every catch "
              "made:", "",
              "| controller | all caught |", "|---|---|"]
    lines += [f"| {k} | {100 * v:.0f}% |" for k, v in row.items()]
    lines += ["", "## Recovery", "",
              "The runs of TVLQR and MPC with a missed catch in the model-error and delay "
              "sweeps, run again with recovery (`recover_misses`: the grip is kept and a "
              "new swing to the same bar is planned from the state at the miss, up to "
              f"{RecoveryOptions().attempts} swings per phase, each after the first "
              "re-aimed by the miss of the one before): "
              f"{missed} missed, {recovered} completed "
              f"({100 * recovered / max(missed, 1):.0f}%).", "",
              "| plan | controller | sweep | missed | completed |", "|---|---|---|---|---|"]
    lines += [f"| {plan} | {c} | {name} | {m} | {d} |" for plan, c, name, m, d in recovery]
    lines += ["",
              "## MPC re-plan time", "",
              f"Exact-model run on the first plan, re-planning over the whole swing with "
              f"{TIMING_KNOTS} knots, compiled IPOPT (C code, {timing['n']:.0f} re-plans, median "
              f"{timing['iterations']:.0f} iterations, {timing['failures']:.0f} failed):", "",
              "| solver | median [ms] | p99 [ms] | max [ms] |", "|---|---|---|---|",
              f"| IPOPT (codegen) | {1e3 * timing['median']:.1f} | {1e3 * timing['p99']:.1f} "
              f"| {1e3 * timing['max']:.1f} |", "",
              f"Wall time {wall:.0f} s. Versions: "
              + ", ".join(f"{k} {v}" for k, v in package_versions().items()) + ".", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Plan, score, print and write the report."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="smoke run")
    parser.add_argument("--trials", type=int, default=3, help="trials per random level")
    parser.add_argument("--levels", type=int, default=21, help="levels per sweep")
    parser.add_argument("--noise-trials", type=int, default=20, help="velocity-noise row")
    parser.add_argument("--plan", type=int, default=None, help="only this plan (0 or 1)")
    parser.add_argument("--output", type=Path, default=None, help="Markdown file")
    parser.add_argument("--save", type=Path, default=None,
                        help="pickle the results here (to --merge runs of --plan 0 and 1)")
    parser.add_argument("--merge", type=Path, nargs="+", default=None,
                        help="write the report from the pickles of --save runs")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when a claim of the report no longer holds (with "
                        "--merge: of the merged results; not with --save)")
    args = parser.parse_args(argv)
    if args.check and args.save is not None:
        parser.error("--check checks a whole report: use it with --merge, not --save")
    args.argv = [f"--levels {args.levels} --trials {args.trials} --noise-trials "
                 f"{args.noise_trials}"] + (["(one process per --plan, then --merge)"]
                                            if args.plan is not None else [])
    t0 = time.perf_counter()
    if args.merge:
        parts = [pickle.loads(p.read_bytes()) for p in args.merge]
        merged = {k: v for part in parts for k, v in part["scores"].items()}
        first = next(part for part in parts if part["row"])
        args.noise_trials = first["noise_trials"]
        args.argv = first["argv"]
        rec = recovery_counts(plans(False), merged, MPC)
        text = markdown(args, merged, first["row"], first["timing"],
                        sum(part["wall"] for part in parts) + time.perf_counter() - t0, rec)
        (args.output or ROOT / "docs" / "robustness_control.md").write_text(text)
        return verdict(claims(merged, first["row"], rec)) if args.check else 0
    opt = (ScoreOptions(levels=3, trials=1, sweeps=("model_error",), recover=False)
           if args.quick else ScoreOptions(levels=args.levels, trials=args.trials,
                                           recover=False))
    if args.quick:
        args.noise_trials = 1
    trajs = all_plans = plans(args.quick)
    if args.plan is not None:
        trajs = dict([list(trajs.items())[args.plan]])
    controllers = ("open_loop", "tvlqr") if args.quick else ("open_loop", "tvlqr", "mpc")
    all_scores = {}
    for name, traj in trajs.items():
        all_scores[name] = score(traj, controllers, opt, progress=print,
                                 mpc=replace(MPC, codegen=not args.quick))
        print(name, all_scores[name].rows())
    first = next(iter(all_plans.values()))
    row, timing = {}, {k: float("nan") for k in ("n", "median", "p99", "max", "iterations",
                                                 "failures")}
    if args.plan in (None, 1):  # the noise row of the first plan runs with the second
        row = noise_row(first, args.noise_trials, opt.control_dt,
                        ANGLES_ONLY if args.quick else None)
        if not args.quick:
            timing = mpc_timing(first, opt.control_dt)
    print("mpc timing", timing)
    if args.save is not None:
        args.save.write_bytes(pickle.dumps({"scores": all_scores, "row": row, "timing": timing,
                                            "noise_trials": args.noise_trials,
                                            "argv": args.argv,
                                            "wall": time.perf_counter() - t0}))
        return 0
    output = args.output or (None if args.quick else ROOT / "docs" / "robustness_control.md")
    rec = recovery_counts(trajs, all_scores, replace(MPC, codegen=not args.quick))
    if output is not None:
        output.write_text(markdown(args, all_scores, row, timing, time.perf_counter() - t0,
                                   rec))
        print(f"wrote {output}")
    return verdict(claims(all_scores, row, rec)) if args.check else 0


if __name__ == "__main__":
    sys.exit(main())
