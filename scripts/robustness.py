"""Robustness benchmark: random bar layouts and robots, several seeds, both catches.

A seeded generator draws layouts of 4-8 bars (spacing 0.8-1.95 m, height steps up
to +-0.4 m) and robots (shoulder 0.5-6 kg, each hand 0.5-2 kg, nominal 1 m arms).
Each layout is planned with ``monkeybar plan``'s defaults (``plan_traverse`` of a
default ``TraverseSpec``) for each catch and several seeds (the layout's own seed
and the next ones). Printed: the share of (layout, seed, catch) runs that plan and
verify within their tolerance (``TraverseSpec.max_state_error``), median and p90
wall time (6-bar layouts and all), failure reasons, and what the retry ladder spent.
A sample of the diagnosed failures is re-solved with a long horizon (six pendulum
periods) from many starts, to check that a step called infeasible is. Quality: how
often a plan lands within 1% of the best effort over many seeds, on the paper's nine
traverses and on random layouts.

``--check`` exits 1 when a claim of the report no longer holds (every run planned
and verified, each re-checked diagnosis confirmed); it checks the results just
computed or read back with ``--from-json``.

    python scripts/robustness.py --json out/robustness.json --markdown docs/robustness.md
    python scripts/robustness.py --from-json out/robustness.json --markdown docs/robustness.md
    python scripts/robustness.py --from-json out/robustness.json --check
    python scripts/robustness.py --quick --check
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from paper.cases import traverse_cases  # scripts/paper, next to this script
from study_checks import Claim, count_claim, guard_line, verdict

from monkeybar_pin.errors import PlanningFailed, UnreachableBar
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.guess import goal_configurations
from monkeybar_pin.ocp.planning.horizon import pendulum_period
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.phase import solve_phase
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.verify import DEFAULT_TOLERANCE
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import Robot, nominal_robot

BARS = (4, 8)
"""Fewest and most bars of a generated layout."""
SPACING = (0.8, 1.95)
"""Range of the horizontal bar spacings [m]."""
HEIGHT_STEP = 0.4
"""Largest height step between neighbouring bars [m]."""
SHOULDER_MASS = (0.5, 6.0)
"""Range of the shoulder mass [kg]."""
HAND_MASS = (0.5, 2.0)
"""Range of each hand's mass [kg]."""
WITHIN = 0.01
"""A plan of the quality study is "within" when its effort is at most this much above
the best found (relative)."""


@dataclass(frozen=True)
class LayoutCase:
    """One generated layout and robot.

    Attributes:
        index: Position in the generated set.
        seed: The layout's own plan seed.
        spacings: Horizontal bar spacings [m].
        heights: Bar heights [m].
        masses: Shoulder and hand masses [kg].
    """

    index: int
    seed: int
    spacings: tuple[float, ...]
    heights: tuple[float, ...]
    masses: dict[str, float]

    def robot(self, nominal: Robot) -> Robot:
        """The nominal robot with this case's masses."""
        return edit_robot(nominal, masses=self.masses)

    def layout(self) -> BarLayout:
        """The bars."""
        return BarLayout.from_spacings(self.spacings, self.heights)


def generate(count: int, base_seed: int = 2026) -> list[LayoutCase]:
    """``count`` layouts, each drawn from its own generator seeded by (base_seed, index)."""
    cases = []
    for i in range(count):
        rng = np.random.default_rng([base_seed, i])
        bars = int(rng.integers(BARS[0], BARS[1] + 1))
        spacings = rng.uniform(*SPACING, bars - 1)
        heights = np.concatenate([[0.0], np.cumsum(rng.uniform(-HEIGHT_STEP, HEIGHT_STEP,
                                                               bars - 1))])
        masses = {"shoulder": float(rng.uniform(*SHOULDER_MASS)),
                  "hand1": float(rng.uniform(*HAND_MASS)),
                  "hand2": float(rng.uniform(*HAND_MASS))}
        cases.append(LayoutCase(i, int(rng.integers(0, 10_000)),
                                tuple(round(float(s), 3) for s in spacings),
                                tuple(round(float(h), 3) for h in heights), masses))
    return cases


def run_one(robot: Robot, layout: BarLayout, catch: str, seed: int) -> dict[str, Any]:
    """Plan once with the defaults; the outcome as a row.

    A run counts (``verified``) when the plan is a success: converged and verified
    within the spec's own tolerance, recorded as ``tolerance``. A plan that converged
    above it is refused by the planner (reason ``"verification"``); its error is kept.
    """
    spec = TraverseSpec(robot, layout, catch=catch, seed=seed)
    t0, c0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {"catch": catch, "seed": seed, "bars": len(layout),
                           "tolerance": spec.max_state_error}
    try:
        traj = plan_traverse(spec)
    except (PlanningFailed, UnreachableBar) as err:
        reason = "reach" if isinstance(err, UnreachableBar) else (err.reason or "solver")
        row.update(success=False, verified=False, reason=reason, message=str(err))
        if isinstance(err, PlanningFailed) and err.trajectory is not None:
            row["max_state_error"] = err.trajectory.verification["max_state_error"]
        row["wall"], row["cpu"] = time.perf_counter() - t0, time.process_time() - c0
        row["error"] = err
        return row
    ladder = traj.stats["ladder"]
    row.update(success=bool(traj.stats["success"]), verified=bool(traj.stats["success"]),
               max_state_error=traj.verification["max_state_error"],
               effort=traj.stats["total_effort"], wall=time.perf_counter() - t0,
               cpu=time.process_time() - c0,
               extra_solves=ladder["extra_solves"], extra_time=ladder["extra_time"],
               fallback=ladder["fallback"], reason=None)
    return row


def feasible_after_all(err: PlanningFailed, starts: int = 12) -> bool:
    """Whether the failed step solves with a six-period horizon from many starts."""
    ph = err.phase
    if ph is None:
        return False
    period = pendulum_period(ph.robot)
    solver = SolverOptions(max_iter=3000, verify=False)
    poses = goal_configurations(ph.robot, ph.target)
    for periods in (3.0, 6.0):
        knots = max(ph.knots, int(np.ceil(periods * period / 0.1)) + 1)
        spec = replace(ph, knots=knots, dt_goal=periods * period / (2 * (knots - 1)))
        guesses = [("linear", 0, pose, 1) for pose in poses]
        guesses += [("pump", 0, poses[0], k) for k in (1, 2, 3, 4)]
        guesses += [("noise", s, None, 1) for s in range(starts)]
        for kind, seed, goal, swings in guesses:
            try:
                solve_phase(spec, Transcription(), solver, guess=kind, seed=seed, goal=goal,
                            swings=swings)
                return True
            except PlanningFailed:
                continue
    return False


CONSTRUCTED = {"shoulder limited to 0.3 N m": {"efforts": {"shoulder_joint": 0.3}},
               "shoulder limited to 2 N m": {"efforts": {"shoulder_joint": 2.0}}}
"""Robot edits whose swing-up to a bar 1.5 m away is diagnosed, for the check."""


def constructed_checks(log: str | None = None) -> list[dict[str, Any]]:
    """Plan each :data:`CONSTRUCTED` swing-up; re-check its diagnosed failure."""
    out = []
    for name, edit in CONSTRUCTED.items():
        robot = edit_robot(nominal_robot(), **edit)
        entry: dict[str, Any] = {"case": name}
        try:
            plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 2)))
            entry.update(reason=None, diagnosis="planned")
        except PlanningFailed as err:
            t0 = time.perf_counter()
            entry.update(reason=err.reason, diagnosis=err.diagnosis,
                         feasible_after_all=feasible_after_all(err),
                         check_wall=time.perf_counter() - t0)
        print(f"constructed {name}: {entry}", flush=True)
        out.append(entry)
        if log:
            with open(log, "a") as f:
                f.write(json.dumps({"constructed": entry}, default=float) + "\n")
    return out


def robustness(cases: list[LayoutCase], seeds: int, catches: tuple[str, ...],
               recheck: int, log: str | None = None) -> dict[str, Any]:
    """Every case for every catch and seed; a sample of failures re-checked.

    With ``log``, each row is also appended to that JSON-lines file as it is done.
    """
    nominal, rows, checked = nominal_robot(), [], []
    for case in cases:
        robot, layout = case.robot(nominal), case.layout()
        for catch in catches:
            for k in range(seeds):
                row = run_one(robot, layout, catch, case.seed + k)
                row["layout"], row["warm"] = case.index, k > 0
                err = row.pop("error", None)
                if isinstance(err, PlanningFailed) and len(checked) < recheck:
                    feasible = feasible_after_all(err)
                    checked.append({"layout": case.index, "catch": catch,
                                    "seed": row["seed"], "reason": row["reason"],
                                    "feasible_after_all": feasible})
                rows.append(row)
                if log:
                    with open(log, "a") as f:
                        f.write(json.dumps({"row": row, "checked": checked[-1:]
                                            if err is not None and checked else []},
                                           default=float) + "\n")
                print(f"layout {case.index:3d} ({len(layout)} bars) {catch:6s} seed "
                      f"{row['seed']:5d}: {'ok' if row.get('verified') else row['reason']} "
                      f"{row['wall']:.2f} s", flush=True)
    return {"cases": [asdict(c) for c in cases], "rows": rows, "checked": checked}


def quality(named: dict[str, tuple[Robot, BarLayout]], seeds: int,
            log: str | None = None) -> list[dict[str, Any]]:
    """Per case: efforts over ``seeds`` seeds, and how many land within :data:`WITHIN` of the best.

    With ``log``, each case is also appended to that JSON-lines file as it is done.
    """
    out = []
    for name, (robot, layout) in named.items():
        efforts = []
        for seed in range(seeds):
            try:
                efforts.append(plan_traverse(TraverseSpec(robot, layout, seed=seed))
                               .stats["total_effort"])
            except (PlanningFailed, UnreachableBar):
                efforts.append(float("nan"))
        ok = [e for e in efforts if np.isfinite(e)]
        best = min(ok) if ok else float("nan")
        out.append({"case": name, "seeds": seeds, "best": best, "default": efforts[0],
                    "default_within": bool(efforts[0] <= (1 + WITHIN) * best),
                    "within": sum(e <= (1 + WITHIN) * best for e in ok),
                    "failed": seeds - len(ok)})
        print(f"quality {name}: {out[-1]['within']}/{seeds} within {100 * WITHIN:g}% of "
              f"{best:.2f}",
              flush=True)
        if log:
            with open(log, "a") as f:
                f.write(json.dumps({"quality": out[-1]}) + "\n")
    return out


def _pct(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def summarise(data: dict[str, Any]) -> dict[str, Any]:
    """Success rate, wall-time percentiles, reasons and ladder spending."""
    rows = data["rows"]
    ok = [r for r in rows if r.get("verified")]
    six = [r["wall"] for r in rows if r["bars"] == 6]
    six_cpu = [r["cpu"] for r in rows if r["bars"] == 6]
    six_warm = [r["cpu"] for r in rows if r["bars"] == 6 and r["warm"]]
    catches = sorted({r["catch"] for r in rows})
    per_catch = {c: (sum(r.get("verified", False) for r in rows if r["catch"] == c),
                     sum(r["catch"] == c for r in rows)) for c in catches}
    return {"runs": len(rows), "planned": len(ok), "rate": len(ok) / max(len(rows), 1),
            "per_catch": per_catch, "layouts": len(data["cases"]),
            "median_6": _pct(six, 50), "p90_6": _pct(six, 90),
            "median_6_cpu": _pct(six_cpu, 50), "p90_6_cpu": _pct(six_cpu, 90),
            "median_6_warm": _pct(six_warm, 50), "p90_6_warm": _pct(six_warm, 90),
            "median_all": _pct([r["wall"] for r in rows], 50), "p90_all":
                _pct([r["wall"] for r in rows], 90),
            "reasons": dict(Counter(r["reason"] for r in rows if not r.get("verified"))),
            "laddered": sum(r.get("extra_solves", 0) > 0 for r in ok),
            "extra_solves": sum(r.get("extra_solves", 0) for r in ok),
            "extra_time": sum(r.get("extra_time", 0.0) for r in ok),
            "fallbacks": dict(Counter(r.get("fallback") for r in ok if r.get("fallback"))),
            "total_wall": sum(r["wall"] for r in rows),
            "timing": _timing(data.get("timing", []))}


def _timing(rows: list[dict[str, Any]]) -> dict[str, float] | None:
    """Wall and CPU percentiles of a separate timing pass (6-bar layouts), or ``None``."""
    six = [r for r in rows if r["bars"] == 6]
    if not six:
        return None
    wall, cpu = [r["wall"] for r in six], [r["cpu"] for r in six]
    return {"runs": len(six), "layouts": len({r["layout"] for r in six}),
            "median": _pct(wall, 50), "p90": _pct(wall, 90),
            "median_cpu": _pct(cpu, 50), "p90_cpu": _pct(cpu, 90),
            "verified": sum(bool(r.get("verified")) for r in six)}


def _arm_lengths() -> str:
    """The nominal robot's arm lengths [m], e.g. ``"1"`` (all equal) or ``"1/0.8"``."""
    lengths = sorted({round(v, 6) for v in nominal_robot().link_lengths.values()})
    return "/".join(f"{v:g}" for v in lengths)


def tolerances(rows: list[dict[str, Any]]) -> str:
    """The tolerances the runs were held to, e.g. ``"0.001"``.

    Rows saved before the tolerance was recorded were held to the default.
    """
    held = sorted({float(r.get("tolerance", DEFAULT_TOLERANCE)) for r in rows}) or [
        DEFAULT_TOLERANCE]
    return ", ".join(f"{t:g}" for t in held)


def claims(data: dict[str, Any]) -> list[Claim]:
    """The report's claims, from its results.

    Every run planned and verified (overall and per catch), each verified run within
    its tolerance, every re-checked or constructed diagnosis confirmed (no solution
    found where the planner gave up).
    """
    s, rows = summarise(data), data["rows"]
    out = [count_claim("runs planned and verified", s["planned"], s["runs"])]
    out += [count_claim(f"{catch} catch runs planned and verified", good, n)
            for catch, (good, n) in s["per_catch"].items()]
    ok = [r for r in rows if r.get("verified")]
    out.append(count_claim("verified runs whose error is within their tolerance",
                           sum(r["max_state_error"] <= r.get("tolerance", DEFAULT_TOLERANCE)
                               for r in ok), len(ok)))
    if data["checked"]:
        out.append(count_claim("re-checked diagnosed failures without a solution",
                               sum(not c["feasible_after_all"] for c in data["checked"]),
                               len(data["checked"])))
    diagnosed = [c for c in data.get("constructed", []) if c["reason"] is not None]
    if data.get("constructed"):
        settled = [c for c in data["constructed"]
                   if c["reason"] is not None or c.get("diagnosis") == "planned"]
        out.append(count_claim("constructed torque-starved steps planned or diagnosed",
                               len(settled), len(data["constructed"])))
        if diagnosed:  # a constructed step that plans leaves nothing to confirm
            out.append(count_claim("constructed diagnoses confirmed (no solution)",
                                   sum(not c["feasible_after_all"] for c in diagnosed),
                                   len(diagnosed)))
    return out


def markdown(data: dict[str, Any], command: str, produced_by: str = "",
             check: str = "python scripts/robustness.py --check") -> str:
    """The ``docs/robustness.md`` report; ``check`` is the command guarding its claims."""
    s = summarise(data)
    lines = ["# Robustness", "", f"Generated by `{command}`; do not edit by hand."
             + (f" Data: {produced_by}." if produced_by else ""), "",
             guard_line(check, "python scripts/robustness.py --quick --check"), "",
             "Random layouts from the seeded generator of `scripts/robustness.py`: "
             f"{BARS[0]}-{BARS[1]} bars, spacing {SPACING[0]:g}-{SPACING[1]:g} m, height "
             f"steps up to +-{HEIGHT_STEP:g} m, shoulder {SHOULDER_MASS[0]:g}-"
             f"{SHOULDER_MASS[1]:g} kg, each hand {HAND_MASS[0]:g}-{HAND_MASS[1]:g} kg, "
             f"nominal {_arm_lengths()} m arms. Every layout is planned with the defaults for each "
             "catch and each seed (the layout's own seed and the next ones); a run counts "
             "when it plans and verifies within its tolerance (`max_state_error` "
             f"{tolerances(data['rows'])}). Times per plan: wall time "
             "on a shared two-core machine (other jobs ran alongside, so wall time is "
             "inflated) and the process's CPU time, solver builds included (the first "
             "seed of a layout and catch builds the solvers of its robot; the later seeds "
             "reuse them).", "",
             "| quantity | value |", "|---|---|",
             f"| layouts | {s['layouts']} |", f"| runs (layout, seed, catch) | {s['runs']} |",
             f"| planned and verified | {s['planned']} ({100 * s['rate']:.1f} %) |"]
    for catch, (good, n) in s["per_catch"].items():
        lines.append(f"| {catch} catch | {good} of {n} |")
    lines += [f"| median / p90 wall, 6-bar layouts [s] | {s['median_6']:.2f} / {s['p90_6']:.2f} |",
              f"| median / p90 CPU, 6-bar layouts [s] | {s['median_6_cpu']:.2f} / "
              f"{s['p90_6_cpu']:.2f} |",
              f"| median / p90 CPU, 6-bar layouts, solvers already built [s] | "
              f"{s['median_6_warm']:.2f} / {s['p90_6_warm']:.2f} |",
              f"| median / p90 wall, all [s] | {s['median_all']:.2f} / {s['p90_all']:.2f} |",
              f"| runs where the retry ladder climbed | {s['laddered']} |",
              f"| ladder: extra solves, their solver time [s] | {s['extra_solves']}, "
              f"{s['extra_time']:.1f} |",
              f"| graph fallbacks | {s['fallbacks'] or 'none'} |",
              f"| total wall [s] | {s['total_wall']:.0f} |", ""]
    t = s["timing"]
    if t is not None:
        lines += ["## Wall time on a quiet machine", "",
                  f"A separate pass over the 6-bar layouts of the set ({t['layouts']} layouts, "
                  f"{t['runs']} runs, {t['verified']} verified), with nothing else running, "
                  "in one process in set order, so each layout's first seed builds the "
                  "solvers its knot counts need:", "",
                  "| quantity | value |", "|---|---|",
                  f"| median / p90 wall, 6-bar layouts [s] | {t['median']:.2f} / "
                  f"{t['p90']:.2f} |",
                  f"| median / p90 CPU, 6-bar layouts [s] | {t['median_cpu']:.2f} / "
                  f"{t['p90_cpu']:.2f} |", ""]
    lines += ["## Failures", ""]
    failed = [r for r in data["rows"] if not r.get("verified")]
    if not failed:
        lines.append("None.")
    for r in failed:
        lines.append(f"- layout {r['layout']}, {r['catch']}, seed {r['seed']}: "
                     f"{r['reason']}: {r.get('message', '')[:400]}")
    lines += ["", "## Infeasibility check", "",
              "Failures re-solved over six pendulum periods from many starts:", ""]
    if not data["checked"]:
        lines.append("No diagnosed failure to check.")
    for c in data["checked"]:
        verdict = "solved: the diagnosis was wrong" if c["feasible_after_all"] else "no solution"
        lines.append(f"- layout {c['layout']}, {c['catch']}, seed {c['seed']} "
                     f"({c['reason']}): {verdict}")
    if data.get("constructed"):
        lines += ["", "Constructed failures (the nominal robot's swing-up to a bar 1.5 m away "
                  "with its shoulder torque limited), planned with the defaults and, when "
                  "diagnosed, re-solved the same way:", ""]
    for c in data.get("constructed", []):
        if c["reason"] is None:
            lines.append(f"- {c['case']}: planned (nothing to check)")
            continue
        verdict = ("solved: the diagnosis was wrong" if c["feasible_after_all"]
                   else "no solution, as diagnosed")
        lines.append(f"- {c['case']}: {c['reason']} ({c['diagnosis']}); re-check: {verdict}")
    lines += ["", "## Quality over seeds", "",
              "Efforts of plans over many seeds; `within` counts the seeds whose plan is "
              f"within {100 * WITHIN:g}% of the best effort found, `default` whether seed 0 "
              "is.", "",
              f"| case | seeds | best effort | seed 0 | default within {100 * WITHIN:g}% | "
              f"within {100 * WITHIN:g}% | failed |",
              "|---|---|---|---|---|---|---|"]
    for q in data.get("quality", []):
        lines.append(f"| {q['case']} | {q['seeds']} | {q['best']:.2f} | {q['default']:.2f} | "
                     f"{'yes' if q['default_within'] else 'no'} | {q['within']} | {q['failed']} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    """Run the benchmark (or report saved results) and print the summary."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", type=int, default=100)
    ap.add_argument("--seeds", type=int, default=3, help="seeds per layout and catch")
    ap.add_argument("--catches", default="rest,impact")
    ap.add_argument("--recheck", type=int, default=5, help="diagnosed failures to re-check")
    ap.add_argument("--check", action="store_true",
                    help="exit 1 when a claim of the report no longer holds")
    ap.add_argument("--constructed", action="store_true",
                    help="also diagnose and re-check two constructed torque-starved steps")
    ap.add_argument("--quality-seeds", type=int, default=50)
    ap.add_argument("--quality-layouts", type=int, default=6)
    ap.add_argument("--quick", action="store_true", help="two layouts, tiny quality study")
    ap.add_argument("--shard", default="0/1", help="i/n: run the layouts with index %% n == i")
    ap.add_argument("--reverse", action="store_true",
                    help="run the layouts from the last one down (a second worker)")
    ap.add_argument("--bars", type=int, help="only the layouts with this many bars")
    ap.add_argument("--log", help="append each run to this JSON-lines file as it is done")
    ap.add_argument("--json", help="write the raw results here")
    ap.add_argument("--from-json", help="report results saved by --json, comma-separated "
                    "files merged (no planning)")
    ap.add_argument("--timing", help="JSON-lines log of a separate timing pass (--bars 6 "
                    "on a quiet machine), reported on its own (with --from-json)")
    ap.add_argument("--markdown", help="write the report here")
    ap.add_argument("--produced-by", default="", help="how the --from-json data were made")
    args = ap.parse_args()
    if args.quick:
        args.layouts, args.seeds, args.quality_seeds, args.quality_layouts = 2, 1, 2, 1
    if args.from_json:
        data = {"cases": [], "rows": [], "checked": [], "quality": [], "constructed": []}
        for path in args.from_json.split(","):  # several runs (e.g. robustness, quality)
            with open(path) as f:
                if path.endswith(".jsonl"):  # rows logged by --log
                    for line in f:
                        entry = json.loads(line)
                        if "quality" in entry:
                            data["quality"].append(entry["quality"])
                            continue
                        if "constructed" in entry:
                            data["constructed"].append(entry["constructed"])
                            continue
                        data["rows"].append(entry["row"])
                        data["checked"] += entry["checked"]
                    continue
                for key, value in json.load(f).items():
                    data[key] += value
        if args.timing:
            with open(args.timing) as f:
                data["timing"] = [json.loads(line)["row"] for line in f if '"row"' in line]
        data["cases"] = data["cases"] or [{"index": i} for i in
                                          sorted({r["layout"] for r in data["rows"]})]
    else:
        cases = generate(args.layouts)
        shard, shards = (int(x) for x in args.shard.split("/"))
        mine = [c for c in cases if c.index % shards == shard
                and (args.bars is None or len(c.spacings) + 1 == args.bars)]
        data = robustness(mine[::-1] if args.reverse else mine, args.seeds,
                          tuple(args.catches.split(",")), args.recheck, args.log)
        paper = traverse_cases()
        if args.quick:
            paper = dict(list(paper.items())[:1])
        nominal = nominal_robot()
        named = {**paper, **{f"random {c.index}": (c.robot(nominal), c.layout())
                             for c in cases[: args.quality_layouts]}}
        data["quality"] = (quality(named, args.quality_seeds, args.log)
                           if args.quality_seeds else [])
        data["constructed"] = constructed_checks(args.log) if args.constructed else []
    if args.json:
        with open(args.json, "w") as f:
            json.dump(data, f, indent=1, default=float)
    print(json.dumps(summarise(data), indent=1, default=str))
    if args.markdown:
        command = "python scripts/robustness.py " + " ".join(sys.argv[1:])
        with open(args.markdown, "w") as f:
            f.write(markdown(data, command, args.produced_by, check_command(sys.argv[1:])))
    return verdict(claims(data)) if args.check else 0


def check_command(argv: list[str]) -> str:
    """The command that checks the claims of the results ``argv`` makes or reads."""
    kept, skip = [], False
    for arg in argv:
        if skip:
            skip = False
        elif arg in ("--markdown", "--json", "--log", "--produced-by"):
            skip = True
        elif arg != "--check" and not arg.startswith(("--markdown=", "--json=", "--log=",
                                                     "--produced-by=")):
            kept.append(arg)
    return " ".join(["python scripts/robustness.py", *kept, "--check"])


if __name__ == "__main__":
    sys.exit(main())
