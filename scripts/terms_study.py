"""User terms on the paper's robot: an obstacle, a power cap and a minimum-work traverse.

Plans the default layout (six bars 1.5 m apart) with the paper's cost, then with
user terms, and measures every plan on its re-integrated motion (each interval
integrated from its knot on numeric Pinocchio, sampled every millisecond): the
smallest distance of any link from the obstacle disc, the peak motor power
``|tau v|`` and the mechanical work ``int sum |tau v| dt``. The minimum-work
traverse is planned from Python and from a scenario file; both give the same
numbers. Writes ``docs/terms_study.md`` (``--out`` to choose another file).

    python scripts/terms_study.py
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from study_checks import Claim, count_claim, guard_line, verdict  # scripts/, beside this

from monkeybar_pin.io.scenario import scenario_from_dict
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import reintegrated_samples
from monkeybar_pin.ocp.transcription import builtin_terms as bt
from monkeybar_pin.ocp.transcription.schemes import get_scheme
from monkeybar_pin.robot.model import nominal_robot
from monkeybar_pin.robot.rerooting import rooted_at

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DISC = ((2.25, -1.4), 0.1, 0.02)
"""Obstacle centre (x, z) [m], radius [m] and margin [m], between bars 1 and 2."""
CAP_FRACTION = 0.6
WORK_WEIGHT = 10.0
SCENARIO = """
[bars]
spacing = 1.5
count = 6

[[terms]]
type = "work"
weight = 10.0
"""


@dataclass(frozen=True)
class Measured:
    """A plan measured on its re-integrated motion (1 ms samples)."""

    work: float
    peak_power: float
    disc_distance: float
    duration: float
    effort: float
    seconds: float
    verified: bool


def _measure(traj: Trajectory, seconds: float) -> Measured:
    source = traj.robot()
    scheme = get_scheme(traj.scheme)
    work, peak, dist = 0.0, 0.0, np.inf
    centre = np.asarray(DISC[0])
    for p in range(traj.n_phases):
        robot = rooted_at(source, traj.grip_hand[p])
        s = traj.phase_slice(p)
        mid = traj.tau_mid[s][:-1] if scheme.uses_midpoint else None
        t, qs, vs, us, _ = reintegrated_samples(robot, traj.scheme, traj.q[s], traj.v[s],
                                                traj.tau[s], np.diff(traj.time[s]), mid)
        power = np.abs(us * (vs @ robot.actuation))
        work += float(np.trapezoid(power.sum(axis=1), t))  # repeated ends add nothing
        peak = max(peak, float(power.max()))
        grip_bar = traj.bars[int(traj.phase_bars[p][0])]
        data = robot.model.createData()
        for q in qs:
            pin.framesForwardKinematics(robot.model, data, q)
            grip = robot.plane.to_plane(data.oMf[robot.frame_id(robot.grip_frame)].translation)
            pts = [robot.plane.to_plane(data.oMi[robot.model.getJointId(j)].translation)
                   for j in robot.chain_joints[1:]]
            pts.append(robot.plane.to_plane(
                data.oMf[robot.frame_id(robot.free_hand_frame)].translation))
            chain = [grip_bar] + [grip_bar + x - grip for x in pts]
            for a, b in zip(chain, chain[1:], strict=False):
                r = np.clip(np.dot(centre - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
                dist = min(dist, float(np.linalg.norm(centre - a - r * (b - a))))
    return Measured(work, peak, dist, float(traj.stats["duration"]),
                    float(traj.stats["total_effort"]), seconds, bool(traj.stats["success"]))


def _plan(spec: TraverseSpec) -> Measured:
    t0 = time.perf_counter()
    traj = plan_traverse(spec)
    return _measure(traj, time.perf_counter() - t0)


def run() -> dict[str, Measured]:
    """Plan and measure every case."""
    robot = nominal_robot()
    six = BarLayout.equal(1.5, 6)
    out = {"default": _plan(TraverseSpec(robot, six))}
    four = BarLayout.equal(1.5, 4)
    out["default, 4 bars"] = _plan(TraverseSpec(robot, four))
    centre, radius, margin = DISC
    out["obstacle, 4 bars"] = _plan(TraverseSpec(robot, four, terms=(
        bt.obstacle_circle(centre, radius, margin),)))
    cap = CAP_FRACTION * out["default"].peak_power
    out["power cap"] = _plan(TraverseSpec(robot, six, terms=(bt.power_cap(cap),)))
    work = bt.mechanical_work(bt.work_smoothing(robot), weight=WORK_WEIGHT)
    out["minimum work (Python)"] = _plan(TraverseSpec(robot, six, terms=(work,)))
    out["minimum work (scenario)"] = _plan(scenario_from_dict(tomllib.loads(SCENARIO)))
    return out


def report(res: dict[str, Measured]) -> str:
    """The study as Markdown."""
    d = res["default"]
    cap = CAP_FRACTION * d.peak_power
    lines = ["# User terms: measured", "",
             "Generated by `scripts/terms_study.py` (see [terms.md](terms.md)); every number",
             "is measured on the re-integrated motion (each interval integrated from its knot",
             "on numeric Pinocchio, 1 ms samples). The paper's robot; six bars 1.5 m apart",
             "unless stated. " + guard_line("python scripts/terms_study.py --check"), "",
             "| plan | verified | work [J] | peak power [W] | closest link to the disc [m] "
             "| duration [s] | effort [N^2 m^2 s] | wall time [s] |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, m in res.items():
        lines.append(f"| {name} | {'yes' if m.verified else 'no'} | {m.work:.2f} | "
                     f"{m.peak_power:.2f} | {m.disc_distance:.4f} | {m.duration:.3f} | "
                     f"{m.effort:.1f} | {m.seconds:.1f} |")
    c, r, margin = DISC
    o, base4 = res["obstacle, 4 bars"], res["default, 4 bars"]
    py, sc = res["minimum work (Python)"], res["minimum work (scenario)"]
    lines += ["",
              f"**Obstacle.** A disc of radius {r} m at {c} (between bars 1 and 2) with a "
              f"{margin} m margin: the default plan's links come within "
              f"{base4.disc_distance:.4f} m of its centre (inside it); with the term every "
              f"link stays {o.disc_distance - r:.4f} m outside it.", "",
              f"**Power cap** at {CAP_FRACTION:.0%} of the default plan's peak "
              f"{d.peak_power:.2f} W, i.e. {cap:.2f} W: the capped plan's peak is "
              f"{res['power cap'].peak_power:.2f} W "
              f"({(res['power cap'].peak_power / cap - 1) * 100:+.2f} % of the cap; the verifier "
              "tolerates 0.1 % of the bound between the nodes).", "",
              f"**Minimum work** (the paper's cost plus {WORK_WEIGHT:g} x the smoothed work): "
              f"{py.work:.2f} J against the default plan's {d.work:.2f} J, "
              f"{(1 - py.work / d.work) * 100:.1f} % less; the scenario form gives "
              f"{sc.work:.2f} J (difference {abs(sc.work - py.work):.2g} J).", ""]
    return "\n".join(lines)


def claims(res: dict[str, Measured]) -> list[Claim]:
    """The report's claims, from its results (measured on the re-integrated motion)."""
    d = res["default"]
    cap = CAP_FRACTION * d.peak_power
    radius = DISC[1]
    d4, ob = res["default, 4 bars"], res["obstacle, 4 bars"]
    py, sc = res["minimum work (Python)"], res["minimum work (scenario)"]
    return [
        count_claim("plans verified", sum(m.verified for m in res.values()), len(res)),
        Claim(f"the default 4-bar plan's links pass through the disc (closest "
              f"{d4.disc_distance:.4f} m from its centre, radius {radius:g} m)",
              d4.disc_distance < radius),
        Claim(f"with the obstacle term every link stays outside the disc (closest "
              f"{ob.disc_distance:.4f} m)", ob.disc_distance > radius),
        Claim(f"the capped plan's peak power {res['power cap'].peak_power:.2f} W is within 0.1 % "
              f"of the cap {cap:.2f} W", res["power cap"].peak_power <= 1.001 * cap),
        Claim(f"the minimum-work traverse uses less work ({py.work:.2f} J) than the default "
              f"plan ({d.work:.2f} J)", py.work < d.work),
        Claim(f"the scenario form gives the Python form's work ({sc.work:.6g} against "
              f"{py.work:.6g} J)", abs(sc.work - py.work) <= 1e-6 * max(1.0, py.work))]


def main() -> int:
    """Run the study and write the report; with ``--check``, check its claims."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).resolve().parents[1] / "docs" / "terms_study.md")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when a claim of the report no longer holds")
    args = parser.parse_args()
    res = run()
    text = report(res)
    args.out.write_text(text)
    print(text)
    return verdict(claims(res)) if args.check else 0


if __name__ == "__main__":
    sys.exit(main())
