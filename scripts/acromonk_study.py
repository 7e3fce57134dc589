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
``--check`` exits 1 when a claim of the report no longer holds (:func:`claims`).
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

from monkeybar_pin import BarLayout, acromonk_robot, edit_robot, load_scenario, plan_traverse
from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.robot.model import Robot

REPO = Path(__file__).resolve().parents[1]
ROWS = REPO / "tests" / "data" / "acromonk_bf_collocation.csv"
SCENARIO = REPO / "scenarios" / "acromonk.toml"
MOVING = {"hook_1": 1.0419, "link_2": 0.49759, "hook_2": 0.1009}  # [kg], from the URDF
MISMATCH = 0.15
"""The claim: the URDF gives the published plan's accelerations to within this [rad/s^2]."""
RESOLUTION = 10.0
"""The claim: a 5 % mass error of any moving link shows up at least this many times larger."""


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


def model_section(robot: Robot, found: dict[str, float] | None = None) -> list[str]:
    """Section 1: accelerations at the published collocation points.

    ``found`` (if given) receives the mismatch of the URDF (``"nominal"``) and the
    smallest of a 5 % heavier link (``"heavier"``) [rad/s^2].
    """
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
    if found is not None:
        found.update(nominal=nominal, heavier=min(worst))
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


def plan_section(bars: int, schemes: tuple[str, ...],
                 outcomes: list[tuple[str, bool]] | None = None) -> list[str]:
    """Section 3: the ladder scenario with each scheme.

    ``outcomes`` (if given) receives ``(label, success)`` per plan, and last the
    unrefined plan at the scenario's own knots (label ``"unrefined"``).
    """
    base = load_scenario(SCENARIO)
    outcomes = [] if outcomes is None else outcomes
    spacing = float(np.diff(base.layout.array[:, 0])[0])
    limits = "/".join(f"{t:g}" for t in base.robot.torque_limits)
    out = ["## 3. Ladder plans", "",
           f"`scenarios/acromonk.toml` with {bars} bars {spacing:g} m apart, from hanging "
           f"on two bars, elbow limit {limits} N m, torque weight "
           f"{base.transcription.weights.tau:g}, verified refinement (more intervals until "
           f"the re-integrated error is within {base.max_state_error:g}: up to "
           f"{base.refinements} rounds on the phase-by-phase seeds, then up to "
           f"{base.refinements} on the graph).", "",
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
                outcomes.append((f"{scheme}, {catch}", False))
                continue
            outcomes.append((f"{scheme}, {catch}", bool(traj.stats["success"])))
            wall = time.perf_counter() - t0
            knots = [traj.phase_slice(p).stop - traj.phase_slice(p).start
                     for p in range(traj.n_phases)]
            durations = ", ".join(f"{d:.2f}" for d in traj.stats["phase_durations"])
            out.append(f"| {scheme} | {catch} | {traj.stats['status']} | "
                       f"{'+'.join(map(str, knots))} | "
                       f"{durations} | {np.abs(traj.tau).max():.2f} | "
                       f"{traj.verification['max_state_error']:.1e} | {wall:.1f} |")
    unrefined = replace(base, layout=BarLayout.equal(spacing, bars), refinements=0)
    try:
        plan_traverse(unrefined)
        verifies = True
    except PlanningFailed:
        verifies = False
    outcomes.append(("unrefined", verifies))
    return out + ["", f"The paper-sized knot counts ({base.swing_knots} per swing, "
                  f"{base.transcription.scheme} at AcroMonk's own {1e3 * base.transcription.step:g} "
                  "ms step from its scales, `docs/scales.md`, without refinement) "
                  + ("verify" if verifies else "do not verify") + " for AcroMonk; the table "
                  "shows how many knots each scheme needed to reach "
                  f"{base.max_state_error:g}. Wall time includes building the solvers.", ""]


def claims(model: dict[str, float], outcomes: list[tuple[str, bool]]) -> list[Claim]:
    """The report's claims, from its results.

    The URDF gives the published accelerations within :data:`MISMATCH`; a 5 % mass
    error of any moving link shows up at least :data:`RESOLUTION` times larger; every
    ladder plan is a success (converged and verified); the scenario's own knots, at
    the step from the robot's own scales, verify without refinement.
    """
    plans = [(label, ok) for label, ok in outcomes if label != "unrefined"]
    unrefined = dict(outcomes).get("unrefined")
    out = [Claim(f"acceleration mismatch of the URDF {model['nominal']:.3f} rad/s^2, below "
                 f"{MISMATCH:g}", model["nominal"] < MISMATCH),
           Claim(f"a 5 % mass error shows up {model['heavier'] / model['nominal']:.0f} times "
                 f"larger, at least {RESOLUTION:g}",
                 model["heavier"] >= RESOLUTION * model["nominal"]),
           count_claim("ladder plans that are a success", sum(ok for _, ok in plans),
                       len(plans))]
    if unrefined is not None:
        out.append(Claim("the scenario's own knots verify without refinement at the "
                         "robot's own step", unrefined))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the three sections and print (and optionally write) the report."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--published", type=Path, default=None,
                        help="AcroMonk's data/trajectories/direct_collocation folder")
    parser.add_argument("--quick", action="store_true",
                        help="model check and 3 bars with Lobatto only")
    parser.add_argument("--markdown", type=Path, default=None, help="also write the report")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when a claim of the report no longer holds")
    args = parser.parse_args(argv)
    robot = acromonk_robot()
    command = "python scripts/acromonk_study.py" + (" --quick" if args.quick else "") + (
        " --published DIR" if args.published is not None else "")
    lines = ["# AcroMonk", "",
             "AcroMonk is a real two-link brachiator of the DFKI RIC Underactuated Lab "
             "(BSD-3-Clause; `robots/LICENSE.acromonk`). `robots/acromonk.urdf` is derived "
             "from its published URDF by `scripts/derive_acromonk.py`.", "",
             f"Generated by `{command}` (DIR: AcroMonk's "
             "`data/trajectories/direct_collocation`); do not edit. "
             + guard_line("python scripts/acromonk_study.py --check",
                          "python scripts/acromonk_study.py --quick --check"), ""]
    model: dict[str, float] = {}
    outcomes: list[tuple[str, bool]] = []
    lines += model_section(robot, model)
    if args.published is not None:
        lines += published_section(robot, args.published)
    lines += (plan_section(3, ("lobatto5",), outcomes) if args.quick
              else plan_section(6, ("lobatto5", "hermite_simpson"), outcomes))
    text = "\n".join(lines)
    print(text)
    if args.markdown is not None:
        args.markdown.write_text(text)
    return verdict(claims(model, outcomes)) if args.check else 0


if __name__ == "__main__":
    sys.exit(main())
