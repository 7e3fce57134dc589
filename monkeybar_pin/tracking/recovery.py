"""Recovery from a missed catch: keep the grip, re-plan a swing to the same bar.

When the hybrid simulator reports a miss (the hand passed the bar outside the
capture radius, or no catch by the overrun), :class:`Recovery` plans a new swing of
the planning model from the state at the miss to the same bar, a swing-up-like
phase (:func:`~monkeybar_pin.ocp.phase.solve_phase` with that start state, a
noise guesses of the swing-up, then a straight line to the goal), and tracks it with TVLQR (through
the same state filter as the traverse, when one is given). The re-plan is taken
as instantaneous: the simulator does not advance while it is solved. With
``RecoveryOptions(catch_speed=...)`` the new swing may arrive moving, its hand no
faster than that bound (a catch with velocity, for grippers that hold an impact).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from monkeybar_pin._checks import check_fields, check_nonneg, check_positive
from monkeybar_pin.errors import InvalidParameter, PlanningFailed
from monkeybar_pin.ocp.dircol import PhaseBlock, PhaseSpec
from monkeybar_pin.ocp.guess import seed_guess
from monkeybar_pin.ocp.nlp import NLP
from monkeybar_pin.ocp.phase import PhaseResult, build_phase, result_from, sample_result
from monkeybar_pin.ocp.problem import SolverOptions, Transcription
from monkeybar_pin.ocp.schemes import SCHEMES
from monkeybar_pin.ocp.solve import solve_nlp
from monkeybar_pin.robot.dynamics import dynamics_of
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import rooted_at
from monkeybar_pin.tracking.protocols import Control, Controller
from monkeybar_pin.tracking.tvlqr import PhaseReference, TrackingWeights, TVLQRController


@dataclass(frozen=True)
class RecoveryOptions:
    """Settings of the recovery swing.

    Attributes:
        attempts: Recovery swings tried per phase before the run is given up.
        knots: Knots of the recovery swing.
        dt_goal: Nominal time step of the recovery swing [s].
        catch_speed: None: the swing arrives at rest; a bound [m/s]: the hand may
            arrive moving at up to this speed (catch with velocity).
    """

    attempts: int = 1
    knots: int = 30
    dt_goal: float = 0.08
    catch_speed: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.attempts, int) or self.attempts < 0 or self.knots < 3:
            raise InvalidParameter("RecoveryOptions needs attempts >= 0 and knots >= 3")
        check_fields(self, ("dt_goal",), check_positive)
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


class Recovery:
    """Re-plans a missed swing from the state at the miss (``simulate(recovery=...)``).

    Args:
        model: The planning model (source rooting).
        weights: TVLQR weights of the recovery swing.
        options: Recovery settings.
        wrap: Puts a filter in front of the recovery controller, e.g.
            ``lambda ctl, robots: Filtered(ctl, robots, filter_options)``.
    """

    def __init__(self, model: Robot, weights: TrackingWeights | None = None,
                 options: RecoveryOptions | None = None, wrap: Wrap | None = None) -> None:
        self.model, self.weights = model, weights or TrackingWeights()
        self.options = options or RecoveryOptions()
        self.wrap = wrap
        self.attempts = self.options.attempts
        self.planned = 0
        self.failed = 0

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

    def retry(self, p: int, grip: str, x: NDArray[np.float64], target: NDArray[np.float64],
              ) -> tuple[Control, float, NDArray[np.float64]] | None:
        """A TVLQR-tracked new swing from ``x`` to ``target``; None if it cannot be planned."""
        robot = rooted_at(self.model, grip)
        nq = robot.nq
        x = np.asarray(x, dtype=float)
        opt = self.options
        spec = PhaseSpec(robot, (float(target[0]), float(target[1])), opt.knots,
                         (x[:nq], x[nq:]), end_at_rest=opt.catch_speed is None, index=p)
        result = self._solve(spec)
        if result is None:
            self.failed += 1
            return None
        self.planned += 1
        ref = PhaseReference.fit(robot, result.time,
                                 lambda t: np.concatenate(sample_result(result, t)),
                                 SCHEMES[result.scheme].reference_degree, target)
        ctl: Controller = TVLQRController.from_references((ref,), self.weights)
        if self.wrap is not None:
            ctl = self.wrap(ctl, (robot,))
        inner = ctl

        def control(s: float, xm: NDArray[np.float64]) -> NDArray[np.float64]:
            return inner.control(0, s, xm)

        return control, ref.duration, ref.knots
