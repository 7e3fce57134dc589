"""AcroMonk, a real brachiator, through monkeybar_pin: model check and ladder plans.

1. Model: at the collocation points of AcroMonk's published back-forward swing
   (``tests/data/acromonk_bf_collocation.csv``), the accelerations of that plan
   against Pinocchio's forward dynamics of ``robots/acromonk.urdf``, and against the
   same URDF with one moving link 5 % heavier (how finely the check resolves).
2. Published plans (with ``--published DIR``, AcroMonk's
   ``data/trajectories/direct_collocation`` files): each re-integrated on our model
   from its first state with its own torque (linear between samples): the drift at
   its end shows how well 20 Hermite-Simpson knots hold AcroMonk's fast dynamics.
3. Ladder plans: ``scenarios/acromonk.toml`` (hanging from two bars, 0.34 m bars,
   3 N m) with Lobatto and with Hermite-Simpson, each with verified refinement.

Prints Markdown; ``--markdown PATH`` also writes it (``docs/acromonk.md``).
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

from monkeybar_pin import BarLayout, acromonk_robot, edit_robot, load_scenario, plan_traverse
from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.robot.model import Robot

REPO = Path(__file__).resolve().parents[1]
ROWS = REPO / "tests" / "data" / "acromonk_bf_collocation.csv"
SCENARIO = REPO / "scenarios" / "acromonk.toml"
MOVING = {"hook_1": 1.0419, "link_2": 0.49759, "hook_2": 0.1009}  # [kg], from the URDF


def _columns(path: Path) -> dict[str, np.ndarray]:
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    d = np.loadtxt(lines[1:], delimiter=",")  # after the header
    return {"t": d[:, 0], "q": d[:, [1, 5]], "v": d[:, [2, 6]], "a": d[:, [3, 7]],
            "tau": d[:, 9]}


def mismatch(robot: Robot, rows: dict[str, np.ndarray]) -> float:
    """Largest |a_plan - aba(q, v, tau)| over ``rows`` [rad/s^2]."""
    data = robot.model.createData()
    return max(float(np.abs(a - pin.aba(robot.model, data, q, v, np.array([0.0, u]))).max())
               for q, v, a, u in zip(rows["q"], rows["v"], rows["a"], rows["tau"], strict=True))


def model_section(robot: Robot) -> list[str]:
    """Section 1: accelerations at the published collocation points."""
    rows = _columns(ROWS)
    out = ["## 1. Model against AcroMonk's own plan", "",
           f"{len(rows['t'])} rows of the published back-forward swing at its collocation "
           "points (knots and interval midpoints, each within 0.5 ms); the plan's",
           f"accelerations reach {np.abs(rows['a']).max():.0f} rad/s^2.", "",
           "| model | largest acceleration mismatch [rad/s^2] |", "|---|---|",
           f"| `robots/acromonk.urdf` | {mismatch(robot, rows):.3f} |"]
    nominal, worst = mismatch(robot, rows), []
    for link, mass in MOVING.items():
        heavier = edit_robot(robot, masses={link: 1.05 * mass})
        worst.append(mismatch(heavier, rows))
        out.append(f"| {link} 5 % heavier | {worst[-1]:.3f} |")
    return out + ["", f"The URDF's dynamics are the plan's to within the rows' time offset; "
                  f"a 5 % mass error shows up {min(worst) / nominal:.0f} times larger.", ""]


def replay(robot: Robot, path: Path) -> tuple[float, float, float]:
    """(duration [s], end drift of the angles [rad], of the velocities [rad/s])."""
    rows = _columns(path)
    model, data, t = robot.model, robot.model.createData(), rows["t"]

    def rhs(s: float, x: np.ndarray) -> np.ndarray:
        tau = np.array([0.0, np.interp(s, t, rows["tau"])])
        return np.concatenate([x[2:], pin.aba(model, data, x[:2], x[2:], tau)])

    x0 = np.concatenate([rows["q"][0], rows["v"][0]])
    sol = solve_ivp(rhs, (t[0], t[-1]), x0, method="DOP853", rtol=1e-10, atol=1e-10,
                    max_step=0.005)
    end = sol.y[:, -1] - np.concatenate([rows["q"][-1], rows["v"][-1]])
    return float(t[-1] - t[0]), float(np.abs(end[:2]).max()), float(np.abs(end[2:]).max())


def published_section(robot: Robot, folder: Path) -> list[str]:
    """Section 2: the published plans re-integrated on our model."""
    out = ["## 2. Published plans re-integrated on the model", "",
           "From each plan's first state with its own torque (linear between samples), "
           "DOP853 at 1e-10:", "",
           "| plan | samples | duration [s] | end drift, angles [rad] | "
           "end drift, velocities [rad/s] |", "|---|---|---|---|---|"]
    for path in sorted(folder.glob("*_traj*.csv")):
        duration, dq, dv = replay(robot, path)
        samples = sum(1 for _ in path.open()) - 1
        out.append(f"| {path.name} | {samples} | {duration:.2f} | {dq:.3f} | {dv:.3f} |")
    return out + ["", "The drift is each plan's own discretization error (20 Hermite-Simpson "
                  "knots for a swing whose accelerations reach tens of rad/s^2), grown along "
                  "the swing; an end drift of more than pi rad means the re-integrated robot "
                  "tumbled away from the plan.", ""]


def plan_section(bars: int, schemes: tuple[str, ...]) -> list[str]:
    """Section 3: the ladder scenario with each scheme."""
    base = load_scenario(SCENARIO)
    out = ["## 3. Ladder plans", "",
           f"`scenarios/acromonk.toml` with {bars} bars 0.34 m apart, from hanging on two "
           "bars, elbow limit 3 N m, torque weight 100, verified refinement (1.5x the "
           "intervals until the re-integrated error is below 1e-3: up to 3 rounds on the "
           "phase-by-phase seeds, then up to 3 on the graph).", "",
           "| scheme | catch | status | knots per phase | swing durations [s] | "
           "peak torque [N m] | verified error | wall [s] |", "|---|---|---|---|---|---|---|---|"]
    for scheme in schemes:
        for catch in ("rest", "impact"):
            spec = replace(base, layout=BarLayout.equal(0.34, bars), catch=catch,
                           transcription=replace(base.transcription, scheme=scheme))
            t0 = time.perf_counter()
            try:
                traj = plan_traverse(spec)
            except PlanningFailed as err:
                out.append(f"| {scheme} | {catch} | {err.status} | | | | | "
                           f"{time.perf_counter() - t0:.1f} |")
                continue
            wall = time.perf_counter() - t0
            knots = [traj.phase_slice(p).stop - traj.phase_slice(p).start
                     for p in range(traj.n_phases)]
            durations = ", ".join(f"{d:.2f}" for d in traj.stats["phase_durations"])
            out.append(f"| {scheme} | {catch} | converged | {'+'.join(map(str, knots))} | "
                       f"{durations} | {np.abs(traj.tau).max():.2f} | "
                       f"{traj.verification['max_state_error']:.1e} | {wall:.1f} |")
    return out + ["", "The paper-sized knot counts (20 per swing) do not verify for AcroMonk; "
                  "the table shows how many knots each scheme needed to reach 1e-3. Wall "
                  "time includes building the solvers.", ""]


def main(argv: list[str] | None = None) -> int:
    """Run the three sections and print (and optionally write) the report."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--published", type=Path, default=None,
                        help="AcroMonk's data/trajectories/direct_collocation folder")
    parser.add_argument("--quick", action="store_true",
                        help="model check and 3 bars with Lobatto only")
    parser.add_argument("--markdown", type=Path, default=None, help="also write the report")
    args = parser.parse_args(argv)
    robot = acromonk_robot()
    command = "python scripts/acromonk_study.py" + (" --quick" if args.quick else "") + (
        " --published DIR" if args.published is not None else "")
    lines = ["# AcroMonk", "",
             "AcroMonk is a real two-link brachiator of the DFKI RIC Underactuated Lab "
             "(BSD-3-Clause; `robots/LICENSE.acromonk`). `robots/acromonk.urdf` is derived "
             "from its published URDF by `scripts/derive_acromonk.py`.", "",
             f"Generated by `{command}` (DIR: AcroMonk's "
             "`data/trajectories/direct_collocation`); do not edit.", ""]
    lines += model_section(robot)
    if args.published is not None:
        lines += published_section(robot, args.published)
    lines += (plan_section(3, ("lobatto5",)) if args.quick
              else plan_section(6, ("lobatto5", "hermite_simpson")))
    text = "\n".join(lines)
    print(text)
    if args.markdown is not None:
        args.markdown.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
