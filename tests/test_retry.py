"""The retry ladder: untouched when the first solve is good, recovering when it fails."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import hanging_from_two_bars

from monkeybar_pin.errors import PlanningFailed
from monkeybar_pin.ocp.planning.graph import TraverseSpec, build_graph
from monkeybar_pin.ocp.planning.horizon import max_duration, swing_count
from monkeybar_pin.ocp.planning.layout import BarLayout
from monkeybar_pin.ocp.planning.phase import PhaseResult, solve_phase
from monkeybar_pin.ocp.planning.planner import plan_traverse
from monkeybar_pin.ocp.planning.retry import solve_step
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.result.verify import verify_trajectory
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import SolverOptions, Transcription
from monkeybar_pin.robot.editing import edit_robot

WEAK_TORQUE = 6.0
"""Shoulder torque limit [N m] at which the swing-up cannot be done in its default window."""


@pytest.fixture(scope="module")
def weak_swing_up(robot) -> tuple[PhaseSpec, Trajectory]:
    """A swing-up from the dead hang with a weak shoulder, planned (sequential mode,
    a 120 s ladder budget): the phase and the plan."""
    weak = edit_robot(robot, efforts={"shoulder_joint": WEAK_TORQUE})
    spec = TraverseSpec(weak, BarLayout.equal(1.5, 2), mode="sequential", retry_budget=120.0)
    return build_graph(spec).phases[0], plan_traverse(spec)


def test_first_rung_is_the_plain_solve(robot) -> None:
    """A swing that succeeds in the hanging pose at once is solved once, exactly as
    solve_phase solves it (same torques)."""
    spec = PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5))
    said: list = []
    out = solve_step(spec, Transcription(), SolverOptions(), guess="auto", seed=3, budget=30,
                     report=said.append)
    plain = solve_phase(spec, Transcription(), SolverOptions(), guess="auto", seed=3)
    assert len(out.attempts) == 1 and out.attempts[0].pose == 0 and said == []
    assert out.result is not None
    np.testing.assert_allclose(out.result.tau, plain.tau, atol=1e-9)


@pytest.mark.slow
def test_ladder_recovers_a_swing_up_that_fails_first(weak_swing_up) -> None:
    """The plain solve of the weak swing-up fails; the planner's ladder finds a plan
    that is a success (converged and verified within the traverse's tolerance), keeps
    the torque limit and catches the bar at rest, and a fresh re-integration of the
    plan agrees with its recorded error."""
    _, traj = weak_swing_up
    attempts = traj.stats["phase_attempts"][0]
    assert not attempts[0]["success"] and any(a["success"] for a in attempts[1:])
    assert traj.stats["success"] is True and traj.verification["verified"] is True
    assert np.max(np.abs(traj.tau)) <= WEAK_TORQUE + 1e-6
    assert np.allclose(traj.v[-1], 0.0, atol=1e-8)
    errors = [r.max_state_error for r in verify_trajectory(traj)]
    assert max(errors) <= traj.verification["tolerance"]
    assert max(r.hand_error for r in verify_trajectory(traj)) < 1e-6


@pytest.mark.slow
def test_multi_swing_step_is_found(weak_swing_up) -> None:
    """Where one swing is not enough, the ladder's plan pumps: it lasts longer than the
    default window allows and the grip velocity reverses several times."""
    spec, traj = weak_swing_up
    assert traj.duration > max_duration(spec, 0.05)
    assert swing_count(traj.v[:, 0]) >= 3


def test_a_failed_refinement_counts_as_a_failed_rung(robot) -> None:
    """When finishing (refining) the first rung's result fails, that rung is recorded
    as failed with status "refinement: <the failure's status>", the ladder climbs, and
    the result kept is a later rung's, finished."""
    spec = PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5))
    calls: list[PhaseResult] = []

    def finish(res: PhaseResult) -> tuple[PhaseResult, int]:
        calls.append(res)
        if len(calls) == 1:
            raise PlanningFailed("Maximum_Iterations_Exceeded", {}, None)
        return res, 2

    out = solve_step(spec, Transcription(), SolverOptions(), guess="auto", seed=3, budget=30,
                     finish=finish)
    first = out.attempts[0]
    assert first.status == "refinement: Maximum_Iterations_Exceeded" and not first.success
    assert len(out.attempts) >= 2 and out.attempts[-1].success
    assert out.result is calls[-1] and len(calls) >= 2 and out.refinements == 2
    assert out.error is None


def test_a_failed_swing_up_pumps_first_on_windows_that_hold_a_swing(robot) -> None:
    """After a failed plain solve from the dead hang, the ladder skips the horizons
    whose duration window is shorter than one pendulum period and tries the pumping
    guess first on each other one; a swing from a catch pose keeps noise first."""
    from monkeybar_pin.ocp.planning.horizon import pendulum_period
    from monkeybar_pin.ocp.planning.retry import rungs

    tr = Transcription(dt_goal=0.05)
    hang = (np.zeros(robot.nq), np.zeros(robot.nv))
    short = PhaseSpec(robot, (1.5, 0.0), 20, hang)  # a 1.9 s window, period 2.69 s
    period = pendulum_period(robot)
    assert max_duration(short, 0.05) < period
    ladder = list(rungs(short, tr, "auto", 0))
    assert ladder[0].guess == "pump" and ladder[0].scale > 1.0
    assert all(max_duration(short, 0.05) * r.scale >= period for r in ladder)
    scales = sorted({r.scale for r in ladder})
    for scale in scales:
        assert [r.guess for r in ladder if r.scale == scale][0] == "pump"
    swing = PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5))
    plain = list(rungs(swing, tr, "auto", 0))
    assert plain[0].guess == "noise" and plain[0].scale == 1.0



def test_the_first_retry_after_a_failed_solve_is_the_same_solve_lifted(robot) -> None:
    """A plain solve that fails (IPOPT stopped after 3 iterations) is retried first with
    the same guess and seed and the dynamics lifted (implicit); a swing-up whose window
    cannot hold a pendulum period is not (its horizon is passed over), and neither is a
    transcription that is implicit already."""
    few = SolverOptions(max_iter=3)
    swing = PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5))
    said: list = []
    out = solve_step(swing, Transcription(), few, guess="auto", seed=3, budget=0.3,
                     report=said.append)
    assert not out.attempts[0].success and len(out.attempts) >= 2
    assert said == list(out.attempts)  # the failed first solve is reported before the climb
    lifted = out.attempts[1].rung
    assert (lifted.guess, lifted.seed, lifted.scale, lifted.dynamics) == ("auto", 3, 1.0,
                                                                         "implicit")
    assert "implicit dynamics" in lifted.label()
    assert all(a.rung.dynamics is None for a in out.attempts[2:])
    implicit = solve_step(swing, Transcription(dynamics="implicit"), few, guess="auto",
                          seed=3, budget=0.3)
    assert all(a.rung.dynamics is None for a in implicit.attempts)
    hang = PhaseSpec(robot, (1.5, 0.0), 20, (np.zeros(robot.nq), np.zeros(robot.nv)))
    up = solve_step(hang, Transcription(), few, guess="auto", seed=0, budget=0.3)
    assert not up.attempts[0].success
    assert all(a.rung.dynamics is None for a in up.attempts)


def test_lifted_dynamics_solve_the_same_discrete_problem(robot) -> None:
    """Explicit and implicit dynamics are two forms of one discrete problem: the same
    swing solved both ways reaches the same torques and steps (to the solver's
    tolerance), and both re-integrate within the verification tolerance."""
    spec = PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5))
    explicit = solve_phase(spec, Transcription(), SolverOptions(), guess="auto", seed=3)
    implicit = solve_phase(spec, Transcription(dynamics="implicit"), SolverOptions(),
                           guess="auto", seed=3)
    np.testing.assert_allclose(implicit.h, explicit.h, atol=1e-6)
    np.testing.assert_allclose(implicit.tau, explicit.tau, atol=1e-4 * np.abs(explicit.tau).max())
    assert implicit.effort == pytest.approx(explicit.effort, rel=1e-6)
    assert max(explicit.verification.max_state_error,
               implicit.verification.max_state_error) < 1e-3


def test_a_swing_up_that_reached_the_bar_flipped_climbs_as_a_swing(robot) -> None:
    """A swing-up whose plain solve reached the bar, in the flipped pose, got its energy
    in without pumping: its ladder starts with noise guesses on its own horizon (the
    paper's robot, seed 4 of the 1.5 m traverse: the pumping guess first gave a plan of
    356.0 instead of 225.75)."""
    from monkeybar_pin.ocp.planning.retry import rungs

    tr = Transcription(dt_goal=0.05)
    hang = PhaseSpec(robot, (1.5, 0.0), 20, (np.zeros(robot.nq), np.zeros(robot.nv)))
    ladder = list(rungs(hang, tr, "auto", 0, failed=False))
    assert ladder[0].guess == "noise" and ladder[0].scale == 1.0
    assert [r.guess for r in ladder if r.scale == 1.0][:2] == ["noise", "noise"]
    assert list(rungs(hang, tr, "auto", 0))[0].guess == "pump"
