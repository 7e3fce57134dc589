"""MPC re-plan times: IPOPT (interpreted and compiled C) against FATROP.

Runs the MPC on the exact model of a 3-bar plan, re-planning each 20-knot swing
over its whole duration at 50 Hz, and records every re-plan problem (bounds,
parameters, warm start). Each recorded problem is then solved again, with the same
iteration cap and tolerance, by

* IPOPT on the MPC's NLP (the solver the controller uses), interpreted and compiled;
* FATROP on the same NLP in stage-wise form: per knot ``k`` the state is
  ``[x_k, u_k]`` and the controls ``[um_k, h_k, y_k]``, with ``y_k`` a copy of
  the next knot's ``[x, u]`` (the gap-closing constraint ``[x, u]_{k+1} = y_k``),
  the Hermite-Simpson defect of interval ``k`` written with ``y_k`` as a stage
  constraint, and the cost with every next-knot term written with ``y_k``, so that
  the Jacobian and the Hessian are stage-wise as FATROP's structure detection needs.

Prints median, p99 and max wall time per solver, successes, and the largest
difference of the solutions from IPOPT's; ``--markdown FILE`` writes them as a table.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from functools import partial
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from study_checks import Claim, count_claim, guard_line, verdict  # scripts/, next to this one

from monkeybar_pin import BarLayout, TraverseSpec, nominal_robot, plan_traverse
from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.result.trajectory import package_versions
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.solve import solve_nlp
from monkeybar_pin.tracking import mpc as mpc_module
from monkeybar_pin.tracking.mpc import MPCController, MPCOptions
from monkeybar_pin.tracking.simulate import SimOptions, simulate
from monkeybar_pin.tracking.tvlqr import TVLQRController

CHECK = "python scripts/mpc_benchmark.py --check"
QUICK_CHECK = "python scripts/mpc_benchmark.py --quick --check"
AGREEMENT = 1e-4
"""Largest difference of a solver's solution from the reference IPOPT's that the
report calls the same solution (the solvers stop at tolerance 1e-6 on the KKT
conditions, not on the variables)."""


def record(n_bars: int, options: MPCOptions) -> list[tuple[NLP, dict[str, np.ndarray]]]:
    """Every re-plan problem of one exact-model MPC run (swings only, not the swing-up)."""
    traj = plan_traverse(TraverseSpec(nominal_robot(), BarLayout.equal(1.5, n_bars)))
    mpc = MPCController(TVLQRController.from_trajectory(traj), options)
    seen: list[tuple[NLP, dict[str, np.ndarray]]] = []
    solve = mpc_module.solve_nlp

    def spy(nlp: NLP, opts: Any, name: str = "dircol") -> Any:
        if nlp.n_variables < 200:  # the 20-knot swings, not the 30-knot swing-up
            seen.append((nlp, {k: v.copy() for k, v in nlp.bounds().items()}))
        return solve(nlp, opts, name)

    mpc_module.solve_nlp = spy  # type: ignore[assignment]
    try:
        simulate(traj, mpc, options=SimOptions(control_dt=0.005, rtol=1e-7, atol=1e-7))
    finally:
        mpc_module.solve_nlp = solve  # type: ignore[assignment]
    return seen


def stagewise(nlp: NLP, fixed: set[int],
              ) -> tuple[dict[str, ca.SX], np.ndarray, np.ndarray, list[bool]]:
    """The NLP in FATROP's stage-wise form: problem, variable map, constraint map, equality.

    ``fixed`` are the variables with equal bounds (written as equality constraints).
    Returns the problem dictionary, for each new variable the index of the original
    variable it copies, for each new constraint the index of the original constraint
    (-1 for the gap-closing ones, ``-2 - i`` for a bound of variable ``i`` written as
    a constraint) and the equality flags (the bound on the hand's speed at the catch
    is the one inequality).
    """
    prob = nlp.problem()
    w = prob["x"]
    block = {b.name.split("/")[-1]: b for b in nlp.variables}
    n = block["x"].shape[0]
    nx, nu = block["x"].shape[1], block["u"].shape[1]
    idx_x = lambda k: [block["x"].start + k * nx + j for j in range(nx)]  # noqa: E731
    idx_u = lambda k: [block["u"].start + k * nu + j for j in range(nu)]  # noqa: E731
    idx_um = lambda k: [block["um"].start + k * nu + j for j in range(nu)]  # noqa: E731
    idx_h = lambda k: [block["h"].start + k]  # noqa: E731
    ys = [ca.SX.sym(f"y{k}", nx + nu) for k in range(n - 1)]
    nxt = [w[idx_x(k + 1) + idx_u(k + 1)] for k in range(n - 1)]
    g_blocks = {b.name.split("/")[-1]: b for b in nlp.constraints}
    g = prob["g"]
    defect = g_blocks["defect"]
    catch = g_blocks["catch"]
    f = ca.substitute(prob["f"], ca.vertcat(*nxt), ca.vertcat(*ys))
    new_w, var_map, new_g, con_map = [], [], [], []
    for k in range(n):
        state = idx_x(k) + idx_u(k)
        new_w.append(w[state])
        var_map += state
        pinned = [i for i in idx_x(k) if i in fixed]  # start, rest end: equalities
        if pinned:
            new_g.append(w[pinned])
            con_map += [-2 - i for i in pinned]
        if k == n - 1:  # the catch, and the bound on the hand's speed if the MPC has one
            rows = [i for c in (catch, g_blocks.get("catch_speed")) if c is not None
                    for i in range(c.start, c.stop)]
            new_g.append(g[rows])
            con_map += rows
            break
        new_w += [w[idx_um(k) + idx_h(k)], ys[k]]
        var_map += idx_um(k) + idx_h(k) + idx_x(k + 1) + idx_u(k + 1)
        new_g.append(w[idx_x(k + 1) + idx_u(k + 1)] - ys[k])
        con_map += [-1] * (nx + nu)
        rows = list(range(defect.start + k * nx, defect.start + (k + 1) * nx))
        new_g.append(ca.substitute(g[rows], nxt[k], ys[k]))
        con_map += rows
    problem = {"x": ca.vertcat(*new_w), "f": f, "g": ca.vertcat(*new_g), "p": prob["p"]}
    b = nlp.bounds()
    equality = [bool(i < 0 or b["lbg"][i] == b["ubg"][i]) for i in con_map]
    return problem, np.array(var_map), np.array(con_map), equality


def fatrop_solver(nlp: NLP, options: MPCOptions, bounds: dict[str, np.ndarray],
                  jit: bool = False) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """A FATROP solver of the stage-wise form of ``nlp`` (fixed variables of ``bounds``).

    With ``jit`` the NLP functions are compiled to C first (CasADi's JIT, system
    compiler, ``-O1``; not cached between runs).
    """
    fixed = set(np.flatnonzero(bounds["lbx"] == bounds["ubx"]).tolist())
    problem, var_map, con_map, equality = stagewise(nlp, fixed)
    solver = ca.nlpsol("mpc_fatrop", "fatrop", problem, {
        "structure_detection": "auto", "equality": equality, "expand": True,
        "print_time": False, "error_on_fail": False,
        "fatrop": {"max_iter": options.max_iter, "tol": options.tol, "print_level": 0,
                   "mu_init": 1e-3},
        **({"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"]}} if jit else {})})
    return solver, var_map, con_map


def time_ipopt(problems: list[tuple[NLP, dict[str, np.ndarray]]], options: MPCOptions,
               ) -> tuple[list[float], list[bool], list[np.ndarray]]:
    """Wall time, success and solution of IPOPT on each recorded problem."""
    times, ok, sols = [], [], []
    for nlp, b in problems:
        for blk in nlp.variables:
            nlp.set_bounds(blk.name, blk.take(b["lbx"]), blk.take(b["ubx"]))
            nlp.set_guess(blk.name, blk.take(b["x0"]))
        for blk in nlp.parameters:
            nlp.set_parameter(blk.name, blk.take(b["p"]))
        t0 = time.perf_counter()
        try:
            w, _ = solve_nlp(nlp, options.solver(), name="mpc")
            ok.append(True)
        except PlanningFailed as err:
            w = np.asarray(err.best_iterate)
            ok.append(bool(err.stats["report"]["max_violation"] <= options.max_violation))
        times.append(time.perf_counter() - t0)
        sols.append(w)
    return times, ok, sols


def _constraint_bounds(b: dict[str, np.ndarray], con_map: np.ndarray,
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the stage-wise constraints from the original bounds."""
    lbg, ubg = np.zeros(len(con_map)), np.zeros(len(con_map))
    own, moved = con_map >= 0, con_map <= -2
    lbg[own], ubg[own] = b["lbg"][con_map[own]], b["ubg"][con_map[own]]
    lbg[moved], ubg[moved] = b["lbx"][-2 - con_map[moved]], b["ubx"][-2 - con_map[moved]]
    return np.where(np.isfinite(lbg), lbg, -1e20), np.where(np.isfinite(ubg), ubg, 1e20)


def time_fatrop(problems: list[tuple[NLP, dict[str, np.ndarray]]], options: MPCOptions,
                jit: bool = False) -> tuple[list[float], list[bool], list[np.ndarray]]:
    """Wall time, success and solution (original ordering) of FATROP on each problem."""
    built: dict[int, tuple[ca.Function, np.ndarray, np.ndarray]] = {}
    times, ok, sols = [], [], []
    for nlp, b in problems:
        if id(nlp) not in built:
            built[id(nlp)] = fatrop_solver(nlp, options, b, jit)
        solver, var_map, con_map = built[id(nlp)]
        lbg, ubg = _constraint_bounds(b, con_map)
        lbx, ubx = b["lbx"].copy(), b["ubx"].copy()
        moved = -2 - con_map[con_map <= -2]
        lbx[moved], ubx[moved] = -np.inf, np.inf
        t0 = time.perf_counter()
        sol = solver(x0=b["x0"][var_map], lbx=lbx[var_map], ubx=ubx[var_map],
                     lbg=lbg, ubg=ubg, p=b["p"])
        times.append(time.perf_counter() - t0)
        ok.append(bool(solver.stats().get("success", False)))
        w = np.zeros(len(b["x0"]))
        w[var_map] = np.array(sol["x"]).ravel()
        sols.append(w)
    return times, ok, sols


def claims(results: dict[str, dict[str, Any]], budget: float) -> list[Claim]:
    """The report's claims from the per-solver results.

    Every solver converges on every re-plan and finds the reference IPOPT's solution
    (within :data:`AGREEMENT`); compiled IPOPT's median re-plan fits the MPC's default
    time budget.

    Args:
        results: Per solver name: ``converged`` (count), ``replans``, ``median_ms``,
            ``deviation`` (largest solution difference from the reference).
        budget: The MPC's default re-plan budget [s].
    """
    out = []
    for name, r in results.items():
        out.append(count_claim(f"{name}: re-plans converged", r["converged"], r["replans"]))
        out.append(Claim(f"{name}: largest difference from the reference solution "
                         f"{r['deviation']:.1e} (<= {AGREEMENT:g})",
                         r["deviation"] <= AGREEMENT))
    if "IPOPT, C code" in results:
        median = results["IPOPT, C code"]["median_ms"]
        out.append(Claim(f"IPOPT, C code: median re-plan {median:.2f} ms within the MPC's "
                         f"default budget of {1e3 * budget:g} ms", median <= 1e3 * budget))
    return out


def main(argv: list[str] | None = None) -> int:
    """Record the re-plans, time each solver, print (and write) the table."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--bars", type=int, default=3, help="bars of the plan")
    parser.add_argument("--markdown", type=Path, default=None, help="write the report here")
    parser.add_argument("--fatrop-jit", action="store_true",
                        help="also FATROP with JIT-compiled functions (minutes to compile)")
    parser.add_argument("--quick", action="store_true",
                        help="the first 12 re-plans, interpreted solvers only (for --check "
                        "in the test suite)")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 unless every claim of the report holds")
    args = parser.parse_args(argv)
    load = os.getloadavg()[0]
    base = MPCOptions(budget=None, window=None, knots=20, codegen=False)
    problems = record(args.bars, base)
    if args.quick:
        problems = problems[:12]
    rows = [("solver", "re-plans", "converged", "median [ms]", "p99 [ms]", "max [ms]",
             "max |w - w_IPOPT|")]
    ref = None
    results: dict[str, dict[str, Any]] = {}
    compiled = MPCOptions(budget=None, window=None, knots=20, codegen=True)
    for name, fn, opt in (("IPOPT, C code", time_ipopt, compiled),
                          ("IPOPT, interpreted", time_ipopt, base),
                          ("FATROP, interpreted", time_fatrop, base),
                          ("FATROP, C code (JIT)", partial(time_fatrop, jit=True), base)):
        if ("JIT" in name and not args.fatrop_jit) or (args.quick and opt.codegen):
            continue
        times, ok, sols = fn(problems, opt)  # first pass builds (and compiles)
        times, ok, sols = fn(problems, opt)
        ref = sols if ref is None else ref
        dev = max(float(np.max(np.abs(s - r))) for s, r in zip(sols, ref, strict=True))
        t = 1e3 * np.array(times)
        rows.append((name, str(len(t)), f"{np.mean(ok):.0%}", f"{np.median(t):.2f}",
                     f"{np.quantile(t, 0.99):.2f}", f"{t.max():.2f}", f"{dev:.1e}"))
        results[name] = {"converged": int(sum(ok)), "replans": len(ok), "deviation": dev,
                         "median_ms": float(np.median(t))}
    table = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])] + [
        "| " + " | ".join(r) + " |" for r in rows[1:]]
    print("\n".join(table))
    if args.markdown is not None:
        head = ["# MPC re-plan time: IPOPT against FATROP", "",
                "Generated by `python scripts/mpc_benchmark.py --markdown docs/mpc_benchmark.md"
                + (" --fatrop-jit" if args.fatrop_jit else "") + "`; do not edit by hand. Method: the script's docstring and "
                "[tracking.md](tracking.md).", "",
                f"{len(problems)} re-plans of 20-knot swings (the swing-up and the swing of a "
                f"{args.bars}-bar plan, exact model, 50 Hz over each whole swing), each solved "
                f"again by every solver with the MPC's cap of {base.max_iter} iterations and "
                f"tolerance {base.tol:g}; wall time per re-plan on "
                f"{os.cpu_count()} cores (load average {load:.1f} at the start: other work "
                "on the machine lengthens every time). The last column is the largest difference of the "
                "solution vector from the compiled IPOPT's.", ""]
        tail = ["", guard_line(CHECK, QUICK_CHECK) + " The claims: every solver converges "
                f"on every re-plan and finds the reference solution (to {AGREEMENT:g}), and "
                "compiled IPOPT's median re-plan fits the MPC's default budget of "
                f"{1e3 * MPCOptions().budget:g} ms.", "", "Versions: " + ", ".join(f"{k} {v}" for k, v in package_versions().items())
                + ".", ""]
        args.markdown.write_text("\n".join(head + table + tail))
    return verdict(claims(results, MPCOptions().budget)) if args.check else 0


if __name__ == "__main__":
    sys.exit(main())
