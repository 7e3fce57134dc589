"""RicMonk, a real three-link brachiator, through monkeybar_pin: model check, replay, ladder.

RicMonk (DFKI RIC Underactuated Lab, BSD-3-Clause: ``robots/LICENSE.ricmonk``,
``robots/PROVENANCE.ricmonk.txt``) is an arm-tail-arm robot with passive hooks and two
QDD motors. ``robots/ricmonk.urdf`` is their file as shipped, loaded with options
only (``ricmonk_robot()``). Their published direct-collocation maneuvers (Drake,
SNOPT; ``tests/data/ricmonk/``, every 10th row of the 1 kHz files) are compared
with our Pinocchio dynamics of the URDF:

1. Model: ``M(q) a + b(q, v) - S tau`` at every published row (zero where the plan
   obeys the URDF), and the same with one moving link 5 % heavier.
2. Replay: each maneuver re-integrated open loop from its first state with its own
   torque (linear between rows); the drift at its end.
3. Ladder: a traverse from dead hang over ``--bars`` bars 0.34 m apart within 6 N m,
   12 rad/s and RicMonk's joint limits, verified by re-integration, then tracked by
   TVLQR in the hybrid simulator. Figures in ``docs/figures/ricmonk_*.png``.
4. BF as its authors pose it (``scripts/ricmonk_bf.py``): their cost and constraints
   as built-in terms, planned cold, verified, its cost against the published one.

Prints Markdown; ``--markdown PATH`` also writes it (``docs/ricmonk.md``).
``--check`` exits 1 when a claim of the report no longer holds (:func:`claims`);
``--quick`` skips the ladder traverse and section 4.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from study_checks import Claim, count_claim, guard_line, verdict

from monkeybar_pin import (
    BarLayout,
    TraverseSpec,
    TVLQRController,
    edit_robot,
    load_scenario,
    plan_traverse,
    ricmonk_robot,
    simulate,
)
from monkeybar_pin.ocp.planning.graph import build_graph
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.viz.plots import plot_strobe, plot_torque

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "data" / "ricmonk"
FIGURES = REPO / "docs" / "figures"
SCENARIO = REPO / "scenarios" / "ricmonk.toml"
MANEUVERS = {"ZB": "zero to back", "ZF": "zero to front", "BF": "back to front",
             "FB": "front to back"}
MOVING = {"hook_1": 0.31253, "tail": 2.63096785521702, "link2": 0.140647941711974,
          "hook_2": 0.171894025592926}  # [kg], from the URDF
SPACING = 0.34  # [m], RicMonk's ladder


def published(maneuver: str) -> dict[str, np.ndarray]:
    """A published maneuver in our coordinates: q = (hook, Joint1, Joint3) [rad]."""
    d = np.genfromtxt(DATA / f"{maneuver}_traj_100Hz_decimated.csv", delimiter=",", names=True)
    cols = ("arm1_Ang", "tail_Ang", "phi")
    return {"t": d["time"],
            "q": np.column_stack([d[f"{c}_pos"] for c in cols]),
            "v": np.column_stack([d[f"{c}_vel"] for c in cols]),
            "a": np.column_stack([d[f"{c}_acc"] for c in cols]),
            "tau": np.column_stack([d["tail_torque"], d["phi_torque"]])}


def residual(robot: Robot, rows: dict[str, np.ndarray]) -> np.ndarray:
    """|M a + b - S tau| at every row (rows x nv) [N m]."""
    data = robot.model.createData()
    return np.array([np.abs(pin.rnea(robot.model, data, q, v, a) - robot.actuation @ u)
                     for q, v, a, u in zip(rows["q"], rows["v"], rows["a"], rows["tau"],
                                           strict=True)])


RESIDUAL_MEDIAN = 3e-3
"""The claim: each published maneuver obeys the URDF to a median residual below this [N m]."""
RESOLVED = ("tail", "hook_2")
"""Links whose 5 % mass error the claim says the residual resolves."""
RESOLUTION = 5.0
"""The claim: such an error raises each maneuver's median residual at least this many times."""


def model_results(robot: Robot) -> dict[str, dict[str, float]]:
    """Per maneuver: rows, peak acceleration, median and largest residual [N m].

    Also the median residual with each moving link 5 % heavier (key ``heavier <link>``).
    """
    heavier = {k: edit_robot(robot, masses={k: 1.05 * m}) for k, m in MOVING.items()}
    out = {}
    for name in MANEUVERS:
        rows = published(name)
        res = residual(robot, rows)
        out[name] = {"rows": float(len(rows["t"])), "peak_accel": float(np.abs(rows["a"]).max()),
                     "median": float(np.median(res)), "max": float(res.max()),
                     **{f"heavier {k}": float(np.median(residual(h, rows)))
                        for k, h in heavier.items()}}
    return out


def folds(model: dict[str, dict[str, float]], links: tuple[str, ...]) -> list[float]:
    """How many times a 5 % heavier ``links`` raise each maneuver's median residual."""
    return [r[f"heavier {k}"] / r["median"] for r in model.values() for k in links]


def model_section(model: dict[str, dict[str, float]]) -> list[str]:
    """Section 1: the published rows against the URDF's inverse dynamics."""
    out = ["## 1. Model against RicMonk's own plans", "",
           "`M(q) a + b(q, v) - S tau` of `robots/ricmonk.urdf` at every published row "
           "(the hook's entry must be 0, the motors' entries are the torque mismatch) [N m]. "
           "The rows sample the Drake plan's interpolant between its knots, so a "
           "residual of the interpolation remains where the accelerations peak.", "",
           "| maneuver | rows | peak accel. [rad/s^2] | median | largest | "
           + " | ".join(f"median, {k} 5 % heavier" for k in MOVING) + " |",
           "|---|---|---|---|---|" + "---|" * len(MOVING)]
    for name, label in MANEUVERS.items():
        r = model[name]
        out.append(f"| {name} ({label}) | {r['rows']:.0f} | {r['peak_accel']:.0f} | "
                   f"{r['median']:.1e} | {r['max']:.3f} | "
                   + " | ".join(f"{r[f'heavier {k}']:.1e}" for k in MOVING) + " |")
    worst = max(r["median"] for r in model.values())
    raised = folds(model, RESOLVED)
    grip = max(folds(model, ("hook_1",)))
    return out + ["", "The published plans obey the URDF's dynamics to a median of at most "
                  f"{worst:.2g} N m; a 5 % mass error on the {' or on '.join(RESOLVED)} "
                  f"raises the median {min(raised):.0f} to {max(raised):.0f}-fold, so the "
                  "check resolves the model (hook_1, whose mass sits near the grip axis, "
                  f"barely shows: at most {grip:.1f}-fold).", ""]


def replay(robot: Robot, rows: dict[str, np.ndarray]) -> tuple[float, float, float]:
    """(duration [s], end drift of the angles [rad], of the velocities [rad/s])."""
    model, data, t = robot.model, robot.model.createData(), rows["t"]

    def rhs(s: float, x: np.ndarray) -> np.ndarray:
        u = np.array([np.interp(s, t, rows["tau"][:, k]) for k in range(robot.nu)])
        return np.concatenate([x[3:], pin.aba(model, data, x[:3], x[3:], robot.actuation @ u)])

    x0 = np.concatenate([rows["q"][0], rows["v"][0]])
    sol = solve_ivp(rhs, (t[0], t[-1]), x0, method="DOP853", rtol=1e-10, atol=1e-10,
                    max_step=0.005)
    end = sol.y[:, -1] - np.concatenate([rows["q"][-1], rows["v"][-1]])
    return float(t[-1] - t[0]), float(np.abs(end[:3]).max()), float(np.abs(end[3:]).max())


def knots(maneuver: str) -> int:
    """Knots of a published maneuver's plan (``n`` of its hyperparameters)."""
    for line in (DATA / f"hyperparameters_{maneuver}.txt").read_text().splitlines():
        if line.startswith("n="):
            return int(line[2:])
    raise ValueError(f"no knot count in the hyperparameters of {maneuver}")


def replay_section(robot: Robot) -> list[str]:
    """Section 2: the published maneuvers re-integrated open loop."""
    out = ["## 2. Published maneuvers re-integrated on the model", "",
           "From each maneuver's first state with its own torques (linear between the "
           "100 Hz rows), DOP853 at 1e-10:", "",
           "| maneuver | duration [s] | end drift, angles [rad] | end drift, velocities "
           "[rad/s] |", "|---|---|---|---|"]
    durations = []
    for name in MANEUVERS:
        duration, dq, dv = replay(robot, published(name))
        durations.append(duration)
        out.append(f"| {name} | {duration:.2f} | {dq:.3f} | {dv:.3f} |")
    n = [knots(m) for m in MANEUVERS]
    peak = max(float(np.abs(published(m)["a"]).max()) for m in MANEUVERS)
    return out + ["", f"Open loop, the drift is the plans' own discretization error ({min(n)} "
                  f"to {max(n)} knots over {min(durations):.1f} to {max(durations):.1f} s "
                  f"for a robot whose light arm reaches {peak:.0f} rad/s^2) grown along the "
                  "swing; RicMonk runs them under feedback.", ""]


def ladder_spec(bars: int) -> TraverseSpec:
    """``scenarios/ricmonk.toml`` over ``bars`` bars: dead hang, 0.34 m, 6 N m, 12 rad/s."""
    return replace(load_scenario(SCENARIO), layout=BarLayout.equal(SPACING, bars))


def plan(spec: TraverseSpec) -> tuple[Trajectory, float]:
    """The ladder traverse and its wall time [s] (solver builds included)."""
    t0 = time.perf_counter()
    traj = plan_traverse(spec)
    return traj, time.perf_counter() - t0


def joint_limit_excess(spec: TraverseSpec, traj: Trajectory) -> float:
    """Largest excess [rad] of ``traj.q`` over the position limits of each phase's model."""
    robots, worst = build_graph(spec).robots, -np.inf
    for p in range(traj.n_phases):
        lo, hi = robots[p].model.lowerPositionLimit, robots[p].model.upperPositionLimit
        ranged = lo < hi
        q = traj.q[traj.phase_slice(p)][:, ranged]
        worst = max(worst, float(np.max(np.maximum(lo[ranged] - q, q - hi[ranged]))))
    return worst


def ladder_results(spec: TraverseSpec, traj: Trajectory) -> dict[str, float]:
    """The plan's limits and TVLQR's catches on the planning model."""
    sim = simulate(traj, TVLQRController.from_trajectory(traj))
    return {"caught": float(sum(sim.caught)), "phases": float(traj.n_phases),
            "hand_error": max(ph.hand_error for ph in sim.phases),
            "sim_peak_torque": float(sim.peak_torque),
            "success": float(bool(traj.stats["success"])),
            "torque_excess": float(np.max(np.abs(traj.tau) - np.asarray(spec.robot.torque_limits))),
            "speed_excess": float(np.abs(traj.v).max() - (spec.transcription.max_speed or np.inf)),
            "limit_excess": joint_limit_excess(spec, traj)}


def ladder_section(spec: TraverseSpec, traj: Trajectory, wall: float, ladder: dict[str, float],
                   figures: bool) -> list[str]:
    """Section 3: the verified traverse, and TVLQR tracking on the exact model."""
    ver, stats, tr = traj.verification, traj.stats, spec.transcription
    knots = "+".join(str(int(np.sum(traj.phase == p))) for p in range(traj.n_phases))
    model = spec.robot.model
    limits = ", ".join(f"{model.names[j]} {model.upperPositionLimit[model.idx_qs[j]]:.2f} rad"
                       for j in range(1, model.njoints))
    torques = "/".join(f"{t:g}" for t in spec.robot.torque_limits)
    out = ["## 3. Ladder traverse", "",
           f"From dead hang below bar 0 over {len(traj.bars)} bars {SPACING} m apart "
           f"(swing-up, then bar to bar), {spec.catch} catches, {tr.scheme}, torque weight "
           f"{tr.weights.tau:g}, motors limited to {torques} N m and {tr.max_speed:g} rad/s "
           f"(`Transcription(max_speed={tr.max_speed:g})`), joint limits of the published "
           f"plans ({limits}, symmetric) "
           + ("enforced" if tr.joint_limits else "not enforced")
           + f", {spec.mode} mode, verified within {spec.max_state_error:g} (refined as "
           "needed).", "",
           "| phases | knots per phase | durations [s] | peak torque [N m] | peak speed "
           "[rad/s] | verified error | IPOPT iterations | wall [s] |",
           "|---|---|---|---|---|---|---|---|",
           f"| {traj.n_phases} | {knots} | "
           + ", ".join(f"{d:.2f}" for d in stats["phase_durations"])
           + f" | {np.abs(traj.tau).max():.2f} | {np.abs(traj.v).max():.2f} | "
           f"{ver['max_state_error']:.1e} | {stats['iterations']} | {wall:.0f} |", "",
           f"TVLQR (default weights) in the hybrid simulator on the planning model: "
           f"{ladder['caught']:.0f} of {traj.n_phases} catches, largest hand-to-bar distance "
           f"at a catch {ladder['hand_error'] * 1e3:.2f} mm, peak applied torque "
           f"{ladder['sim_peak_torque']:.2f} N m.", ""]
    if figures:
        FIGURES.mkdir(parents=True, exist_ok=True)
        plot_strobe(traj, FIGURES / "ricmonk_strobe.png", every=4)
        plot_torque(traj, FIGURES / "ricmonk_torques.png")
        out += ["![RicMonk strobe](figures/ricmonk_strobe.png)", "",
                "![RicMonk torques](figures/ricmonk_torques.png)", ""]
    return out


def claims(model: dict[str, dict[str, float]], ladder: dict[str, float] | None) -> list[Claim]:
    """The report's claims, from its results.

    Each published maneuver obeys the URDF to a median residual below
    :data:`RESIDUAL_MEDIAN`; a 5 % heavier :data:`RESOLVED` link raises each median at
    least :data:`RESOLUTION`-fold; the ladder traverse (unless skipped) is a success,
    within its torque, speed and joint limits, and TVLQR makes every catch.
    """
    out = [Claim(f"{name}: median residual {r['median']:.2g} N m, below "
                 f"{RESIDUAL_MEDIAN:g}", r["median"] < RESIDUAL_MEDIAN)
           for name, r in model.items()]
    raised = folds(model, RESOLVED)
    out.append(Claim(f"a 5 % heavier {' or '.join(RESOLVED)} raises every median residual "
                     f"at least {RESOLUTION:g}-fold (least {min(raised):.1f})",
                     min(raised) >= RESOLUTION))
    if ladder is not None:
        out += [Claim("the ladder traverse is a success (converged and verified)",
                      bool(ladder["success"])),
                Claim(f"its torques within the limits (excess {ladder['torque_excess']:.1e} N m)",
                      ladder["torque_excess"] <= 1e-6),
                Claim(f"its speeds within the bound (excess {ladder['speed_excess']:.1e} rad/s)",
                      ladder["speed_excess"] <= 1e-6),
                Claim(f"its joint angles within the limits (excess {ladder['limit_excess']:.1e} "
                      "rad)", ladder["limit_excess"] <= 1e-6),
                count_claim("catches made by TVLQR", int(ladder["caught"]),
                            int(ladder["phases"]))]
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the study; print the Markdown report (and write it with ``--markdown``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bars", type=int, default=5, help="bars of the ladder traverse")
    ap.add_argument("--markdown", type=Path, help="also write the report here")
    ap.add_argument("--save", type=Path, help="save the planned traverse (.npz)")
    ap.add_argument("--quick", action="store_true",
                    help="sections 1 and 2 only (no ladder traverse, no BF)")
    ap.add_argument("--check", action="store_true",
                    help="exit 1 when a claim of the report no longer holds")
    args = ap.parse_args(argv)
    robot = ricmonk_robot()
    lines = ["# RicMonk", "",
             "RicMonk is a real three-link (arm, tail, arm) brachiator of the DFKI RIC "
             "Underactuated Lab (BSD-3-Clause; `robots/LICENSE.ricmonk`, "
             "`robots/PROVENANCE.ricmonk.txt`). `robots/ricmonk.urdf` is their file as "
             "shipped; `ricmonk_robot()` loads it with options only (`grip_joint`, "
             "`torque_limits`, `position_limits`). The published maneuvers in "
             "`tests/data/ricmonk/` are theirs, under the same license.", "",
             "Generated by `python scripts/ricmonk_study.py --markdown docs/ricmonk.md`; "
             "do not edit. "
             + guard_line("python scripts/ricmonk_study.py --check",
                          "python scripts/ricmonk_study.py --quick --check"), ""]
    model = model_results(robot)
    lines += model_section(model) + replay_section(robot)
    ladder = None
    if not args.quick:
        spec = ladder_spec(args.bars)
        traj, wall = plan(spec)
        if args.save:
            traj.save(args.save)
        ladder = ladder_results(spec, traj)
        lines += ladder_section(spec, traj, wall, ladder, figures=args.markdown is not None)
    stated = claims(model, ladder)
    if not args.quick:  # section 4: their BF problem with built-in terms
        from ricmonk_bf import run

        bf_lines, bf_claims = run()
        lines += bf_lines
        stated += bf_claims
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        args.markdown.write_text(text)
    return verdict(stated) if args.check else 0


if __name__ == "__main__":
    sys.exit(main())
