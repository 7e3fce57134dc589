"""The retry ladder: untouched when the first solve is good, recovering when it fails."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import hanging_from_two_bars

from monkeybar_pin.ocp.dircol import PhaseSpec
from monkeybar_pin.ocp.horizon import max_duration, swing_count
from monkeybar_pin.ocp.phase import refine, solve_phase
from monkeybar_pin.ocp.problem import SolverOptions, Transcription
from monkeybar_pin.ocp.retry import StepOutcome, solve_step
from monkeybar_pin.robot.editing import edit_robot

WEAK_TORQUE = 6.0
"""Shoulder torque limit [N m] at which the swing-up cannot be done in its default window."""


@pytest.fixture(scope="module")
def weak_swing_up(robot) -> tuple[PhaseSpec, StepOutcome]:
    """A swing-up from the dead hang with a weak shoulder, through the ladder."""
    weak = edit_robot(robot, efforts={"shoulder_joint": WEAK_TORQUE})
    spec = PhaseSpec(weak, (1.5, 0.0), 30, (np.zeros(2), np.zeros(2)))
    return spec, solve_step(spec, Transcription(), SolverOptions(), guess="auto", seed=0,
                            budget=120.0)


def test_first_rung_is_the_plain_solve(robot) -> None:
    """A swing that succeeds in the hanging pose at once is solved once, exactly as
    solve_phase solves it (same torques)."""
    spec = PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5))
    out = solve_step(spec, Transcription(), SolverOptions(), guess="auto", seed=3, budget=30)
    plain = solve_phase(spec, Transcription(), SolverOptions(), guess="auto", seed=3)
    assert len(out.attempts) == 1 and out.attempts[0].pose == 0
    assert out.result is not None
    np.testing.assert_allclose(out.result.tau, plain.tau, atol=1e-9)


@pytest.mark.slow
def test_ladder_recovers_a_swing_up_that_fails_first(weak_swing_up) -> None:
    """The plain solve of the weak swing-up fails; the ladder returns a solution that
    keeps the torque limit, catches the bar at rest and verifies after refinement."""
    spec, out = weak_swing_up
    assert not out.attempts[0].success
    assert out.result is not None and out.error is None
    res = out.result
    assert np.max(np.abs(res.tau)) <= WEAK_TORQUE + 1e-6
    assert np.allclose(res.v[-1], 0.0, atol=1e-8)
    assert res.verification is not None and res.verification.hand_error < 1e-6
    for _ in range(3):
        if res.verification.max_state_error < 1e-3:
            break
        res = refine(res)
    assert res.verification.max_state_error < 1e-3


@pytest.mark.slow
def test_multi_swing_step_is_found(weak_swing_up) -> None:
    """Where one swing is not enough, the ladder's plan pumps: it lasts longer than the
    default window allows and the grip velocity reverses several times."""
    spec, out = weak_swing_up
    assert out.result is not None
    assert out.result.duration > max_duration(spec, 0.05)
    assert swing_count(out.result.v[:, 0]) >= 3
