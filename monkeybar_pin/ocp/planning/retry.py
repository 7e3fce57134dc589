"""The retry ladder of one phase: deterministic second tries when the first one is not good.

The first rung is the plain solve (:func:`~monkeybar_pin.ocp.planning.phase.solve_phase` with
the traverse's guess and seed), so a phase that succeeds there, in the hanging
catch pose and inside its time window, is planned exactly as without the ladder.
The ladder climbs only when that solve fails or ends in a flipped catch pose
(:mod:`~monkeybar_pin.ocp.planning.branches`); whether a result uses all of its duration
window (:mod:`~monkeybar_pin.ocp.planning.horizon`) is recorded but kept: the paper's
swing-up always does, and a wider horizon there cost time without a cheaper
plan. Each later rung is one solve:

* for each horizon (the given one, then wider ones up to a few pendulum periods),
* noise guesses with derived seeds,
* a straight-line guess to each catch pose (hanging first; the first rung's own
  guess is not repeated),
* on a horizon longer than one pendulum period, an energy-pumping guess
  (a multi-swing step).

When the plain solve failed (not when it ended in another pose), the first retry is
that same solve with the dynamics lifted (:data:`LIFTED`), unless it is a swing-up
whose horizon is passed over (above).

A swing-up from the dead hang whose plain solve failed has to pump its energy in
by swinging: its ladder passes over the horizons whose duration window cannot hold
one pendulum period, and on each other horizon tries the pumping guess first. One
whose plain solve reached the bar in another pose needed no pumping; its ladder is
a swing's.

It stops at the first good result (hanging, or the required pose) or when the
phase's time budget is spent, and keeps the cheapest success. Every solve is
recorded as an :class:`Attempt`.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.branches import HANGING, branch_index, catch_pose_count
from monkeybar_pin.ocp.planning.guess import goal_configurations
from monkeybar_pin.ocp.planning.horizon import (
    at_bound,
    horizon_scales,
    max_duration,
    pendulum_period,
    widened,
)
from monkeybar_pin.ocp.planning.phase import PhaseResult, solve_phase
from monkeybar_pin.ocp.planning.scales import resolved
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription

Finish = Callable[[PhaseResult], tuple[PhaseResult, int]]
"""Turns a solved phase into the kept one (and its refinement rounds)."""

HORIZON_PERIODS = 3.0
"""Widest horizon of the ladder, in pendulum periods of the hanging robot."""
NOISE_SEEDS = 2
"""Noise guesses per horizon."""
SEED_STRIDE = 1000
"""Offset between the derived noise seeds of a phase."""
LIFTED = "implicit"
"""Dynamics form of the ladder's first retry after a failed plain solve of explicit
dynamics: the same guess, with the accelerations as variables held to
``M(q) a + b(q, v) = S tau``. Both forms have the same solutions at the collocation
nodes, so the retry solves the same discrete problem; lifting the accelerations
leaves IPOPT a less nonlinear problem that converges from guesses the explicit form
fails from (RicMonk's swings at their default horizon)."""


@dataclass(frozen=True)
class Rung:
    """One solve of the ladder.

    Attributes:
        guess: Guess kind (``"auto"``, ``"linear"``, ``"noise"``, ``"pump"``).
        seed: Noise seed.
        goal: Index of the catch pose the guess aims at (``None``: the guess's own).
        scale: Horizon factor (:func:`~monkeybar_pin.ocp.planning.horizon.widened`).
        swings: Oscillation periods of a pump guess.
        dynamics: Form of the dynamics constraints for this solve, or ``None``: the
            transcription's (see :data:`LIFTED`).
    """

    guess: str
    seed: int
    goal: int | None = None
    scale: float = 1.0
    swings: int = 1
    dynamics: str | None = None

    def label(self) -> str:
        """Short description, e.g. ``"linear to pose 1, horizon x2"``."""
        what = {"noise": f"noise seed {self.seed}", "auto": f"{self.guess} seed {self.seed}",
                "pump": f"pump {self.swings} swings"}.get(self.guess, self.guess)
        if self.goal is not None:
            what += f" to pose {self.goal}"
        what += "" if self.dynamics is None else f", {self.dynamics} dynamics"
        return what + ("" if self.scale == 1.0 else f", horizon x{self.scale:.3g}")


@dataclass(frozen=True)
class Attempt:
    """What one rung gave.

    Attributes:
        rung: The rung.
        status: IPOPT's return status.
        success: Whether IPOPT converged.
        pose: Catch pose the phase ended in (0: hanging), or ``None`` on failure.
        at_bound: Whether it used its whole duration window.
        effort: Its effort [N^2 m^2 s], or ``None``.
        duration: Its duration [s], or ``None``.
        solve_time: Solver wall time [s].
    """

    rung: Rung
    status: str
    success: bool
    pose: int | None = None
    at_bound: bool = False
    effort: float | None = None
    duration: float | None = None
    solve_time: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (the rung inlined, with its label)."""
        out = asdict(self)
        out["rung"] = {**asdict(self.rung), "label": self.rung.label()}
        return out

    def label(self) -> str:
        """One line: the rung and its outcome."""
        if not self.success:
            return f"{self.rung.label()}: {self.status}"
        return f"{self.rung.label()}: pose {self.pose}, effort {self.effort:.4g}"


@dataclass(frozen=True, eq=False)
class StepOutcome:
    """The ladder's result for one phase.

    Attributes:
        result: The chosen solution, or ``None`` if every rung failed.
        attempts: Every solve, in order.
        error: The first rung's failure, or ``None``.
        wall_time: Wall time of the ladder [s].
        refinements: Refinement rounds of the chosen result (by ``finish``).
    """

    result: PhaseResult | None
    attempts: tuple[Attempt, ...]
    error: PlanningFailed | None
    wall_time: float
    refinements: int = 0


def rungs(spec: PhaseSpec, tr: Transcription, guess: str, seed: int,
          pose: int | None = None, failed: bool = True) -> Iterator[Rung]:
    """The ladder of ``spec`` after its first (plain) rung.

    Args:
        spec: The phase.
        tr: Transcription (its ``dt_goal`` is the phase's unless the spec sets one).
        guess: The traverse's guess kind.
        seed: The phase's seed.
        pose: Required catch pose, or ``None`` (hanging preferred).
        failed: Whether the plain solve failed. A swing-up that reached the bar, if in
            another pose, got its energy in without pumping, so its ladder is a
            swing's: noise and straight lines first on every horizon.
    """
    tr = resolved(tr, spec.robot)
    dt0 = tr.step if spec.dt_goal is None else spec.dt_goal
    goals = [pose] if pose is not None else list(range(catch_pose_count(spec)))
    period = pendulum_period(spec.robot)
    first = resolved_guess(spec, guess) if pose is None else "linear"
    swing_up = dead_hang(spec) and failed
    for k, scale in enumerate((1.0, *horizon_scales(spec, dt0, HORIZON_PERIODS))):
        duration = (spec.knots - 1) * dt0 * scale
        pump = Rung("pump", seed, goals[0], scale, max(1, round(duration / period)))
        if swing_up:  # energy comes in by swinging: a window that holds no swing is
            if max_duration(spec, dt0) * scale < period:  # passed over, pumping first
                continue
            yield pump
        for j in range(1, NOISE_SEEDS + 1):
            yield Rung("noise", seed + SEED_STRIDE * (j + NOISE_SEEDS * k), None, scale)
        for goal in goals:
            if not (scale == 1.0 and first == "linear" and goal == goals[0]):  # the first rung
                yield Rung("linear", seed, goal, scale)
        if not swing_up and duration > period:
            yield pump


def _holds_a_swing(spec: PhaseSpec, tr: Transcription) -> bool:
    """Whether the plain solve's horizon can hold what the phase must do.

    False only for a swing-up from the dead hang whose duration window is shorter than
    one pendulum period: it must pump its energy in by swinging, so the ladder passes
    over that horizon (:func:`rungs`), and re-solving it lifted would not help either.
    """
    dt0 = tr.step if spec.dt_goal is None else spec.dt_goal
    return not dead_hang(spec) or max_duration(spec, dt0) >= pendulum_period(spec.robot)


def dead_hang(spec: PhaseSpec) -> bool:
    """Whether ``spec`` starts hanging still (every angle and speed zero): a swing-up."""
    return spec.start is not None and not np.any(np.concatenate(spec.start))


def resolved_guess(spec: PhaseSpec, guess: str) -> str:
    """The guess kind ``guess`` stands for in ``spec``.

    ``"auto"`` is resolved as :func:`~monkeybar_pin.ocp.planning.guess.seed_guess` does.
    """
    if guess != "auto":
        return guess
    return "noise" if dead_hang(spec) else "linear"


def merit(result: PhaseResult, tr: Transcription) -> float:
    """What the ladder minimises among successes.

    The duration [s] for ``min_time``, else the effort [N^2 m^2 s].
    """
    return result.duration if tr.objective == "min_time" else result.effort


def _solve(spec: PhaseSpec, tr: Transcription, solver: SolverOptions,
           rung: Rung) -> PhaseResult:
    if rung.dynamics is not None:
        tr = replace(tr, dynamics=rung.dynamics)  # type: ignore[arg-type]
    ph = widened(spec, tr.step if spec.dt_goal is None else spec.dt_goal, rung.scale)
    goal = None if rung.goal is None else goal_configurations(spec.robot, spec.target)[rung.goal]
    return solve_phase(ph, tr, solver, guess=rung.guess, seed=rung.seed, goal=goal,
                       swings=rung.swings)


def _attempt(spec: PhaseSpec, tr: Transcription, solver: SolverOptions, rung: Rung,
             ) -> tuple[PhaseResult | None, Attempt, PlanningFailed | None]:
    t0 = time.perf_counter()
    try:
        res = _solve(spec, tr, solver, rung)
    except PlanningFailed as err:
        return None, Attempt(rung, err.status, False, solve_time=time.perf_counter() - t0), err
    dt = res.spec.dt_goal if res.spec.dt_goal is not None else tr.step
    return res, Attempt(rung, res.report.status, True, branch_index(spec, res.q[-1]),
                        at_bound(res.duration, res.spec, dt), res.effort, res.duration,
                        time.perf_counter() - t0), None


def solve_step(spec: PhaseSpec, tr: Transcription, solver: SolverOptions, *,
               guess: str, seed: int, budget: float, pose: int | None = None,
               finish: Finish | None = None,
               report: Callable[[Attempt], None] | None = None,
               tolerance: float | None = None) -> StepOutcome:
    """Solve one phase, climbing the ladder when the plain solve is not good.

    Args:
        spec: The phase (with its start).
        tr: Transcription.
        solver: IPOPT options.
        guess: The traverse's guess kind (first rung).
        seed: The phase's seed.
        budget: Wall-time budget of the rungs after the first [s], counted from the
            end of the first rung (its solve and refinement), so that a robot whose
            one solve is slow still gets its retries; 0 runs the first rung only.
        pose: Required catch pose (a result ending in another is not kept), or
            ``None``: the hanging pose is preferred, another is kept only when cheaper.
        finish: Applied to each result before it is kept (verified refinement);
            returns the finished result and its refinement rounds. A result whose
            finishing fails counts as a failed rung.
        report: Called with each rung's :class:`Attempt` after the first, and with
            the first one's when the ladder climbs past it (the ladder's progress).
        tolerance: Verification tolerance [rad, rad/s]: a finished result still
            above it does not stop the ladder, and any verified result is kept
            before an unverified one (``None``: every result counts as verified).
    """
    t0 = time.perf_counter()
    tr = resolved(tr, spec.robot)
    wanted = HANGING if pose is None else pose
    first = Rung(guess, seed) if pose is None else Rung("linear", seed, pose)
    res, att, error = _attempt(spec, tr, solver, first)
    retries: float | None = None  # when the retries began (the budget is theirs)
    attempts, kept = [att], []
    ladder: Iterator[Rung] = iter(rungs(spec, tr, guess, seed, pose, failed=res is None))
    if res is None and tr.dynamics == "explicit" and _holds_a_swing(spec, tr):
        ladder = itertools.chain([replace(first, dynamics=LIFTED)], ladder)  # lifted first
    while True:
        if res is not None and (pose is None or att.pose == pose):
            try:
                kept.append(finish(res) if finish is not None else (res, 0))
            except PlanningFailed as err:
                attempts[-1] = replace(att, status=f"refinement: {err.status}", success=False)
            else:
                if not _verifies(kept[-1][0], tolerance):
                    attempts[-1] = replace(att, status="refinement: Unverified")
                elif att.pose == wanted:
                    break
        rung = next(ladder, None)
        if retries is None and report is not None and rung is not None and budget > 0:
            report(attempts[0])  # the plain solve was not good: say so before climbing
        retries = time.perf_counter() if retries is None else retries
        if rung is None or budget <= 0 or time.perf_counter() - retries > budget:
            break
        res, att, _ = _attempt(spec, tr, solver, rung)
        attempts.append(att)
        if report is not None:
            report(att)
    good = [r for r in kept if _verifies(r[0], tolerance)] or kept
    best = min(good, key=lambda r: merit(r[0], tr)) if good else None
    return StepOutcome(None if best is None else best[0], tuple(attempts),
                       error if best is None else None, time.perf_counter() - t0,
                       0 if best is None else best[1])


def _verifies(result: PhaseResult, tolerance: float | None) -> bool:
    """Whether ``result`` re-integrates within ``tolerance`` (always, without one)."""
    ver = result.verification
    return tolerance is None or ver is None or ver.max_state_error <= tolerance


def first_failure(outcome: StepOutcome) -> PlanningFailed:
    """The failure to report for a step whose ladder kept nothing."""
    if outcome.error is not None:
        return outcome.error
    return PlanningFailed("No_Acceptable_Solution", {}, np.zeros(0))
