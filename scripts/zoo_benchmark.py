"""The robot zoo: every robot planned from the command line with its physical data only.

Each robot gets its URDF, grip joint, actuated joints and its torque, position and
speed limits, nothing else: no scheme, step, knot or weight setting. The step, the
scheme and the weights come from the robot's own scales (``docs/scales.md``). Each
plans 4-5 bars at its own scale (its published ladder where it has one, else bars
0.75 reach apart), from a dead hang where it hangs (two bars for the pendulums that
are drawn standing up), through ``monkeybar plan`` in a subprocess; the plan is then
re-checked by ``monkeybar verify``. Writes ``docs/zoo.md``::

    python scripts/zoo_benchmark.py --markdown docs/zoo.md
    python scripts/zoo_benchmark.py --check --only nominal,small   # what the tests run

``--check`` exits 1 unless every robot is verified (``plan`` exit 0, ``verify``
agrees) or refused (``plan`` exit 3 with its report in ``OUT.failed/``, and
``verify`` on that plan says NOT verified).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
PENDULUMS = Path(pin.__file__).parents[4] / (
    "share/example-robot-data/robots/double_pendulum_description/urdf")
RICMONK_LIMITS = {"virtul_joint_hook_1": [-2.0943951023931953, 2.0943951023931953],
                  "Joint1": [-0.9, 0.9], "Joint3": [-2.8797932657906435, 2.8797932657906435]}


@dataclass(frozen=True)
class ZooRobot:
    """One robot of the zoo: its physical data and its ladder.

    Attributes:
        name: Row name.
        urdf: URDF path.
        spacing: Bar spacing [m].
        bars: Bar count.
        start: ``"dead_hang"`` or ``"two_bars"``.
        robot: ``[robot]`` load options (grip joint, actuated joints, limits).
        limits: ``[transcription]`` limit switches (joint limits, speed).
        note: Where the robot comes from.
    """

    name: str
    urdf: Path
    spacing: float
    bars: int
    start: str = "dead_hang"
    robot: dict[str, Any] = field(default_factory=dict)
    limits: dict[str, Any] = field(default_factory=dict)
    note: str = ""


ZOO = (
    ZooRobot("nominal", ROOT / "robots/brachiator.urdf", 1.5, 5,
             note="the paper's robot, 1 m arms, 25 N m"),
    ZooRobot("acromonk", ROOT / "robots/acromonk.urdf", 0.34, 5,
             note="AcroMonk (DFKI RIC), 0.31 m arms, 3 N m"),
    ZooRobot("ricmonk", ROOT / "robots/ricmonk.urdf", 0.34, 5,
             robot={"grip_joint": "virtul_joint_hook_1", "torque_limits": [6.0, 6.0],
                    "position_limits": RICMONK_LIMITS},
             limits={"joint_limits": True, "max_speed": 12.0},
             note="RicMonk (DFKI RIC) as shipped, arm-tail-arm, 6 N m, 12 rad/s"),
    ZooRobot("double_pendulum", PENDULUMS / "double_pendulum.urdf", 0.2, 4, "two_bars",
             robot={"actuated": ["joint2"]}, note="example-robot-data, drawn upright"),
    ZooRobot("double_pendulum_continuous", PENDULUMS / "double_pendulum_continuous.urdf",
             0.2, 4, "two_bars", robot={"actuated": ["joint2"]},
             note="example-robot-data, continuous joints"),
    ZooRobot("double_pendulum_simple", PENDULUMS / "double_pendulum_simple.urdf", 0.2, 4,
             "two_bars", robot={"actuated": ["joint2"]}, note="example-robot-data"),
    ZooRobot("small", ROOT / "robots/zoo/small.urdf", 0.45, 5,
             note="2 links, 0.3 m, 3 N m (robots/zoo)"),
    ZooRobot("trio", ROOT / "robots/zoo/trio.urdf", 1.1, 5,
             note="3 links 0.6/0.3/0.6 m, 12 N m (robots/zoo)"),
    ZooRobot("quad", ROOT / "robots/zoo/quad.urdf", 0.75, 5,
             note="4 links of 0.25 m, 3 N m (robots/zoo)"),
)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def scenario_text(robot: ZooRobot) -> str:
    """The scenario of ``robot``: physical data, the ladder and the start, nothing else."""
    lines = ["[robot]", f"urdf = {_toml_value(str(robot.urdf))}"]
    tables = {k: v for k, v in robot.robot.items() if isinstance(v, dict)}
    lines += [f"{k} = {_toml_value(v)}" for k, v in robot.robot.items() if k not in tables]
    for name, table in tables.items():
        lines += ["", f"[robot.{name}]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    lines += ["", "[bars]", f"spacing = {robot.spacing!r}", f"count = {robot.bars}",
              "", "[plan]", f"start = {_toml_value(robot.start)}"]
    if robot.limits:
        lines += ["", "[transcription]"] + [f"{k} = {_toml_value(v)}"
                                            for k, v in robot.limits.items()]
    return "\n".join(lines) + "\n"


def _iterations(stats: dict[str, Any]) -> int:
    """Every IPOPT iteration behind a plan: seeds, earlier rounds and the final solves."""
    reports = list(stats.get("phases", [])) + list(stats.get("seed_phases", []))
    reports += list(stats.get("earlier_reports", []))
    if stats.get("report"):
        reports.append(stats["report"])
    return int(sum(r.get("iterations", 0) for r in reports))


def _rounds(stats: dict[str, Any]) -> str:
    """Refinement rounds: per phase (sequential) or seeds per phase + whole-graph rounds."""
    if stats.get("mode") == "sequential":
        return "/".join(str(r) for r in stats.get("refinements", []))
    seeds = "/".join(str(r) for r in stats.get("seed_refinements", []))
    return f"{seeds} + {stats.get('refinement_rounds', 0)}"


def run_robot(robot: ZooRobot, work: Path, timeout: float) -> dict[str, Any]:
    """Plan ``robot`` through ``monkeybar plan`` and re-check it with ``monkeybar verify``."""
    from monkeybar_pin.ocp.result.trajectory import Trajectory

    scenario = work / f"{robot.name}.toml"
    scenario.write_text(scenario_text(robot))
    out = work / robot.name
    cmd = [sys.executable, "-m", "monkeybar_pin", "plan", str(scenario), "--out", str(out),
           "--no-html", "--quiet"]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"robot": robot.name, "outcome": "timed out", "plan_exit": None,
                "wall_time": time.perf_counter() - t0, "reason": f"no answer in {timeout:g} s"}
    wall = time.perf_counter() - t0
    row: dict[str, Any] = {"robot": robot.name, "plan_exit": proc.returncode, "wall_time": wall,
                           "reason": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip()
                           else ""}
    folder = out if proc.returncode == 0 else out.with_name(out.name + ".failed")
    npz = folder / "trajectory.npz"
    if npz.exists():
        traj = Trajectory.load(npz)
        ver = subprocess.run([sys.executable, "-m", "monkeybar_pin", "verify", str(npz)],
                             capture_output=True, text=True, timeout=timeout)
        row.update(verify_exit=ver.returncode, error=traj.verification["max_state_error"],
                   tolerance=traj.verification.get("tolerance"),
                   iterations=_iterations(traj.stats), rounds=_rounds(traj.stats),
                   knots="/".join(str(int(np.count_nonzero(traj.phase == p)))
                                  for p in range(traj.n_phases)),
                   scheme=traj.scheme, step=traj.scenario.get("dt_goal"),
                   tau_weight=(traj.scenario.get("weights") or {}).get("tau"),
                   success=bool(traj.stats.get("success")))
    if proc.returncode == 0:
        row["outcome"] = "verified"
    elif proc.returncode == 3:
        row["outcome"] = "refused"
    else:
        row["outcome"] = f"exit {proc.returncode}"
    return row


def holds(row: dict[str, Any]) -> bool:
    """Verified or refused, with ``plan`` and ``verify`` agreeing on the written plan."""
    if row["outcome"] == "verified":
        return bool(row.get("success")) and row.get("verify_exit") == 0
    if row["outcome"] == "refused":
        return row.get("verify_exit") in (None, 1) and not row.get("success", False)
    return False


def markdown(rows: list[dict[str, Any]], command: str, load: tuple[float, float] | None = None,
             ) -> str:
    """The ``docs/zoo.md`` report (``load``: the machine's 1-minute load at start and end)."""
    verified = sum(r["outcome"] == "verified" for r in rows)
    refused = sum(r["outcome"] == "refused" for r in rows)
    lines = [
        "# The robot zoo", "",
        "Generated by `python scripts/zoo_benchmark.py --markdown docs/zoo.md`; guarded by",
        "`python scripts/zoo_benchmark.py --check` (every robot verified or refused, `plan`",
        "and `verify` agreeing). Each robot is planned by `monkeybar plan` with its physical",
        "data only (URDF, grip joint, actuated joints, torque, position and speed limits):",
        "the step, the scheme and the weights come from its own scales (`docs/scales.md`).",
        "", f"Run: `{command}`. {verified} of {len(rows)} robots verified, {refused} refused."
        + ("" if load is None else f" Wall times on {os.cpu_count()} cores at a load average "
           f"of {load[0]:.1f} (start) and {load[1]:.1f} (end)."),
        "", "| robot | about | bars | outcome | verified error | wall [s] | iterations | "
        "knots per phase | refinement rounds | scheme, step [s], torque weight |",
        "|---|---|---|---|---|---|---|---|---|---|"]
    by_name = {r.name: r for r in ZOO}
    for r in rows:
        z = by_name[r["robot"]]
        err = f"{r['error']:.2e}" if "error" in r else "-"
        setting = (f"{r.get('scheme', '-')}, {r.get('step', '-')}, "
                   f"{r['tau_weight']:.3g}" if r.get("tau_weight") is not None else "-")
        outcome = r["outcome"] + ("" if r["outcome"] == "verified" else f": {r['reason']}")
        lines.append(f"| {r['robot']} | {z.note} | {z.bars} x {z.spacing:g} m, {z.start} | "
                     f"{outcome} | {err} | {r['wall_time']:.1f} | {r.get('iterations', '-')} | "
                     f"{r.get('knots', '-')} | {r.get('rounds', '-')} | {setting} |")
    lines += ["", "Refinement rounds: per phase (sequential plans), or the phase-by-phase "
              "seeds' rounds + the whole-graph rounds (graph plans). Iterations count every "
              "IPOPT iteration behind the plan (seeds, retries that were kept, refinement).", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the zoo; print a table, write the report, check the claim."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated robot names (default: all)")
    ap.add_argument("--timeout", type=float, default=1800.0, help="per robot [s]")
    ap.add_argument("--markdown", type=Path, help="write the report here")
    ap.add_argument("--json", type=Path, help="write the rows here")
    ap.add_argument("--check", action="store_true",
                    help="exit 1 unless every robot is verified or refused")
    args = ap.parse_args(argv)
    names = args.only.split(",") if args.only else [z.name for z in ZOO]
    unknown = sorted(set(names) - {z.name for z in ZOO})
    if unknown:
        print(f"zoo_benchmark: unknown robot(s) {', '.join(unknown)}", file=sys.stderr)
        return 2
    rows = []
    start_load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="mbp-zoo-") as tmp:
        for z in ZOO:
            if z.name in names:
                row = run_robot(z, Path(tmp), args.timeout)
                rows.append(row)
                print(f"{row['robot']:28s} {row['outcome']:10s} error {row.get('error', float('nan')):.2e} "
                      f"wall {row['wall_time']:7.1f} s  iterations {row.get('iterations', '-')}  "
                      f"knots {row.get('knots', '-')}  rounds {row.get('rounds', '-')}", flush=True)
    command = "python scripts/zoo_benchmark.py" + (f" --only {args.only}" if args.only else "")
    if args.markdown:
        args.markdown.write_text(markdown(rows, command, (start_load, os.getloadavg()[0])))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    bad = [r["robot"] for r in rows if not holds(r)]
    if args.check and bad:
        print(f"zoo_benchmark: neither verified nor refused: {', '.join(bad)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
