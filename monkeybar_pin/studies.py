"""The paper's studies and the ones it could not do, as data: cases, metrics, tables.

Used by ``scripts/reproduce_paper.py``, which writes ``docs/results.md`` and its
figures. Every case is planned with the public API (:func:`plan_traverse`,
:func:`solve_phase`); a case that fails is kept, with its status, never dropped.
All metrics of a traverse are computed from the saved :class:`Trajectory` alone
(:func:`traverse_metrics`), so a table can be checked against the ``.npz`` files.
"""

from __future__ import annotations

import statistics
import time
import types
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from monkeybar_pin.ocp.dircol import PhaseSpec
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.errors import PlanningFailed, UnreachableBar
from monkeybar_pin.ocp.guess import goal_configuration
from monkeybar_pin.ocp.layout import PAPER_MIXED_SPACINGS, BarLayout
from monkeybar_pin.robot.model import Robot, nominal_robot
from monkeybar_pin.ocp.phase import PhaseResult, solve_phase
from monkeybar_pin.ocp.planner import TraverseSpec, plan_traverse
from monkeybar_pin.ocp.problem import SchemeName, SolverOptions, Transcription
from monkeybar_pin.ocp.trajectory import Trajectory

STRAIGHT_ARMS = 0.35
"""|theta2| below which the arms count as straight (single-pendulum-like) [rad] (20 deg)."""

MASS_RATIOS: dict[str, dict[str, float]] = {
    "1:1": {"shoulder": 1.0, "hand1": 1.0, "hand2": 1.0},
    "2:1": {"shoulder": 2.0, "hand1": 1.0, "hand2": 1.0},
    "3:1": {"shoulder": 3.0, "hand1": 1.0, "hand2": 1.0},
    "5:1": {"shoulder": 5.0, "hand1": 1.0, "hand2": 1.0},
    "1:2": {"shoulder": 1.0, "hand1": 2.0, "hand2": 2.0},
}
"""Shoulder:hand mass ratios of Table I (+ 3:1 of the paper's code, 5:1) [kg]."""

EQUAL_SPACINGS = (1.1, 1.3, 1.5, 1.8)
"""Equal bar spacings of Table II (+ 1.3 m of the paper's code) [m]."""

COSTS: dict[str, tuple[Transcription, bool]] = {
    "free time, dt tracking": (Transcription(), False),
    "shared duration": (Transcription(time_mode="shared"), False),
    "min time (continuation)": (Transcription(objective="min_time"), False),
    "min time (cold)": (Transcription(objective="min_time"), True),
    "min effort": (Transcription(objective="effort"), False),
}
"""Cost variants: transcription and whether min-time starts cold from the noise guess."""

SCHEMES: tuple[SchemeName, ...] = ("hermite_simpson", "trapezoidal")
"""The schemes of the cost study (the paper's DIRCOL and its low-order sibling)."""

HEIGHTS = (0.0, 0.2, -0.1, 0.3, 0.0, 0.1)
"""Bar heights of the uneven 6-bar layout [m]."""


def traverse_cases(robot: Robot | None = None) -> dict[str, tuple[Robot, BarLayout]]:
    """The nine 6-bar traverses from a dead hang that the planner is held to.

    Nominal robot at 1.5, 1.1 and 1.8 m, the paper's mixed spacing and uneven
    heights; shoulder:hand mass ratios 3:1, 5:1 and 1:2 at 1.5 m; and an asymmetric
    robot (hand 2 of 2 kg, arm 2 of 0.8 m) at 1.5 m.
    """
    nominal = nominal_robot() if robot is None else robot
    equal = BarLayout.equal(1.5, 6)
    return {
        "spacing_1.5": (nominal, equal),
        "spacing_1.1": (nominal, BarLayout.equal(1.1, 6)),
        "spacing_1.8": (nominal, BarLayout.equal(1.8, 6)),
        "mixed": (nominal, BarLayout.from_spacings(PAPER_MIXED_SPACINGS)),
        "heights": (nominal, BarLayout.from_spacings([1.5] * 5, list(HEIGHTS))),
        "mass_3_to_1": (edit_robot(nominal, masses=MASS_RATIOS["3:1"]), equal),
        "mass_5_to_1": (edit_robot(nominal, masses=MASS_RATIOS["5:1"]), equal),
        "mass_1_to_2": (edit_robot(nominal, masses=MASS_RATIOS["1:2"]), equal),
        "asymmetric": (edit_robot(nominal, **ASYMMETRIC), equal),
    }


# --- metrics of a planned traverse ------------------------------------------------


def _phase_effort(t: NDArray[np.float64], tau: NDArray[np.float64],
                  tau_mid: NDArray[np.float64], scheme: str) -> float:
    h = np.diff(t)
    sq = np.sum(tau**2, axis=1)
    if scheme != "trapezoidal":  # Simpson's rule on the quadratic torque
        mid = np.sum(tau_mid[:-1] ** 2, axis=1)
        return float(np.sum(h / 6 * (sq[:-1] + 4 * mid + sq[1:])))
    return float(np.sum(h / 2 * (sq[:-1] + sq[1:])))


def _time_fraction(t: NDArray[np.float64], flag: NDArray[np.float64]) -> float:
    """Trapezoidal time average of ``flag`` (0/1 or any value) over the knots ``t``."""
    h = np.diff(t)
    return float(np.sum(h * 0.5 * (flag[:-1] + flag[1:])) / np.sum(h))


def traverse_metrics(traj: Trajectory) -> dict[str, float]:
    """Table values of one traverse, from the trajectory's arrays and stats only.

    Returns:
        ``peak_theta1``, ``peak_theta2``: largest |angle| over the knots of every
        phase, in each phase's own rooting (theta1 the gripping arm from the
        downward vertical, theta2 the shoulder) [rad]; ``turn_theta1``: largest
        |theta1| at a knot where theta1 turns back (a swing amplitude, not a catch
        pose; nan if theta1 never turns) [rad]; ``mean_theta1``,
        ``mean_theta2``: time means of |angle| (trapezoidal) [rad]; ``theta2_travel``: total
        variation of theta2 within phases [rad]; ``peak_torque``: largest |tau|
        at knots and Hermite-Simpson midpoints [N m]; ``effort``: the scheme's
        quadrature of int tau^2 dt [N^2 m^2 s]; ``duration`` [s];
        ``swingup_straight``: fraction of the first phase's time with
        |theta2| < :data:`STRAIGHT_ARMS`; ``swingup_mean_theta2``: time mean of
        |theta2| over the first phase [rad]; ``ipopt_time``: IPOPT wall time of
        every solve (including graph-mode seeding) [s]; ``wall_time``: the whole
        :func:`plan_traverse` call [s]; ``iterations``; ``state_error``: largest
        re-integration state error.
    """
    effort, travel, abs_int, turn_peak = 0.0, 0.0, np.zeros(2), float("nan")
    for p in range(traj.n_phases):
        s = traj.phase_slice(p)
        th1 = traj.q[s, 0]
        d = np.diff(th1)
        turns = np.flatnonzero(d[:-1] * d[1:] < 0) + 1
        if turns.size:
            turn_peak = float(np.nanmax([turn_peak, *np.abs(th1[turns])]))
        effort += _phase_effort(traj.time[s], traj.tau[s], traj.tau_mid[s], traj.scheme)
        travel += float(np.sum(np.abs(np.diff(traj.q[s, 1]))))
        for j in range(2):
            abs_int[j] += _time_fraction(traj.time[s], np.abs(traj.q[s, j])) * (
                traj.time[s.stop - 1] - traj.time[s.start])
    s0 = traj.phase_slice(0)
    t0, th2 = traj.time[s0], np.abs(traj.q[s0, 1])
    peak_tau = float(np.nanmax(np.abs(np.concatenate([traj.tau.ravel(), traj.tau_mid.ravel()]))))
    st = traj.stats
    return {"peak_theta1": float(np.max(np.abs(traj.q[:, 0]))),
            "peak_theta2": float(np.max(np.abs(traj.q[:, 1]))),
            "turn_theta1": turn_peak,
            "mean_theta1": float(abs_int[0] / traj.duration),
            "mean_theta2": float(abs_int[1] / traj.duration),
            "theta2_travel": travel, "peak_torque": peak_tau, "effort": effort,
            "duration": traj.duration,
            "swingup_straight": _time_fraction(t0, (th2 < STRAIGHT_ARMS).astype(float)),
            "swingup_mean_theta2": _time_fraction(t0, th2),
            "ipopt_time": float(st["solve_time"] + st.get("seed_solve_time", 0.0)),
            "wall_time": float(st["wall_time"]), "iterations": float(st["iterations"]),
            "state_error": float(traj.verification["max_state_error"])}


# --- running cases ----------------------------------------------------------------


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
        """Whether the plan converged."""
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


@dataclass(frozen=True)
class Config:
    """Sizes of a run (full or quick).

    Attributes:
        n_bars: Bars of the traverses of studies 1, 2 and 4.
        ratios: Mass-ratio labels (keys of :data:`MASS_RATIOS`).
        spacings: Equal spacings [m]; the mixed layout is added when ``mixed``.
        mixed: Include the paper's mixed spacings.
        seeds: Noise seeds per cost, scheme and case.
        cost_spacings: Spacings of the single swings of the cost study [m].
        costs: Cost labels (keys of :data:`COSTS`).
        catch_spacings: Spacings of the rest-vs-impact comparison [m].
        bisection_steps: Halvings of the spacing bracket.
        sweep: Extra spacings probed for the peak-torque curve [m].
        torque_steps: Halvings of the torque-limit bracket (0 skips that study).
        staircase: Staircase layouts to plan (``"up"``, ``"down"``).
    """

    n_bars: int = 6
    ratios: tuple[str, ...] = tuple(MASS_RATIOS)
    spacings: tuple[float, ...] = EQUAL_SPACINGS
    mixed: bool = True
    seeds: int = 50
    cost_spacings: tuple[float, ...] = EQUAL_SPACINGS
    costs: tuple[str, ...] = tuple(COSTS)
    catch_spacings: tuple[float, ...] = (1.1, 1.5, 1.8)
    bisection_steps: int = 7
    sweep: tuple[float, ...] = (1.6, 1.7, 1.8, 1.9, 1.95)
    torque_steps: int = 6
    staircase: tuple[str, ...] = ("up", "down")


FULL = Config()
QUICK = Config(n_bars=4, ratios=("1:1", "5:1"), spacings=(1.1, 1.8), mixed=False, seeds=3,
               cost_spacings=(1.5,), catch_spacings=(1.5,), bisection_steps=1, sweep=(),
               torque_steps=0,
               staircase=("up",))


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


def spacing_layouts(cfg: Config) -> dict[str, BarLayout]:
    """Table II layouts by label."""
    out = {f"{d} m": BarLayout.equal(d, cfg.n_bars) for d in cfg.spacings}
    if cfg.mixed:
        out["mixed " + "/".join(f"{s}" for s in PAPER_MIXED_SPACINGS)] = \
            BarLayout.from_spacings(PAPER_MIXED_SPACINGS)
    return out


def spacing_study(cfg: Config, data_dir: Path) -> list[CaseResult]:
    """Table II: the nominal robot on each spacing."""
    robot = nominal_robot()
    return [run_case(f"spacing_{i}", label, TraverseSpec(robot, layout), data_dir)
            for i, (label, layout) in enumerate(spacing_layouts(cfg).items())]


def two_bar_rest(robot: Robot, spacing: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rest state holding the bar at the origin with the free hand on the bar at -spacing."""
    qg = goal_configuration(robot, (spacing, 0.0))
    q0 = np.array([qg[0] + qg[1] + np.pi, -qg[1]])
    return (q0 + np.pi) % (2 * np.pi) - np.pi, np.zeros(2)


def _cold_guess(spec: PhaseSpec, tr: Transcription, seed: int) -> PhaseResult:
    """Zeros + N(0, 0.1) noise (states, torques) and steps at dt_goal: a cold start."""
    rng = np.random.default_rng(seed)
    n, nq, nu = spec.knots, spec.robot.nq, spec.robot.nu
    x = rng.normal(0.0, 0.1, (n, 2 * nq))
    if spec.start is not None:
        x[0] = np.concatenate(spec.start)
    mid = rng.normal(0.0, 0.1, (n - 1, nu)) if tr.scheme != "trapezoidal" else None
    guess = types.SimpleNamespace(q=x[:, :nq], v=x[:, nq:], tau=rng.normal(0.0, 0.1, (n, nu)),
                                  tau_mid=mid, h=np.full(n - 1, tr.dt_goal), a=None, stages=None)
    return cast(PhaseResult, guess)  # the fields solve_phase reads from a warm start


def cost_cases(cfg: Config) -> dict[str, PhaseSpec]:
    """Single phases of the cost study: the swing-up to 1.5 m, then swings per spacing."""
    robot = nominal_robot()
    out = {"swing-up 1.5 m": PhaseSpec(robot, (1.5, 0.0), 30, (np.zeros(2), np.zeros(2)))}
    for d in cfg.cost_spacings:
        out[f"swing {d} m"] = PhaseSpec(robot, (d, 0.0), 20, two_bar_rest(robot, d))
    return out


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


BEST_BASIN = 0.01
"""Relative objective gap within which a converged solve counts as the best one found."""


def summarize_costs(records: Sequence[dict[str, Any]], by: Sequence[str]) -> list[dict[str, Any]]:
    """Aggregate cost-study records grouped by the keys ``by`` (first-seen order).

    Per group: ``seeds``, ``converged``, ``rate``, ``median_iterations`` and
    ``median_solve_ms`` over converged solves, ``median_build_ms`` over all,
    ``best_rate``: converged solves within :data:`BEST_BASIN` of the best objective
    of their (cost, scheme, case), over all seeds; ``failures``: status counts.
    """
    best: dict[tuple[str, str, str], float] = {}
    for r in records:
        if r["converged"]:
            k = (r["cost"], r["scheme"], r["case"])
            best[k] = min(best.get(k, np.inf), r["objective"])
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault(tuple(r[b] for b in by), []).append(r)
    out = []
    for key, rs in groups.items():
        ok = [r for r in rs if r["converged"]]
        near = [r for r in ok if r["objective"] - best[(r["cost"], r["scheme"], r["case"])]
                <= BEST_BASIN * max(abs(best[(r["cost"], r["scheme"], r["case"])]), 1e-12)]
        fails = Counter(r["status"] for r in rs if not r["converged"])
        out.append(dict(zip(by, key, strict=True)) | {
            "seeds": len(rs), "converged": len(ok), "rate": len(ok) / len(rs),
            "median_iterations": statistics.median(r["iterations"] for r in ok) if ok else None,
            "median_solve_ms": 1e3 * statistics.median(r["solve_time"] for r in ok) if ok else None,
            "median_build_ms": 1e3 * statistics.median(r["build_time"] for r in rs),
            "best_rate": len(near) / len(rs),
            "failures": ", ".join(f"{s} x{n}" for s, n in sorted(fails.items())) or "none"})
    return out


# --- beyond the paper ---------------------------------------------------------------


def staircase_study(cfg: Config, data_dir: Path, step: float = 0.3) -> list[CaseResult]:
    """Flat, rising and falling bars (``step`` [m] per bar), 1.5 m apart, nominal robot."""
    robot = nominal_robot()
    n = cfg.n_bars
    layouts = {"flat": np.zeros(n), "up": step * np.arange(n), "down": -step * np.arange(n)}
    labels = {"flat": "flat", "up": f"up {step:+.1f} m/bar", "down": f"down {-step:+.1f} m/bar"}
    return [run_case(f"stairs_{name}", labels[name],
                     TraverseSpec(robot, BarLayout.from_spacings([1.5] * (n - 1), heights)),
                     data_dir)
            for name, heights in layouts.items() if name == "flat" or name in cfg.staircase]


ASYMMETRIC = {"masses": {"hand2": 2.0}, "arm_lengths": {"arm2": 0.8}}
"""Asymmetric robot edit: hand 2 of 2 kg on a 0.8 m arm 2."""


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


BISECTION_GUESSES = (("auto", 0), ("noise", 0), ("noise", 1))
"""Guesses tried in turn at each bisection probe: a probe fails only if all fail."""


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

    Bisection between the nominal 25 N m and 1 N m (expected infeasible).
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

    probes, lo, hi = bisect(probe, 25.0, 1.0, cfg.torque_steps)
    return probes, lo, hi


def locked_pendulum_period(robot: Robot) -> float:
    r"""Small-oscillation period of the robot with straight arms (theta2 locked at 0) [s].

    ``T = 2 pi sqrt(M_11(0) / k)``, with ``M_11`` the grip-axis inertia from
    Pinocchio's CRBA and ``k = d g_1 / d theta1`` at the dead hang (central difference).
    """
    import pinocchio as pin

    model, data = robot.model, robot.model.createData()
    q0 = np.zeros(robot.nq)
    m11 = float(pin.crba(model, data, q0)[0, 0])
    eps = 1e-6
    dq = np.zeros(robot.nq)
    dq[0] = eps
    k = float((pin.computeGeneralizedGravity(model, data, q0 + dq)[0]
               - pin.computeGeneralizedGravity(model, data, q0 - dq)[0]) / (2 * eps))
    return float(2 * np.pi * np.sqrt(m11 / k))


def swingup_half_periods(traj: Trajectory) -> list[float]:
    """Times between successive extremes of theta1 in the swing-up (first phase) [s].

    Extremes are knots where theta1 changes direction (knot resolution, 25-100 ms).
    """
    s = traj.phase_slice(0)
    t, th = traj.time[s], traj.q[s, 0]
    d = np.diff(th)
    turns = [k + 1 for k in range(len(d) - 1) if d[k] * d[k + 1] < 0]
    return [float(b - a) for a, b in zip(t[turns][:-1], t[turns][1:], strict=True)]
