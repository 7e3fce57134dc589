"""Recovery from a missed catch: keep the grip, re-plan a swing to the same bar.

When the hybrid simulator reports a miss (the hand passed the bar outside the
capture radius, or no catch by the overrun), :class:`Recovery` plans a new swing of
the planning model from the state at the miss to the same bar, a swing-up-like
phase (the phase NLP with that start state, from the swing-up's noise guesses, then
a straight line to the goal), and tracks it with TVLQR (through the same state
filter as the traverse, when one is given). The re-plan is taken as instantaneous:
the simulator does not advance while it is solved.

The new swing arrives at rest, or moving with its hand no faster than
:attr:`RecoveryOptions.catch_speed` (a catch with velocity), and it is tracked with
the low final gains of :data:`RECOVERY_WEIGHTS`. When a recovery
swing misses too, the next attempt re-aims: the robot saw (through its planning
model's kinematics and the measured angles) where its hand passed closest to the
bar, and the new swing aims that offset to the other side of the bar
(:attr:`RecoveryOptions.aim_gain`), which cancels most of the systematic part of a
model error.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._checks import check_fields, check_nonneg, check_positive
from monkeybar_pin.errors import InvalidParameter, PlanningFailed, UnreachableBar
from monkeybar_pin.ocp.planning.guess import seed_guess
from monkeybar_pin.ocp.planning.phase import PhaseResult, build_phase, result_from, sample_result
from monkeybar_pin.ocp.transcription.dircol import PhaseBlock, PhaseSpec, hand_in_plane
from monkeybar_pin.ocp.transcription.nlp import NLP
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.ocp.transcription.schemes import SCHEMES
from monkeybar_pin.ocp.transcription.solve import solve_nlp
from monkeybar_pin.robot.dynamics import dynamics_of
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import rooted_at
from monkeybar_pin.tracking.protocols import Control, Controller
from monkeybar_pin.tracking.tvlqr import (
    LOW_FINAL_WEIGHTS,
    PhaseReference,
    TrackingWeights,
    TVLQRController,
)

RECOVERY_WEIGHTS = LOW_FINAL_WEIGHTS
"""TVLQR weights of a recovery swing. A miss mostly means that the model is wrong, and
then the default final weights make gains that saturate the torque in the last tenths
of a second of the swing."""


@dataclass(frozen=True)
class RecoveryOptions:
    """Settings of the recovery swing.

    Attributes:
        attempts: Recovery swings tried per phase before the run is given up; each
            one starts from the miss of the one before.
        knots: Knots of the recovery swing.
        dt_goal: Nominal time step of the recovery swing [s].
        catch_speed: None: the swing arrives at rest; a bound [m/s]: the hand may
            arrive moving at up to this speed (catch with velocity; the simulator's
            rest gripper catches at any speed).
        aim_gain: Re-aiming of the attempts after the first [-]: the new swing aims at
            the previous aim point minus ``aim_gain`` times the previous swing's
            closest-approach offset from the bar (hand minus bar, as the planning
            model's kinematics see the measured angles); 0: every swing aims at the bar.
    """

    attempts: int = 5
    knots: int = 30
    dt_goal: float = 0.08
    catch_speed: float | None = None
    aim_gain: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.attempts, int) or self.attempts < 0 or self.knots < 3:
            raise InvalidParameter("RecoveryOptions needs attempts >= 0 and knots >= 3")
        check_fields(self, ("dt_goal",), check_positive)
        check_nonneg("RecoveryOptions", "aim_gain", self.aim_gain)
        if self.catch_speed is not None:
            check_nonneg("RecoveryOptions", "catch_speed", self.catch_speed)


_GUESSES = (("noise", 0), ("noise", 1), ("linear", 0))
Wrap = Callable[[Controller, tuple[Robot, ...]], Controller]


def constrain_catch_speed(nlp: NLP, block: PhaseBlock, speed: float, name: str) -> None:
    """Bound the free hand's speed at the last knot of ``block`` by ``speed`` [m/s].

    The swing may then arrive moving (a catch with velocity) instead of at rest.
    """
    robot = block.spec.robot
    q, v = block.X[-1, : robot.nq].T, block.X[-1, robot.nq:].T
    pdot = dynamics_of(robot).frame(robot.free_hand_frame).pdot(q, v)
    nlp.constrain(f"{name}/catch_speed", ca.sumsqr(pdot), -np.inf, speed**2)
    nlp.structure.append(("catch_speed",))


@dataclass
class _Aim:
    """Where the last recovery swing aimed and where its hand passed closest.

    Attributes:
        phase: Phase index of the swing.
        target: The bar, relative to the grip bar (plane coordinates) [m].
        aim: The swing's aim point (same coordinates) [m].
        offset: Hand minus bar at the closest approach seen so far [m] (None before
            the swing runs).
    """

    phase: int
    target: NDArray[np.float64]
    aim: NDArray[np.float64]
    offset: NDArray[np.float64] | None = None

    def see(self, hand: NDArray[np.float64]) -> None:
        """Record a measured hand position [m] if it is the closest to the bar yet."""
        d = hand - self.target
        if self.offset is None or d @ d < self.offset @ self.offset:
            self.offset = d


class Recovery:
    """Re-plans a missed swing from the state at the miss (``simulate(recovery=...)``).

    Args:
        model: The planning model (source rooting).
        weights: TVLQR weights of the recovery swing (default :data:`RECOVERY_WEIGHTS`).
        options: Recovery settings.
        wrap: Puts a filter in front of the recovery controller, e.g.
            ``lambda ctl, robots: Filtered(ctl, robots, filter_options)``.
    """

    def __init__(self, model: Robot, weights: TrackingWeights | None = None,
                 options: RecoveryOptions | None = None, wrap: Wrap | None = None) -> None:
        self.model, self.weights = model, weights or RECOVERY_WEIGHTS
        self.options = options or RecoveryOptions()
        self.wrap = wrap
        self.attempts = self.options.attempts
        self.planned = 0
        self.failed = 0
        self._last: _Aim | None = None

    def _solve(self, spec: PhaseSpec) -> PhaseResult | None:
        """The recovery swing from the guesses in turn; None if none converges."""
        tr = Transcription(dt_goal=self.options.dt_goal)
        solver = SolverOptions(max_iter=300, verify=False)
        for guess, seed in _GUESSES:
            nlp, block = build_phase(spec, tr)
            if self.options.catch_speed is not None:
                constrain_catch_speed(nlp, block, self.options.catch_speed, "recovery")
            seed_guess(nlp, block, guess, seed)
            try:
                w, report = solve_nlp(nlp, solver)
            except PlanningFailed:
                continue
            return result_from(nlp, block, w, report, verify=False)
        return None

    def aim_for(self, p: int, target: NDArray[np.float64], attempt: int) -> NDArray[np.float64]:
        """The aim point [m] of attempt ``attempt`` of phase ``p`` at the bar ``target``.

        The first attempt aims at the bar; a later one at the previous aim minus
        ``aim_gain`` times the previous swing's closest-approach offset.
        """
        last = self._last
        if (attempt == 0 or last is None or last.offset is None or last.phase != p
                or not np.allclose(last.target, target)):
            return target.copy()
        return last.aim - self.options.aim_gain * last.offset

    def retry(self, p: int, grip: str, x: NDArray[np.float64], target: NDArray[np.float64],
              attempt: int = 0) -> tuple[Control, float, NDArray[np.float64]] | None:
        """A TVLQR-tracked new swing from ``x`` to ``target``; None if it cannot be planned.

        ``attempt`` counts the recovery swings of this miss before this one (0: the
        first, aimed at the bar; later ones are re-aimed, :meth:`aim_for`).
        """
        robot = rooted_at(self.model, grip)
        nq = robot.nq
        x = np.asarray(x, dtype=float)
        target = np.asarray(target, dtype=float)
        opt = self.options

        def swing_to(point: NDArray[np.float64]) -> PhaseSpec:
            return PhaseSpec(robot, (float(point[0]), float(point[1])), opt.knots,
                             (x[:nq], x[nq:]), end_at_rest=opt.catch_speed is None, index=p)

        aim = self.aim_for(p, target, attempt)
        try:
            spec = swing_to(aim)
        except UnreachableBar:  # re-aimed out of reach: aim at the bar itself
            aim = target.copy()
            spec = swing_to(aim)
        self._last = None
        result = self._solve(spec)
        if result is None:
            self.failed += 1
            return None
        self.planned += 1
        seen = self._last = _Aim(p, target, aim)
        q = ca.SX.sym("q", nq)
        hand = ca.Function("hand", [q], [hand_in_plane(robot, q)])
        ref = PhaseReference.fit(robot, result.time,
                                 lambda t: np.concatenate(sample_result(result, t)),
                                 SCHEMES[result.scheme].reference_degree, target)
        ctl: Controller = TVLQRController.from_references((ref,), self.weights)
        if self.wrap is not None:
            ctl = self.wrap(ctl, (robot,))
        inner = ctl

        def control(s: float, xm: NDArray[np.float64]) -> NDArray[np.float64]:
            seen.see(np.asarray(hand(xm[:nq]), dtype=float).ravel())
            return inner.control(0, s, xm)

        return control, ref.duration, ref.knots
