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

Prints Markdown; ``--markdown PATH`` also writes it (``docs/ricmonk.md``).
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
from monkeybar_pin.ocp.trajectory import Trajectory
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


def model_section(robot: Robot) -> list[str]:
    """Section 1: the published rows against the URDF's inverse dynamics."""
    out = ["## 1. Model against RicMonk's own plans", "",
           "`M(q) a + b(q, v) - S tau` of `robots/ricmonk.urdf` at every published row "
           "(the hook's entry must be 0, the motors' entries are the torque mismatch) [N m]. "
           "The rows sample the Drake plan's interpolant between its knots, so a "
           "residual of the interpolation remains where the accelerations peak.", "",
           "| maneuver | rows | peak accel. [rad/s^2] | median | largest | "
           + " | ".join(f"median, {k} 5 % heavier" for k in MOVING) + " |",
           "|---|---|---|---|---|" + "---|" * len(MOVING)]
    heavier = {k: edit_robot(robot, masses={k: 1.05 * m}) for k, m in MOVING.items()}
    for name, label in MANEUVERS.items():
        rows = published(name)
        res = residual(robot, rows)
        worse = [float(np.median(residual(h, rows))) for h in heavier.values()]
        out.append(f"| {name} ({label}) | {len(rows['t'])} | {np.abs(rows['a']).max():.0f} | "
                   f"{np.median(res):.1e} | {res.max():.3f} | "
                   + " | ".join(f"{w:.1e}" for w in worse) + " |")
    return out + ["", "The published plans obey the URDF's dynamics to a median of at most "
                  "2.4e-3 N m; a 5 % mass error on the tail or on hook_2 raises the median 5 "
                  "to 90-fold, so the check resolves the model (hook_1, whose mass sits near "
                  "the grip axis, barely shows).", ""]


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


def replay_section(robot: Robot) -> list[str]:
    """Section 2: the published maneuvers re-integrated open loop."""
    out = ["## 2. Published maneuvers re-integrated on the model", "",
           "From each maneuver's first state with its own torques (linear between the "
           "100 Hz rows), DOP853 at 1e-10:", "",
           "| maneuver | duration [s] | end drift, angles [rad] | end drift, velocities "
           "[rad/s] |", "|---|---|---|---|"]
    for name in MANEUVERS:
        duration, dq, dv = replay(robot, published(name))
        out.append(f"| {name} | {duration:.2f} | {dq:.3f} | {dv:.3f} |")
    return out + ["", "Open loop, the drift is the plans' own discretization error (35 to "
                  "60 knots over 2 to 3.5 s for a robot whose light arm reaches hundreds "
                  "of rad/s^2) grown along the swing; RicMonk runs them under feedback.", ""]


def ladder_spec(bars: int) -> TraverseSpec:
    """``scenarios/ricmonk.toml`` over ``bars`` bars: dead hang, 0.34 m, 6 N m, 12 rad/s."""
    return replace(load_scenario(SCENARIO), layout=BarLayout.equal(SPACING, bars))


def plan(bars: int) -> tuple[Trajectory, float]:
    """The ladder traverse and its wall time [s] (solver builds included)."""
    t0 = time.perf_counter()
    traj = plan_traverse(ladder_spec(bars))
    return traj, time.perf_counter() - t0


def ladder_section(traj: Trajectory, wall: float, figures: bool) -> list[str]:
    """Section 3: the verified traverse, and TVLQR tracking on the exact model."""
    ver, stats = traj.verification, traj.stats
    knots = "+".join(str(int(np.sum(traj.phase == p))) for p in range(traj.n_phases))
    sim = simulate(traj, TVLQRController.from_trajectory(traj))
    caught = sum(sim.caught)
    worst = max(ph.hand_error for ph in sim.phases)
    out = ["## 3. Ladder traverse", "",
           f"From dead hang below bar 0 over {len(traj.bars)} bars {SPACING} m apart "
           "(swing-up, then bar to bar), rest catches, five-node Lobatto, torque weight "
           "100, motors limited to 6 N m and 12 rad/s (`Transcription(max_speed=12)`), "
           "joint limits of the published plans (hook 2.09 rad, tail 0.9 rad, arm 2 "
           "2.88 rad) enforced, sequential mode with verified refinement.", "",
           "| phases | knots per phase | durations [s] | peak torque [N m] | peak speed "
           "[rad/s] | verified error | IPOPT iterations | wall [s] |",
           "|---|---|---|---|---|---|---|---|",
           f"| {traj.n_phases} | {knots} | "
           + ", ".join(f"{d:.2f}" for d in stats["phase_durations"])
           + f" | {np.abs(traj.tau).max():.2f} | {np.abs(traj.v).max():.2f} | "
           f"{ver['max_state_error']:.1e} | {stats['iterations']} | {wall:.0f} |", "",
           f"TVLQR (default weights) in the hybrid simulator on the planning model: "
           f"{caught} of {traj.n_phases} catches, largest hand-to-bar distance at a catch "
           f"{worst * 1e3:.2f} mm, peak applied torque {sim.peak_torque:.2f} N m.", ""]
    if figures:
        FIGURES.mkdir(parents=True, exist_ok=True)
        plot_strobe(traj, FIGURES / "ricmonk_strobe.png", every=4)
        plot_torque(traj, FIGURES / "ricmonk_torques.png")
        out += ["![RicMonk strobe](figures/ricmonk_strobe.png)", "",
                "![RicMonk torques](figures/ricmonk_torques.png)", ""]
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the study; print the Markdown report (and write it with ``--markdown``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bars", type=int, default=5, help="bars of the ladder traverse")
    ap.add_argument("--markdown", type=Path, help="also write the report here")
    ap.add_argument("--save", type=Path, help="save the planned traverse (.npz)")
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
             "do not edit.", ""]
    lines += model_section(robot) + replay_section(robot)
    traj, wall = plan(args.bars)
    if args.save:
        traj.save(args.save)
    lines += ladder_section(traj, wall, figures=args.markdown is not None)
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        args.markdown.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
