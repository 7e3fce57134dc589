"""Benchmark planning: build and solve times, iterations, where the time goes.

Cases: a single bar-to-bar swing (20 knots), the swing-up (30 knots), and traverses
of 6, 11 and 21 bars at 1.5 m, for the three schemes, both planning modes and both
catch edges. For each: the time to build the NLP and solver the first time and
when the structure is cached, the median and spread of the IPOPT solve time over
repeated runs, iterations, IPOPT's own time against time in function evaluations,
and the process's peak memory. Then: re-planning after moving one bar by 5 cm
with a warm start, planning a new layout with a cached solver, and compiled (C
code generation) against interpreted evaluation; and the accuracy of the nine
6-bar traverses (spacings, mixed layout, heights, mass ratios, asymmetric robot)
at the paper's 30 + 4 x 20 knots: Hermite-Simpson as given, Hermite-Simpson with
verified refinement (the default) and Lobatto. Prints a table, or JSON.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import resource
import statistics
import sys
import time
from typing import Any

import numpy as np
from paper.cases import traverse_cases  # scripts/paper, next to this script
from study_checks import Claim, count_claim, guard_line, verdict  # scripts/, next to this one

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.graph import TraverseSpec
from monkeybar_pin.ocp.planning.guess import goal_configuration
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.phase import solve_phase
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import DEFAULT_TOLERANCE
from monkeybar_pin.ocp.transcription import solve as solve_mod
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.robot.model import Robot, nominal_robot

LOAD_AT_START = os.getloadavg()[0]
"""The machine's one-minute load average when the benchmark started."""

CHECK = "python scripts/benchmark.py --smoke --check"
"""The command that checks the report's claims (quick enough for the test suite)."""


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _swing_start(robot: Robot, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    qg = goal_configuration(robot, (spacing, 0.0))
    q0 = np.array([qg[0] + qg[1] + np.pi, -qg[1]])
    return (q0 + np.pi) % (2 * np.pi) - np.pi, np.zeros(2)


def _stats(values: list[float]) -> dict[str, float]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def phase_case(robot: Robot, name: str, scheme: str, repeats: int,
               codegen: bool = False) -> dict[str, Any]:
    """One phase, ``repeats`` solves after a first (building) one."""
    if name == "swing-up":
        spec = PhaseSpec(robot, (1.5, 0.0), 30, (np.zeros(2), np.zeros(2)))
    else:
        spec = PhaseSpec(robot, (1.5, 0.0), 20, _swing_start(robot, 1.5))
    tr, so = Transcription(scheme=scheme), SolverOptions(codegen=codegen)
    solve_mod._SOLVERS.clear()
    t0 = time.perf_counter()
    first = solve_phase(spec, tr, so)
    first_wall = time.perf_counter() - t0
    runs, walls = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        runs.append(solve_phase(spec, tr, so))
        walls.append(time.perf_counter() - t0)
    last = runs[-1].report
    return {"case": name, "scheme": scheme, "mode": "-", "catch": "-",
            "codegen": codegen and last.solver_source != "built",
            "build_first_s": first.report.build_time, "first_wall_s": first_wall,
            "build_cached_s": statistics.median(r.report.build_time for r in runs),
            "solve_ms": {k: 1e3 * v for k, v in _stats([r.report.solve_time for r in runs]).items()},
            "wall_ms": 1e3 * statistics.median(walls),
            "iterations": last.iterations, "ipopt_ms": 1e3 * last.ipopt_time,
            "eval_ms": 1e3 * last.eval_time, "variables": last.n_variables,
            "max_state_error": runs[-1].verification.max_state_error,
            "peak_rss_mb": _peak_mb(), "solution": np.hstack([runs[-1].q, runs[-1].v])}


def _solve_times(traj) -> tuple[float, float, float, int]:  # noqa: ANN001
    st = traj.stats
    reports = ([st["report"], *st.get("earlier_reports", [])] if "report" in st
               else st["phases"])
    seeds = st.get("seed_phases", [])
    solve = sum(r["solve_time"] for r in reports) + sum(r["solve_time"] for r in seeds)
    ipopt = sum(r["ipopt_time"] for r in reports + seeds)
    evals = sum(r["eval_time"] for r in reports + seeds)
    iters = sum(r["iterations"] for r in reports + seeds)
    return solve, ipopt, evals, iters


def traverse_case(robot: Robot, bars: int, scheme: str, mode: str, catch: str,
                  repeats: int) -> dict[str, Any]:
    """One traverse: a first plan (building solvers), then ``repeats`` plans."""
    spec = TraverseSpec(robot, BarLayout.equal(1.5, bars), mode=mode, catch=catch,
                        transcription=Transcription(scheme=scheme))
    solve_mod._SOLVERS.clear()
    t0 = time.perf_counter()
    first = _plan_or_unverified(spec)
    first_wall = time.perf_counter() - t0
    runs, walls = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        runs.append(_plan_or_unverified(spec))
        walls.append(time.perf_counter() - t0)
    times = [_solve_times(r) for r in runs]
    solve, ipopt, evals, iters = times[-1]
    return {"case": f"{bars} bars", "scheme": scheme, "mode": mode, "catch": catch,
            "codegen": False, "first_wall_s": first_wall,
            "build_first_s": first_wall - _solve_times(first)[0],
            "build_cached_s": statistics.median(w - t[0] for w, t in zip(walls, times, strict=True)),
            "solve_ms": {k: 1e3 * v for k, v in _stats([t[0] for t in times]).items()},
            "wall_ms": 1e3 * statistics.median(walls), "iterations": iters,
            "ipopt_ms": 1e3 * ipopt, "eval_ms": 1e3 * evals,
            "effort": runs[-1].stats["total_effort"],
            "max_state_error": runs[-1].verification["max_state_error"],
            "verified": bool(runs[-1].stats["success"]), "peak_rss_mb": _peak_mb()}


KNOT_VARIANTS: dict[str, dict[str, Any]] = {
    "hermite_simpson": {"refinements": 0, "retry_budget": 0.0},
    "hermite_simpson + refinement": {},
    "lobatto5": {"refinements": 0, "retry_budget": 0.0,
                 "transcription": Transcription(scheme="lobatto5")},
}
"""Planner settings compared at the paper's knots (graph mode, rest catches). The rows
without refinement keep the paper's knots: no retry ladder either, whose wider
horizons would look for a verified plan on more knots."""


def _plan_or_unverified(spec: TraverseSpec) -> Trajectory:
    """The plan, or (without refinement) the converged plan that missed the tolerance."""
    try:
        return plan_traverse(spec)
    except PlanningFailed as err:
        if err.trajectory is None:
            raise
        return err.trajectory


def knot_accuracy(repeats: int, n_cases: int | None = None) -> list[dict[str, Any]]:
    """The nine traverses under each of :data:`KNOT_VARIANTS`: error, knots, time.

    Without refinement a plan may converge above the tolerance; it is then not a
    success, and its error is what the row reports.

    Args:
        repeats: Timed runs per case and variant (after one building run).
        n_cases: Only the first this many traverses (all nine by default).
    """
    rows = []
    for case, (robot, layout) in list(traverse_cases().items())[:n_cases]:
        for variant, kwargs in KNOT_VARIANTS.items():
            spec = TraverseSpec(robot, layout, **kwargs)
            _plan_or_unverified(spec)  # builds (or reuses) the solvers
            runs, walls = [], []
            for _ in range(repeats):
                t0 = time.perf_counter()
                runs.append(_plan_or_unverified(spec))
                walls.append(time.perf_counter() - t0)
            traj = runs[-1]
            knots = [traj.phase_slice(p).stop - traj.phase_slice(p).start
                     for p in range(traj.n_phases)]
            rows.append({"case": case, "variant": variant, "knots": knots,
                         "max_state_error": traj.verification["max_state_error"],
                         "verified": bool(traj.stats["success"]),
                         "solve_ms": 1e3 * statistics.median(_solve_times(r)[0] for r in runs),
                         "wall_ms": 1e3 * statistics.median(walls),
                         "effort": traj.stats["total_effort"]})
    return rows


def replanning(robot: Robot, repeats: int) -> dict[str, Any]:
    """Move one bar by 5 cm: cold plan against a plan warm-started from the old one."""
    spec = TraverseSpec(robot, BarLayout.equal(1.5, 6))
    old = plan_traverse(spec)
    moved = TraverseSpec(robot, BarLayout.from_spacings([1.5, 1.5, 1.55, 1.45, 1.5]))
    cold, warm = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        plan_traverse(moved)
        cold.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        plan_traverse(moved, warm=old)
        warm.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    plan_traverse(TraverseSpec(robot, BarLayout.from_spacings([1.4, 1.6, 1.3, 1.7, 1.5])))
    new_layout = time.perf_counter() - t0
    return {"cold_ms": 1e3 * statistics.median(cold), "warm_ms": 1e3 * statistics.median(warm),
            "ratio": statistics.median(warm) / statistics.median(cold),
            "new_layout_cached_ms": 1e3 * new_layout}


def hot_spots(robot: Robot, top: int = 14) -> str:
    """CProfile of a cached 6-bar graph-mode plan, sorted by own time."""
    spec = TraverseSpec(robot, BarLayout.equal(1.5, 6))
    plan_traverse(spec)
    prof = cProfile.Profile()
    prof.enable()
    plan_traverse(spec)
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).strip_dirs().sort_stats("tottime").print_stats(top)
    lines = [ln for ln in out.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    return "\n".join(lines[start:])


def knot_table(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown table of :func:`knot_accuracy`."""
    out = ["| case | planner | knots per phase | max state error | solve median [ms] | "
           "wall median [ms] | effort [N^2 m^2 s] |", "|" + "---|" * 7]
    for r in rows:
        out.append(f"| {r['case']} | {r['variant']} | {'+'.join(map(str, r['knots']))} | "
                   f"{r['max_state_error']:.1e} | {r['solve_ms']:.0f} | {r['wall_ms']:.0f} | "
                   f"{r['effort']:.1f} |")
    return out


def markdown(rows: list[dict[str, Any]], replan: dict[str, Any], profile: str,
             argv: list[str], knots: list[dict[str, Any]]) -> str:
    """docs/performance.md: the table, re-planning, the hot spots, how to rerun."""
    import casadi
    import pinocchio

    head = ("| case | scheme | mode | catch | C | build first [s] | build cached [s] | "
            "solve median [ms] | solve min-max [ms] | wall [ms] | iterations | "
            "IPOPT / eval [ms] | max state error | peak RSS [MB] |")
    sep = "|" + "---|" * 14
    body = []
    for r in rows:
        s = r["solve_ms"]
        body.append(f"| {r['case']} | {r['scheme']} | {r['mode']} | {r['catch']} | "
                    f"{'yes' if r['codegen'] else 'no'} | {r['build_first_s']:.2f} | "
                    f"{r['build_cached_s']:.3f} | {s['median']:.1f} | {s['min']:.1f}-"
                    f"{s['max']:.1f} | {r['wall_ms']:.0f} | {r['iterations']} | "
                    f"{r['ipopt_ms']:.0f} / {r['eval_ms']:.0f} | {r['max_state_error']:.1e} | "
                    f"{r['peak_rss_mb']:.0f} |")
    diff = [f"- compiled vs interpreted solution, {r['case']}: max difference "
            f"{r['max_solution_difference']:.1e}" for r in rows if "max_solution_difference" in r]
    return "\n".join([
        "# Performance",
        "",
        "Generated by `python scripts/benchmark.py " + " ".join(argv) + "`; do not edit.",
        f"Machine: {platform.machine()}, Python {platform.python_version()}, "
        f"pinocchio {pinocchio.__version__}, casadi {casadi.__version__}; load average "
        f"{LOAD_AT_START:.1f} at the start (other work on the machine lengthens every time).",
        "",
        "Solve time is the wall time of all IPOPT calls: for graph mode the phase-by-phase",
        "seeding plus the NLP, and every continuation (Lobatto from Hermite-Simpson) and",
        "refinement solve; wall time is the whole `plan_traverse` call including NLP",
        "construction, verification (re-integration) and assembly; build cached is wall",
        "minus solve once solvers are reused; peak RSS is the process maximum so far.",
        "", head, sep, *body, "",
        f"Re-planning after moving one bar by 5 cm (6 bars): cold {replan['cold_ms']:.0f} ms, "
        f"warm-started from the previous plan {replan['warm_ms']:.0f} ms "
        f"(ratio {replan['ratio']:.2f}). A new layout of the same robot with cached solvers: "
        f"{replan['new_layout_cached_ms']:.0f} ms.",
        "", *diff, "",
        "## Accuracy at the paper's knots (graph mode, rest catches, 6 bars)", "",
        "Largest re-integrated per-interval state error [rad, rad/s]. Hermite-Simpson as",
        "given, with the default verified refinement (phases re-planned with more",
        f"intervals until within {DEFAULT_TOLERANCE:g}), and Lobatto (five collocation nodes "
        "per interval,",
        "the same knots and torque variables, started from the Hermite-Simpson plan).", "",
        *knot_table(knots), "",
        "RicMonk's cost per IPOPT iteration and where its planning time goes: "
        "[ricmonk_performance.md](ricmonk_performance.md).", "",
        "## Hot spots (cached 6-bar graph plan, cProfile, own time)", "", "```", profile, "```",
        "", "## Rerun", "", "```bash", "python scripts/benchmark.py --codegen --markdown "
        "docs/performance.md --check  # full", "python scripts/benchmark.py --quick          "
        "                  # the quick timing run", "```", "",
        guard_line("python scripts/benchmark.py --codegen --check", CHECK)
        + " The claims: every traverse case and every paper traverse (default "
        "refinement; Lobatto without) verified, a warm re-plan faster than a cold one, "
        "compiled and interpreted solutions equal to 1e-8.", ""])


def claims(data: dict[str, Any]) -> list[Claim]:
    """The report's claims, from its results (``--json`` output).

    * Every traverse case is a verified plan (a refused one is a row, not a crash).
    * With the default refinement, every paper traverse is verified; Lobatto at the
      paper's knots is verified without refinement.
    * A plan warm-started after moving a bar is faster than a cold one.
    * Compiled and interpreted evaluation give the same solution (to 1e-8).
    """
    cases = [r for r in data["cases"] if r["mode"] != "-"]
    out = [count_claim("traverse cases verified within their tolerance",
                       sum(r["verified"] for r in cases), len(cases))]
    for variant in ("hermite_simpson + refinement", "lobatto5"):
        rows = [r for r in data["paper_knots"] if r["variant"] == variant]
        out.append(count_claim(f"paper traverses verified, {variant}",
                               sum(r["verified"] for r in rows), len(rows)))
    ratio = data["replanning"]["ratio"]
    out.append(Claim(f"warm re-plan after moving a bar takes {ratio:.2f}x the cold plan (< 1)",
                     ratio < 1.0))
    diffs = [r["max_solution_difference"] for r in data["cases"]
             if "max_solution_difference" in r]
    if diffs:
        out.append(Claim(f"compiled against interpreted solution: largest difference "
                         f"{max(diffs):.1e} (<= 1e-8)", max(diffs) <= 1e-8))
    return out


def _fmt(row: dict[str, Any]) -> str:
    solve = row["solve_ms"]
    return (f"{row['case']:<9} {row['scheme']:<16} {row['mode']:<10} {row['catch']:<6} "
            f"{'C' if row['codegen'] else '-'}  build {row['build_first_s']:6.2f}/"
            f"{row['build_cached_s']:5.2f} s  solve {solve['median']:7.1f} ms "
            f"[{solve['min']:.1f}-{solve['max']:.1f}]  wall {row['wall_ms']:7.1f} ms  "
            f"it {row['iterations']:4d}  ipopt/eval {row['ipopt_ms']:6.1f}/{row['eval_ms']:6.1f} ms"
            f"  err {row['max_state_error']:.1e}  rss {row['peak_rss_mb']:.0f} MB")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print a table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5, help="runs per case (median)")
    parser.add_argument("--quick", action="store_true",
                        help="one repeat, 6 bars only, no code generation")
    parser.add_argument("--codegen", action="store_true",
                        help="also time compiled NLPs (compiles C once per structure)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--markdown", metavar="PATH", help="also write the report (Markdown)")
    parser.add_argument("--smoke", action="store_true",
                        help="the smallest run: one repeat, one 4-bar traverse, one paper "
                        "traverses (for --check in the test suite)")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 unless every claim of the report holds")
    args = parser.parse_args(argv)
    if args.smoke:
        return _smoke(args.check)
    repeats = 1 if args.quick else args.repeats
    robot = nominal_robot()
    rows: list[dict[str, Any]] = []
    for scheme in ("hermite_simpson", "lobatto5", "trapezoidal"):
        for name in ("swing", "swing-up"):
            rows.append(phase_case(robot, name, scheme, repeats))
            if args.codegen and scheme == "hermite_simpson":
                compiled = phase_case(robot, name, scheme, repeats, codegen=True)
                compiled["max_solution_difference"] = float(
                    np.abs(compiled["solution"] - rows[-1]["solution"]).max())
                rows.append(compiled)
    for bars in ((6,) if args.quick else (6, 11, 21)):
        for scheme in ("hermite_simpson", "lobatto5", "trapezoidal"):
            for mode in ("graph", "sequential"):
                for catch in ("rest", "impact"):
                    if args.quick and scheme != "hermite_simpson":
                        continue
                    rows.append(traverse_case(robot, bars, scheme, mode, catch, repeats))
    replan = replanning(robot, repeats)
    knots = knot_accuracy(repeats)
    for row in rows:
        row.pop("solution", None)
    if args.markdown:
        text = markdown(rows, replan, hot_spots(robot), sys.argv[1:] if argv is None else argv,
                        knots)
        with open(args.markdown, "w") as fh:
            fh.write(text)
    data = {"cases": rows, "replanning": replan, "paper_knots": knots}
    if args.json:
        print(json.dumps(data, indent=2))
        return verdict(claims(data)) if args.check else 0
    print("case      scheme           mode       catch  C  build first/cached, solve median "
          "[min-max], wall median, IPOPT iterations, time in IPOPT / function evaluations")
    for row in rows:
        extra = (f"  |codegen - interpreted| = {row['max_solution_difference']:.1e}"
                 if "max_solution_difference" in row else "")
        print(_fmt(row) + extra)
    print(f"re-plan after moving a bar 5 cm: cold {replan['cold_ms']:.0f} ms, warm "
          f"{replan['warm_ms']:.0f} ms (ratio {replan['ratio']:.2f}); new layout with "
          f"cached solvers {replan['new_layout_cached_ms']:.0f} ms")
    print("accuracy at the paper's knots (graph mode, rest catches):")
    for r in knots:
        print(f"  {r['case']:<12} {r['variant']:<29} knots {'+'.join(map(str, r['knots'])):<16}"
              f" err {r['max_state_error']:.1e}  solve {r['solve_ms']:6.0f} ms  "
              f"wall {r['wall_ms']:6.0f} ms  effort {r['effort']:.1f}")
    return verdict(claims(data)) if args.check else 0


def _smoke(check: bool) -> int:
    """The claims on the smallest run (4 bars, one paper traverse, one repeat)."""
    robot = nominal_robot()
    data = {"cases": [traverse_case(robot, 4, "hermite_simpson", "graph", "rest", 1)],
            "replanning": replanning(robot, 1), "paper_knots": knot_accuracy(1, n_cases=1)}
    for row in data["cases"]:
        print(_fmt(row))
    return verdict(claims(data)) if check else 0


if __name__ == "__main__":
    raise SystemExit(main())
