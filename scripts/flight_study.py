"""Ricochetal brachiation: a gap beyond the reach crossed in flight, and a gap both can cross.

Plans, with ``allow_flight``, a ladder whose one gap is 1.25 times the robot's reach
(the nominal robot from a dead hang, and the zoo's small robot), and checks that the
gap is crossed by a release, a flight and a catch while the other steps stay swings,
every phase verified on numeric Pinocchio. Then, for a gap within the reach (0.9
reaches, so that both can cross it), plans the same traverse continuously (a swing
across the gap) and ricochetally (a release, a flight and a catch across it) and
compares effort, duration and peak torque, of the crossing and of the whole traverse.
On every flight the centre of mass of the re-integrated motion is checked to be
ballistic. Writes ``docs/flight.md`` (``--out`` to choose another file).

    python scripts/flight_study.py [--check]
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from study_checks import Claim, guard_line, verdict  # scripts/, beside this

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.flight_assemble import phase_kinds
from monkeybar_pin.ocp.planning.flight_plan import plan_flight
from monkeybar_pin.ocp.planning.flight_unit import RELEASE_REACHES
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.flight_verify import reintegrate_flight
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.robot.dynamics import free_root_model
from monkeybar_pin.robot.model import Robot, load_robot, nominal_robot, robots_dir
from monkeybar_pin.robot.rerooting import rooted_at
from monkeybar_pin.tracking.perturb import monte_carlo
from monkeybar_pin.viz.plots import plot_strobe

GAP = 1.25
"""The gap beyond the reach [reaches]."""
SHARED_GAP = 0.9
"""The gap both plans cross [reaches]."""
SIDE = 0.7
"""The other spacings of the comparison traverse [reaches]."""
LADDER = 0.75
"""The other spacings of the acceptance ladder [reaches]."""
TOLERANCE = 1e-3
TRIALS = 10
"""Perturbed plants the nominal ladder is tracked on (the default perturbations)."""
OBJECTIVES = ("quadratic", "effort", "min_time")
"""The objectives both plans of the shared gap are solved with."""
PLANS = ("continuous, rest catches", "continuous, impact catches", "ricochetal")


@dataclass
class Plan:
    """One plan and what was measured on it."""

    name: str
    traj: Trajectory
    wall: float

    @property
    def error(self) -> float:
        """Largest re-integrated state error of the plan [rad, rad/s]."""
        return float(self.traj.verification["max_state_error"])

    @property
    def kinds(self) -> list[str]:
        """Kind of each phase: ``swing``, ``release`` or ``flight``."""
        return list(self.traj.verification.get("phase_kinds", ["swing"] * self.traj.n_phases))

    def totals(self, phases: list[int] | None = None) -> tuple[float, float, float]:
        """Effort [N^2 m^2 s], duration [s] and peak |torque| [N m] of ``phases`` (all)."""
        phases = list(range(self.traj.n_phases)) if phases is None else phases
        efforts = self.traj.stats["phase_efforts"]
        durations = self.traj.stats["phase_durations"]
        peak = 0.0
        for p in phases:
            s = self.traj.phase_slice(p)
            tau = np.abs(np.vstack([self.traj.tau[s], self.traj.tau_mid[s][:-1]]))
            peak = max(peak, float(np.nanmax(tau)))
        return (float(sum(efforts[p] for p in phases)), float(sum(durations[p] for p in phases)),
                peak)


def ballistic_residual(traj: Trajectory) -> float:
    """Largest deviation [m] of the flights' re-integrated centre of mass from a free fall.

    Each interval is integrated from its knot on numeric Pinocchio and sampled; on each,
    the centre of mass must move as ``c0 + v0 t - g t^2 / 2`` (a line after adding
    ``g t^2 / 2`` to its height).
    """
    robot = traj.robot()
    worst = 0.0
    for p, kind in enumerate(phase_kinds(traj)):
        if kind != "flight":
            continue
        s = traj.phase_slice(p)
        rooted = rooted_at(robot, traj.grip_hand[p])
        root = traj.flight_root[s]
        _, pieces = reintegrate_flight(rooted, traj.scheme, np.hstack([root[:, :2], traj.q[s]]),
                                       np.hstack([root[:, 2:4], traj.v[s]]), traj.tau[s],
                                       np.diff(traj.time[s]), traj.tau_mid[s][:-1], samples=6)
        model = free_root_model(rooted)
        data = model.createData()
        g = float(np.linalg.norm(model.gravity.linear))
        for x in pieces:  # each interval, integrated from its knot
            com = np.array([pin.centerOfMass(model, data, row[1:rooted.nq + 3]) for row in x])
            t = x[:, 0]
            for c in (com @ rooted.plane.horizontal,
                      com @ rooted.plane.vertical + 0.5 * g * t**2):
                worst = max(worst, float(np.max(np.abs(c - np.polyval(np.polyfit(t, c, 1),
                                                                      t)))))
    return worst


def _timed(name: str, make: Any) -> Plan:
    t0 = time.perf_counter()
    traj = make()
    return Plan(name, traj, time.perf_counter() - t0)


def run() -> dict[str, Any]:
    """Plan every case of the study."""
    out: dict[str, Any] = {}
    for key, robot in (("nominal", nominal_robot()),
                       ("small", load_robot(robots_dir() / "zoo" / "small.urdf"))):
        r = robot.reach
        layout = BarLayout.from_spacings([LADDER * r, LADDER * r, GAP * r, LADDER * r])
        spec = TraverseSpec(robot, layout, allow_flight=True)
        out[f"ladder_{key}"] = _timed(f"{robot.name}: ladder with a {GAP:g}-reach gap",
                                      lambda spec=spec: plan_traverse(spec))
        out[f"robot_{key}"] = robot
    t0 = time.perf_counter()
    out["tracking"] = (monte_carlo(out["ladder_nominal"].traj, trials=TRIALS, seed=0),
                       time.perf_counter() - t0)
    trio = load_robot(robots_dir() / "zoo" / "trio.urdf")
    r = trio.reach
    spec = TraverseSpec(trio, BarLayout.from_spacings([LADDER * r, LADDER * r, GAP * r,
                                                        LADDER * r]), allow_flight=True)
    t0 = time.perf_counter()
    try:
        plan_traverse(spec)
        out["trio"] = ("verified", time.perf_counter() - t0)
    except PlanningFailed as err:
        first = str(err).split(". The plan is kept")[0].split(". Try another")[0]
        out["trio"] = (f"refused ({first})", time.perf_counter() - t0)
    robot = out["robot_nominal"]
    r = robot.reach
    layout = BarLayout.from_spacings([SIDE * r, SHARED_GAP * r, SIDE * r])
    for objective in OBJECTIVES:
        tr = Transcription(objective=objective)
        for catch in ("rest", "impact"):
            spec = TraverseSpec(robot, layout, start="two_bars", mode="sequential",
                                catch=catch, transcription=tr)
            out[(objective, f"continuous, {catch} catches")] = _timed(
                "continuous", lambda spec=spec: plan_traverse(spec))
        spec = TraverseSpec(robot, layout, start="two_bars", mode="sequential",
                            transcription=tr)
        out[(objective, "ricochetal")] = _timed("ricochetal",
                                                lambda spec=spec: plan_flight(spec, gaps=(1,)))
    return out


def _row(name: str, values: tuple[float, float, float]) -> str:
    return f"| {name} | {values[0]:.1f} | {values[1]:.3f} | {values[2]:.2f} |"


def _robot_line(robot: Robot) -> str:
    return (f"{robot.name} (reach {robot.reach:g} m, torque limit "
            f"{float(np.max(robot.torque_limits)):g} N m)")


def report(res: dict[str, Any]) -> str:
    """The markdown report."""
    lines = ["# Ricochetal brachiation: flight phases", "",
             "Generated by `scripts/flight_study.py`. "
             + guard_line("python scripts/flight_study.py --check"), "",
             "With `allow_flight = true` (`TraverseSpec.allow_flight`, `monkeybar plan "
             "--allow-flight`, `[plan] allow_flight = true`), a step whose bar lies beyond the "
             "robot's reach is planned as a swing that ends in a release, a flight of the "
             "floating chain (both hands free; the free planar root dynamics of the bridge, "
             "`dynamics_of(robot, free_root=True)`) and a catch from flight (an inelastic impact "
             "of the free hand on the bar). Every other step stays a swing, and a traverse "
             "without such a gap is planned exactly as without the option.", "",
             "## How a ricochetal step is transcribed", "",
             "- **Release** (`ocp/transcription/flight_edges.py`, `ReleaseEdge`): the flight "
             "starts from the "
             "swing's last state, `q_f = [0, 0, q]`, `v_f = [0, 0, v]` (the released hand on "
             "the bar, at rest): positions, velocities, the hands' velocities and the momentum "
             "are continuous.",
             "- **The hand pulls on the bar until it lets go**: the bar's force on the hand is "
             "the root rows of `M_f a_f + b_f` on the free-root model with the hand held; its "
             "component along the first link (the arm tension) is kept at least 1 % of the "
             "robot's weight at every knot and collocation node of the swing before the release, "
             "and checked `>= 0` on the re-integrated swing (numeric Pinocchio RNEA) by the "
             "planner and by `monkeybar verify`.",
             "- **Flight** (`ocp/transcription/flight.py`): DIRCOL of the free-root ABA with the "
             "torques "
             "`S tau` (the grip row passive), the phase's own scheme; the free hand ends on the "
             "target bar. Only gravity acts on the chain: its centre of mass is ballistic and "
             "the torques only shape the posture. The cost is the torque term of the objective "
             "(and the step drift); flights are re-integrated on numeric Pinocchio "
             "(`pinocchio.aba` on `free_root_model`) like every other phase.",
             "- **Catch from flight** (`FlightCatch`): the KKT impact system of `ImpactCatch`, "
             "from the whole flight velocity; the next swing starts from the swapped angles and "
             "the post-impact velocities (`max_impulse` bounds the impulse).",
             "- **Solving**: the steps are solved in order, each from the end of the previous "
             "one through its edge; a swing by the retry ladder and its verified refinement, a "
             "ricochetal step as one NLP over its swing and its flight, refined until both "
             "verify. In graph mode (the default) the solved steps then start one NLP over the "
             "whole traverse (`ocp/planning/flight_graph.py`), kept when it converges, every phase "
             "verifies and its objective is no higher; otherwise the steps are the plan. The "
             "guess of a ricochetal step swings to the catch pose that reaches "
             f"{RELEASE_REACHES[0]:g} of the reach towards the target, then glides in that "
             "pose to the bar (then, if IPOPT fails, "
             + " and ".join(f"{f:g}" for f in RELEASE_REACHES[1:]) + ").", ""]
    lines += ["## A gap of 1.25 reaches", "",
              "| robot | phases | max state error | least arm tension [N] | COM off free fall "
              "[m] | wall [s] |", "|---|---|---|---|---|---|"]
    for key in ("nominal", "small"):
        plan, robot = res[f"ladder_{key}"], res[f"robot_{key}"]
        lines.append(f"| {_robot_line(robot)} | {', '.join(plan.kinds)} | {plan.error:.2e} | "
                     f"{plan.traj.verification['min_grip_tension']:.3g} | "
                     f"{ballistic_residual(plan.traj):.1e} | {plan.wall:.1f} |")
    lines += ["", f"Both ladders have five bars, spacings {LADDER:g}, {LADDER:g}, {GAP:g} and "
              f"{LADDER:g} reaches, from a dead hang under bar 0: the third step is found beyond "
              "the reach and crossed in flight, the others are swings with rest catches. The "
              "nominal robot's plan (flight knots dashed in red):", "",
              "![flight strobe](figures/flight_strobe.png)", ""]
    lines += [f"## A gap both can cross ({SHARED_GAP:g} reaches)", "",
              f"{_robot_line(res['robot_nominal'])}, holding bar 1 with the free hand on bar 0 "
              f"(spacings {SIDE:g}, {SHARED_GAP:g}, {SIDE:g} reaches): the gap from bar 1 to "
              "bar 2 crossed by a swing (with rest catches, or impact catches), then by a "
              "release, a flight and a catch (rest catch at the last bar); the step to bar 3 is "
              "a swing that ends at rest in every plan. Each plan is solved with each "
              "objective (the paper's quadratic cost, the effort `int tau^2 dt`, the minimum "
              "time); the crossing is the first swing of a continuous plan, the swing and the "
              "flight of the ricochetal one.", "",
              "| objective | plan | crossing: effort [N^2 m^2 s] | duration [s] | peak torque "
              "[N m] | whole traverse: effort | duration [s] | peak torque [N m] | max state "
              "error |", "|---|---|---|---|---|---|---|---|---|"]
    for objective in OBJECTIVES:
        for name in PLANS:
            plan = res[(objective, name)]
            cross = plan.totals(_crossing(plan))
            whole = plan.totals()
            lines.append(f"| {objective} | {name} | {cross[0]:.2f} | {cross[1]:.3f} | "
                         f"{cross[2]:.2f} | {whole[0]:.2f} | {whole[1]:.3f} | {whole[2]:.2f} | "
                         f"{plan.error:.1e} |")
    impulses = [float(np.linalg.norm(res[(o, "ricochetal")].traj.verification[
        "catch_impulses"][0])) for o in OBJECTIVES]
    lines += ["", "The catch impulse of the ricochetal step: "
              + ", ".join(f"{o} {i:.2f} N s" for o, i in zip(OBJECTIVES, impulses, strict=True))
              + ".", ""]
    lines += _findings(res) + _tracking(res) + _limits(res)
    return "\n".join(lines) + "\n"


def _crossing(plan: Plan) -> list[int]:
    """The phases that cross the shared gap: the first swing, or the swing and the flight."""
    return [0, 1] if "flight" in plan.kinds else [0]


def _cross(res: dict[str, Any], objective: str, name: str) -> tuple[float, float, float]:
    plan = res[(objective, name)]
    return plan.totals(_crossing(plan))


def _tracking(res: dict[str, Any]) -> list[str]:
    report_, wall = res["tracking"]
    plan = res["ladder_nominal"]
    lines = ["## Tracking the leap", "",
             f"The nominal robot's ladder plan tracked in the hybrid simulator on {TRIALS} "
             "perturbed plants (the default `PerturbationSpec` of `monkeybar track`: link "
             "masses and inertias within 10 %, initial angles within 1 degree), by TVLQR and "
             "by the feedforward torques alone. The swing before the flight runs to its "
             "scheduled time and lets go; the flight is simulated on the floating robot and "
             "caught when the free hand meets the bar (the inelastic impact on the plant). "
             "Each cell: the trials whose phase ended in its catch (or release).", "",
             "| controller | " + " | ".join(f"{p}: {k}" for p, k in enumerate(plan.kinds))
             + " | every bar |", "|---|" + "---|" * (len(plan.kinds) + 1)]
    for name, stats in report_.modes.items():
        rates = stats.catch_rates
        lines.append(f"| {name} | " + " | ".join(f"{round(r * TRIALS)}/{TRIALS}" for r in rates)
                     + f" | {round(stats.success_rate * TRIALS)}/{TRIALS} |")
    fly = plan.kinds.index("flight")
    rates = report_.modes["tvlqr"].catch_rates
    others = [round(r * TRIALS) for k, r in enumerate(rates) if k < fly]
    return lines + ["", f"({wall:.0f} s for the {len(report_.modes) * TRIALS} runs.) TVLQR "
                    f"makes each swing and the release before the flight in at least "
                    f"{min(others)} of {TRIALS} trials, the catch from flight in "
                    f"{round(rates[fly] * TRIALS)}: in flight no torque moves the centre of "
                    "mass, so an error at the release (a heavier arm, an early swing) can only "
                    "be met by reshaping the chain towards the bar, and a catch from flight "
                    "that holds under these perturbations needs a margin in the plan (a "
                    "robust or replanned flight), which is not built yet.", ""]


def _limits(res: dict[str, Any]) -> list[str]:
    outcome, wall = res["trio"]
    return ["## Limits", "",
            f"- The zoo's three-link robot (`robots/zoo/trio.urdf`) on the same ladder: "
            f"{outcome} ({wall:.0f} s). A plan that does not verify is refused, never returned.",
            "- A flight keeps no clearance from other bars, and user terms apply to the swings "
            "only.", ""]



def _fastest(ric_t: float, rest_t: float, imp_t: float) -> str:
    """The findings' line on the minimum-time crossings [s], as measured."""
    line = (f"- Fastest crossing: in flight {ric_t:.2f} s, against {rest_t:.2f} s (swing to "
            f"rest) and {imp_t:.2f} s (swing into an impact catch): ")
    if ric_t < min(rest_t, imp_t):
        saved = 100 * (1 - ric_t / min(rest_t, imp_t))
        return line + f"letting go saves {saved:.0f} % of the time."
    return line + (f"letting go saves {100 * (1 - ric_t / rest_t):.0f} % against the swing that "
                   f"must stop at the bar, but the swing into an impact catch, which may hit the "
                   f"bar at speed, is {100 * (1 - imp_t / ric_t):.0f} % quicker still.")

def _findings(res: dict[str, Any]) -> list[str]:
    ric_t, rest_t, imp_t = (_cross(res, "min_time", n)[1] for n in
                            ("ricochetal", *PLANS[:2]))
    ric_e, rest_e, imp_e = (_cross(res, "effort", n)[0] for n in ("ricochetal", *PLANS[:2]))
    whole_r, whole_c = (res[("effort", n)].totals()[0] for n in ("ricochetal", PLANS[0]))
    return ["## Findings", "",
            _fastest(ric_t, rest_t, imp_t),
            f"- Cheapest crossing: in flight {ric_e:.2f} N^2 m^2 s, against {rest_e:.2f} (swing "
            f"to rest) and {imp_e:.2f} (swing into an impact catch): a swing that must stop at "
            "the bar pays for braking, one that may hit it at speed is as cheap as a leap.",
            f"- The whole traverse pays for the leap in the next swing, which starts with the "
            f"post-impact velocity and must end at rest (effort objective: {whole_r:.2f} "
            f"against {whole_c:.2f} N^2 m^2 s for the continuous plan with rest catches).",
            "- The flight's cost has no state terms (a floating chain has no hanging pose to "
            "weight its angles against), so the plans are compared by the measured effort, "
            "duration and peak torque, not by their objectives.", ""]


def claims(res: dict[str, Any]) -> list[Claim]:
    """The report's claims against the results."""
    out = []
    for key in ("nominal", "small"):
        plan = res[f"ladder_{key}"]
        out.append(Claim(f"{key}: the {GAP:g}-reach gap is crossed in flight, the others are "
                         f"swings ({', '.join(plan.kinds)})",
                         plan.kinds == ["swing", "swing", "release", "flight", "swing"]))
        out.append(Claim(f"{key}: verified below {TOLERANCE:g} ({plan.error:.2e})",
                         bool(plan.traj.stats["success"]) and plan.error < TOLERANCE))
        out.append(Claim(f"{key}: the hand pulls on the bar until the release "
                         f"({plan.traj.verification['min_grip_tension']:.3g} N)",
                         plan.traj.verification["min_grip_tension"] >= 0.0))
        res_b = ballistic_residual(plan.traj)
        out.append(Claim(f"{key}: the flight's centre of mass is ballistic ({res_b:.1e} m)",
                         res_b < 1e-7))
    plans = [res[(o, n)] for o in OBJECTIVES for n in PLANS]
    out.append(Claim(f"all {len(plans)} plans of the shared gap verify below {TOLERANCE:g}",
                     all(bool(p.traj.stats["success"]) and p.error < TOLERANCE for p in plans)))
    out.append(Claim("every ricochetal plan crosses the shared gap in flight",
                     all(res[(o, "ricochetal")].kinds == ["release", "flight", "swing"]
                         for o in OBJECTIVES)))
    ric_t, rest_t, imp_t = (_cross(res, "min_time", n)[1] for n in ("ricochetal", *PLANS[:2]))
    out.append(Claim(f"minimum time: the crossing in flight is quicker than a swing that must "
                     f"stop at the bar ({ric_t:.2f} s against {rest_t:.2f} s)", ric_t < rest_t))
    ric_e, rest_e = (_cross(res, "effort", n)[0] for n in ("ricochetal", PLANS[0]))
    out.append(Claim(f"minimum effort: the crossing in flight costs less than a swing to rest "
                     f"({ric_e:.2f} against {rest_e:.2f} N^2 m^2 s)", ric_e < rest_e))
    whole_r, whole_c = (res[("effort", n)].totals()[0] for n in ("ricochetal", PLANS[0]))
    out.append(Claim(f"minimum effort: the whole ricochetal traverse costs more ({whole_r:.2f} "
                     f"against {whole_c:.2f} N^2 m^2 s)", whole_r > whole_c))
    return out


def main() -> int:
    """Run the study and write the report; with ``--check``, check its claims."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).resolve().parents[1] / "docs" / "flight.md")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when a claim of the report no longer holds")
    args = parser.parse_args()
    res = run()
    plot_strobe(res["ladder_nominal"].traj, args.out.parent / "figures" / "flight_strobe.png",
                every=3)
    text = report(res)
    args.out.write_text(text)
    print(text)
    return verdict(claims(res)) if args.check else 0


if __name__ == "__main__":
    sys.exit(main())
