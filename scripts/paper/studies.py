"""The study runners: every case planned with the public API, failures kept.

Every case is planned with :func:`plan_traverse` or :func:`solve_phase`; a case that
fails is kept, with its status, never dropped. The cases and run sizes are in
:mod:`.cases`, the table values in :mod:`.metrics`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from monkeybar_pin.errors import PlanningFailed, UnreachableBar
from monkeybar_pin.ocp.planning.layout import PAPER_MIXED_SPACINGS, BarLayout
from monkeybar_pin.ocp.planning.phase import PhaseResult, solve_phase
from monkeybar_pin.ocp.planning.planner import TraverseSpec, plan_traverse
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import Robot, nominal_robot

from .cases import (
    ASYMMETRIC,
    BISECTION_GUESSES,
    COSTS,
    MASS_RATIOS,
    SCHEMES,
    Config,
    cost_cases,
    spacing_layouts,
)
from .metrics import traverse_metrics


@dataclass
class CaseResult:
    """One planned traverse (or its failure).

    Attributes:
        key: File stem of the saved trajectory, unique in a run.
        label: Legend / table label.
        status: ``"converged"`` or the failure (IPOPT status, or ``UnreachableBar``).
        metrics: :func:`traverse_metrics` values (empty on failure).
        trajectory: The plan (``None`` on failure).
        extra: Study-specific columns (spacing, guess used...).
    """

    key: str
    label: str
    status: str
    metrics: dict[str, float] = field(default_factory=dict)
    trajectory: Trajectory | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Whether the plan is a success (converged and verified within its tolerance)."""
        return self.status == "converged"


def run_case(key: str, label: str, spec: TraverseSpec, data_dir: Path,
             guesses: Sequence[tuple[str, int]] = (("auto", 0),)) -> CaseResult:
    """Plan ``spec``, trying each ``(guess, seed)`` until one converges; save the plan.

    The trajectory goes to ``data_dir / f"{key}.npz"``; a failure keeps the last status.
    """
    status = "not run"
    for guess, seed in guesses:
        try:
            traj = plan_traverse(replace(spec, guess=guess, seed=seed))
        except PlanningFailed as err:
            status = err.status
            continue
        except UnreachableBar as err:
            return CaseResult(key, label, f"UnreachableBar ({err.distance:.3f} m > "
                              f"{err.reach:.3f} m)", extra={"guess": guess})
        data_dir.mkdir(parents=True, exist_ok=True)
        traj.save(data_dir / f"{key}.npz")
        return CaseResult(key, label, "converged", traverse_metrics(traj), traj,
                          {"guess": f"{guess}" + (f" seed {seed}" if guess == "noise" else "")})
    return CaseResult(key, label, status, extra={"guess": "all failed"})


def mass_ratio_study(cfg: Config, data_dir: Path) -> list[CaseResult]:
    """Table I: the n-bar 1.5 m traverse for each shoulder:hand mass ratio."""
    base = nominal_robot()
    out = []
    for ratio in cfg.ratios:
        robot = edit_robot(base, masses=MASS_RATIOS[ratio])
        key = "mass_" + ratio.replace(":", "to")
        out.append(run_case(key, ratio, TraverseSpec(robot, BarLayout.equal(1.5, cfg.n_bars)),
                            data_dir))
    return out


def spacing_study(cfg: Config, data_dir: Path) -> list[CaseResult]:
    """Table II: the nominal robot on each spacing."""
    robot = nominal_robot()
    return [run_case(f"spacing_{i}", label, TraverseSpec(robot, layout), data_dir)
            for i, (label, layout) in enumerate(spacing_layouts(cfg).items())]


def _cold_guess(spec: PhaseSpec, tr: Transcription, seed: int) -> PhaseResult:
    """Zeros + N(0, 0.1) noise (states, torques) and steps at dt_goal: a cold start.

    A :class:`PhaseResult` holding only the arrays a warm start takes (no
    accelerations, report or verification), for ``solve_phase(..., warm=...)``.
    """
    tr = resolved(tr, spec.robot)  # the step and scheme the robot's scales give
    rng = np.random.default_rng(seed)
    n, nq, nu = spec.knots, spec.robot.nq, spec.robot.nu
    x = rng.normal(0.0, 0.1, (n, 2 * nq))
    if spec.start is not None:
        x[0] = np.concatenate(spec.start)
    mid = rng.normal(0.0, 0.1, (n - 1, nu)) if tr.scheme != "trapezoidal" else None
    tau = rng.normal(0.0, 0.1, (n, nu))
    h = np.full(n - 1, tr.dt_goal)
    return PhaseResult(spec=spec, scheme=tr.scheme, time=np.concatenate([[0.0], np.cumsum(h)]),
                       q=x[:, :nq], v=x[:, nq:], a=None, tau=tau, tau_mid=mid, h=h,
                       report=None, verification=None)


def cost_study(cfg: Config, progress: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """Every (cost, scheme, case, seed) solve from a zeros + noise guess, one record each.

    Records: ``cost``, ``scheme``, ``case``, ``seed``, ``status``, ``converged``,
    ``iterations``, ``solve_time`` (IPOPT call, including the quadratic stage of
    the min-time continuation) [s], ``build_time`` [s], ``objective``, ``duration``
    [s], ``effort`` [N^2 m^2 s], ``wall_time`` [s].
    """
    cases = cost_cases(cfg)
    opts = SolverOptions(verify=False)
    records = []
    for cost in cfg.costs:
        base, cold = COSTS[cost]
        for scheme in SCHEMES:
            tr = replace(base, scheme=scheme)
            t_start = time.perf_counter()
            for case, spec in cases.items():
                for seed in range(cfg.seeds):
                    rec: dict[str, Any] = {"cost": cost, "scheme": scheme, "case": case,
                                           "seed": seed}
                    t0 = time.perf_counter()
                    try:
                        res = (solve_phase(spec, tr, opts, warm=_cold_guess(spec, tr, seed))
                               if cold else solve_phase(spec, tr, opts, guess="noise", seed=seed))
                    except PlanningFailed as err:
                        rep = err.stats.get("report", {})
                        rec |= {"status": err.status, "converged": False,
                                "iterations": int(err.stats.get("iter_count", -1)),
                                "solve_time": float(rep.get("solve_time", float("nan"))),
                                "build_time": float(rep.get("build_time", float("nan"))),
                                "objective": None, "duration": None, "effort": None}
                    else:
                        rec |= {"status": res.report.status, "converged": True,
                                "iterations": res.report.iterations,
                                "solve_time": res.report.solve_time,
                                "build_time": res.report.build_time,
                                "objective": res.report.cost, "duration": res.duration,
                                "effort": res.effort}
                    rec["wall_time"] = time.perf_counter() - t0
                    records.append(rec)
            progress(f"  cost study: {cost} / {scheme}: {time.perf_counter() - t_start:.1f} s")
    return records


STAIR_STEP = 0.3
"""Height step per bar of the staircases [m]."""
TORQUE_BRACKET = (25.0, 1.0)
"""Shoulder torque limits [N m] the torque bisection starts from: feasible, infeasible."""


def staircase_study(cfg: Config, data_dir: Path, step: float = STAIR_STEP) -> list[CaseResult]:
    """Flat, rising and falling bars (``step`` [m] per bar), 1.5 m apart, nominal robot."""
    robot = nominal_robot()
    n = cfg.n_bars
    layouts = {"flat": np.zeros(n), "up": step * np.arange(n), "down": -step * np.arange(n)}
    labels = {"flat": "flat", "up": f"up {step:+.1f} m/bar", "down": f"down {-step:+.1f} m/bar"}
    return [run_case(f"stairs_{name}", labels[name],
                     TraverseSpec(robot, BarLayout.from_spacings([1.5] * (n - 1), heights)),
                     data_dir)
            for name, heights in layouts.items() if name == "flat" or name in cfg.staircase]


def asymmetric_study(cfg: Config, data_dir: Path) -> list[CaseResult]:
    """Nominal vs asymmetric robot on the n-bar 1.5 m traverse."""
    base = nominal_robot()
    layout = BarLayout.equal(1.5, cfg.n_bars)
    return [run_case("asym_nominal", "nominal", TraverseSpec(base, layout), data_dir),
            run_case("asym_edit", "hand2 2 kg, arm2 0.8 m",
                     TraverseSpec(edit_robot(base, **ASYMMETRIC), layout), data_dir)]


def catch_study(cfg: Config, data_dir: Path) -> list[CaseResult]:
    """Rest vs impact catches on equal spacings (graph mode)."""
    robot = nominal_robot()
    out = []
    for d in cfg.catch_spacings:
        for catch in ("rest", "impact"):
            res = run_case(f"catch_{catch}_{d}", f"{d} m, {catch}",
                           TraverseSpec(robot, BarLayout.equal(d, cfg.n_bars), catch=catch),
                           data_dir)
            res.extra |= {"spacing": d, "catch": catch}
            out.append(res)
    return out


def mode_study(cfg: Config, data_dir: Path) -> list[CaseResult]:
    """Graph (one NLP) vs sequential (phase by phase, the paper's Algorithm 1), both catches."""
    robot = nominal_robot()
    layouts = {"1.5 m": BarLayout.equal(1.5, cfg.n_bars)}
    if cfg.mixed:
        layouts["mixed"] = BarLayout.from_spacings(PAPER_MIXED_SPACINGS)
    out = []
    for i, (name, layout) in enumerate(layouts.items()):
        for catch in ("rest", "impact"):
            for mode in ("graph", "sequential"):
                res = run_case(f"mode_{mode}_{catch}_{i}", f"{name}, {catch}, {mode}",
                               TraverseSpec(robot, layout, mode=mode, catch=catch), data_dir)
                res.extra |= {"mode": mode, "catch": catch}
                out.append(res)
    return out


def bisect(probe: Callable[[float], CaseResult], feasible_at: float, infeasible_at: float,
           steps: int) -> tuple[list[CaseResult], float, float]:
    """Bisect between a value expected feasible and one expected infeasible.

    Both ends are probed first; if ``infeasible_at`` turns out feasible the bracket
    is ``(infeasible_at, infeasible_at)`` and nothing is halved. If ``feasible_at``
    fails, the bracket is ``(nan, feasible_at)``.

    Returns:
        All probes in order, and the bracket (last feasible, first infeasible).
    """
    probes = [probe(feasible_at)]
    if not probes[0].ok:
        return probes, float("nan"), feasible_at
    probes.append(probe(infeasible_at))
    if probes[-1].ok:
        return probes, infeasible_at, infeasible_at
    good, bad = feasible_at, infeasible_at
    for _ in range(steps):
        mid = 0.5 * (good + bad)
        probes.append(probe(mid))
        if probes[-1].ok:
            good = mid
        else:
            bad = mid
    return probes, good, bad


def spacing_bisection(cfg: Config, data_dir: Path, robot: Robot | None = None,
                      tag: str = "") -> tuple[list[CaseResult], float, float, float]:
    """Largest spacing of a 3-bar traverse (swing-up + one swing) within the torque limit.

    The upper end is the reach minus 1 mm (at the reach itself the catch pose is
    singular). The spacings of ``cfg.sweep`` are probed too (role ``"sweep"``), for
    the peak-torque curve. Returns the probes, the bracket and the reach [m].
    """
    robot = robot or nominal_robot()
    reach = robot.reach

    def probe(d: float) -> CaseResult:
        res = run_case(f"bisect{tag}_{d:.4f}", f"{d:.4f} m",
                       TraverseSpec(robot, BarLayout.equal(d, 3)), data_dir, BISECTION_GUESSES)
        res.extra["spacing"] = d
        return res

    probes, lo, hi = bisect(probe, 1.5, reach - 1e-3, cfg.bisection_steps)
    for c in probes:
        c.extra["role"] = "bisection"
    for d in cfg.sweep:
        if all(abs(c.extra["spacing"] - d) > 1e-9 for c in probes):
            probes.append(probe(d))
            probes[-1].extra["role"] = "sweep"
    return probes, lo, hi, reach


def torque_bisection(cfg: Config, data_dir: Path, spacing: float = 1.5,
                     ) -> tuple[list[CaseResult], float, float]:
    """Smallest shoulder torque limit [N m] that still plans the 3-bar traverse.

    Bisection between :data:`TORQUE_BRACKET` (the nominal limit and one expected
    infeasible).
    Returns the probes and the bracket (lowest feasible, highest infeasible).
    """
    base = nominal_robot()
    joint = "shoulder_joint"

    def probe(limit: float) -> CaseResult:
        robot = edit_robot(base, efforts={joint: limit})
        res = run_case(f"torque_{limit:.3f}", f"{limit:.3f} N m",
                       TraverseSpec(robot, BarLayout.equal(spacing, 3)), data_dir,
                       BISECTION_GUESSES)
        res.extra["limit"] = limit
        return res

    probes, lo, hi = bisect(probe, *TORQUE_BRACKET, cfg.torque_steps)
    return probes, lo, hi
