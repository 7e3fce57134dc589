"""One DIRCOL phase: convergence, accuracy by re-integration, order, robustness, errors."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import hanging_from_two_bars

from monkeybar_pin.errors import InvalidParameter, PlanningFailed, UnreachableBar
from monkeybar_pin.ocp.planning.phase import build_phase, solve_phase
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.ocp.transcription.problem import CostWeights, SolverOptions, Transcription

CASES = {"swing_up_1.5": (1.5, 30), "swing_1.1": (1.1, 20), "swing_1.5": (1.5, 20),
         "swing_1.8": (1.8, 20)}


def _spec(robot, case: str) -> PhaseSpec:
    spacing, knots = CASES[case]
    start = ((np.zeros(2), np.zeros(2)) if case.startswith("swing_up")
             else hanging_from_two_bars(robot, spacing))
    return PhaseSpec(robot, (spacing, 0.0), knots, start)


@pytest.mark.parametrize("scheme", ["hermite_simpson", "trapezoidal", "lobatto5"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_phase_converges_and_verifies(robot, case: str, scheme: str) -> None:
    """IPOPT succeeds, the hand ends on the bar at rest, torques stay within limits,
    and re-integration on numeric Pinocchio agrees with the plan (HS: < 1e-3,
    Lobatto: < 1e-5)."""
    res = solve_phase(_spec(robot, case), Transcription(scheme=scheme))
    assert res.report.success and res.report.status == "Solve_Succeeded"
    assert res.report.max_violation < 1e-6
    ver = res.verification
    assert ver is not None
    assert ver.hand_error < 1e-6
    assert ver.torque_margin > -1e-6
    assert np.allclose(res.v[-1], 0.0, atol=1e-9)
    # IPOPT relaxes bounds by 1e-8
    assert np.all(res.h >= 0.025 - 1e-6) and np.all(res.h <= 0.1 + 1e-6)
    if scheme == "hermite_simpson":
        assert ver.max_state_error < 1e-3
    elif scheme == "lobatto5":
        assert ver.max_state_error < 1e-5
    else:  # second order: visibly less accurate at the same knots
        assert ver.max_state_error < 0.2


@pytest.mark.parametrize("scheme,order", [("hermite_simpson", 5), ("trapezoidal", 3)])
def test_local_error_order(robot, scheme: str, order: int) -> None:
    """Halving the step divides the per-interval error by about 2**order
    (observed: HS 4.7-5.0, trapezoidal 2.9-3.0)."""
    steps, errors = [], []
    for knots in (11, 21, 41):
        spec = PhaseSpec(robot, (1.5, 0.0), knots, hanging_from_two_bars(robot, 1.5))
        res = solve_phase(spec, Transcription(scheme=scheme, time_mode="shared",
                                              dt_goal=1.6 / (knots - 1)))
        steps.append(res.h.mean())
        errors.append(res.verification.max_state_error)
    slopes = np.diff(np.log(errors)) / np.diff(np.log(steps))
    assert np.all(np.abs(slopes - order) < 0.6), slopes


def test_lobatto_local_error_order(robot) -> None:
    """Lobatto IIIA with five nodes is of order 8: halving the step divides the
    per-interval error by about 2**9 (observed 8.8-9.4; tight IPOPT tolerance so
    that the solver does not set the error floor)."""
    steps, errors = [], []
    for knots in (8, 11, 16):
        spec = PhaseSpec(robot, (1.5, 0.0), knots, hanging_from_two_bars(robot, 1.5))
        res = solve_phase(spec, Transcription(scheme="lobatto5", time_mode="shared",
                                              dt_goal=1.6 / (knots - 1)),
                          SolverOptions(tol=1e-10))
        steps.append(res.h.mean())
        errors.append(res.verification.max_state_error)
    slopes = np.diff(np.log(errors)) / np.diff(np.log(steps))
    assert np.all(np.abs(slopes - 9) < 1.0), slopes


def test_lobatto_shares_hermite_simpson_torques(robot) -> None:
    """Lobatto adds three interior node states per interval and nothing else: the
    knots, torque variables and steps are Hermite-Simpson's, the torque interpolant
    is the same quadratic, and the node states lie on the plan's own polynomial."""
    from monkeybar_pin.ocp.transcription.schemes import get_scheme

    spec = _spec(robot, "swing_1.5")
    hs_nlp, _ = build_phase(spec)
    lo_nlp, lo_block = build_phase(spec, Transcription(scheme="lobatto5"))
    hs_vars = {b.name: b.shape for b in hs_nlp.variables}
    lo_vars = {b.name: b.shape for b in lo_nlp.variables}
    extra = {k: v for k, v in lo_vars.items() if k not in hs_vars}
    assert {k: lo_vars[k] for k in hs_vars} == hs_vars
    assert extra == {f"phase0/z{i}": (19, 4) for i in range(3)}
    lobatto, hs = get_scheme("lobatto5"), get_scheme("hermite_simpson")
    u0, um, u1 = np.array([1.0]), np.array([-2.0]), np.array([0.5])
    for r in (0.1, 0.5, 0.8):
        assert lobatto.torque(r * 0.1, 0.1, u0, u1, um) == pytest.approx(
            hs.torque(r * 0.1, 0.1, u0, u1, um))
    res = solve_phase(spec, Transcription(scheme="lobatto5"))
    assert res.stages is not None and res.stages.shape == (19, 3, 6)
    k, h = 7, res.h[7]
    f = ([np.concatenate([res.v[k], res.a[k]])] + [st[2:] for st in res.stages[k]]
         + [np.concatenate([res.v[k + 1], res.a[k + 1]])])
    x0 = np.concatenate([res.q[k], res.v[k]])
    for c, st in zip(lobatto.interior, res.stages[k], strict=True):
        np.testing.assert_allclose(lobatto.state(c, h, x0, f), st[:4], atol=1e-8)
    np.testing.assert_allclose(lobatto.state(1.0, h, x0, f),
                               np.concatenate([res.q[k + 1], res.v[k + 1]]), atol=1e-8)


def test_lobatto_cold_start_counts_the_continuation(robot) -> None:
    """Without a warm start Lobatto is started from the Hermite-Simpson solution, and
    its report counts both solves."""
    spec = _spec(robot, "swing_up_1.5")
    hs = solve_phase(spec)
    lobatto = Transcription(scheme="lobatto5")
    from_hs = solve_phase(spec, lobatto, warm=hs)
    lo = solve_phase(spec, lobatto)
    assert lo.report.success
    assert lo.report.iterations == hs.report.iterations + from_hs.report.iterations
    np.testing.assert_allclose(lo.q, from_hs.q, atol=1e-9)
    assert lo.verification.max_state_error < 0.01 * hs.verification.max_state_error


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["quadratic", "min_time"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_twenty_noisy_guesses_converge(robot, case: str, objective: str) -> None:
    """Zeros + noise (the paper's guess), 20 seeds: every solve converges."""
    spec = _spec(robot, case)
    for seed in range(20):
        res = solve_phase(spec, Transcription(objective=objective), guess="noise", seed=seed)
        assert res.report.success and res.verification.hand_error < 1e-6


def test_minimum_time_is_not_slower_than_quadratic(robot) -> None:
    """The minimum-time objective finds a phase no longer than the quadratic one."""
    spec = _spec(robot, "swing_1.5")
    quad = solve_phase(spec)
    fast = solve_phase(spec, Transcription(objective="min_time"))
    assert fast.duration <= quad.duration + 1e-6


def test_effort_objective_and_shared_duration(robot) -> None:
    """Effort objective and one shared phase duration converge; shared steps are equal."""
    res = solve_phase(_spec(robot, "swing_1.5"), Transcription(objective="effort",
                                                               time_mode="shared"))
    assert res.report.success
    assert np.ptp(res.h) < 1e-12
    assert res.effort > 0


def test_implicit_dynamics_form(robot) -> None:
    """M(q) a + b(q, v) = S tau as constraints gives the same plan as explicit ABA."""
    spec = _spec(robot, "swing_1.5")
    explicit = solve_phase(spec)
    implicit = solve_phase(spec, Transcription(dynamics="implicit"))
    assert implicit.report.success
    np.testing.assert_allclose(implicit.q, explicit.q, atol=1e-5)


def test_higher_bar(robot) -> None:
    """A target bar 0.3 m above the gripped bar is reached (the hand constraint is p(q))."""
    res = solve_phase(PhaseSpec(robot, (1.5, 0.3), 20, hanging_from_two_bars(robot, 1.5)))
    assert res.report.success and res.verification.hand_error < 1e-6


def test_bar_clearance(robot) -> None:
    """With a bar in the way, the moving hand stays at least the clearance from it."""
    from monkeybar_pin.ocp.transcription.dircol import hand_in_plane

    obstacle = (0.75, -1.2)
    spec = PhaseSpec(robot, (1.5, 0.0), 20, hanging_from_two_bars(robot, 1.5),
                     other_bars=(obstacle,))
    res = solve_phase(spec, Transcription(clearance=0.3))
    for q in res.q:
        hand = np.array(hand_in_plane(robot, q)).ravel()
        assert np.linalg.norm(hand - obstacle) >= 0.3 - 1e-6


def test_warm_start_converges_quickly(robot) -> None:
    """Starting from a solution converges in few iterations to the same plan."""
    spec = _spec(robot, "swing_1.5")
    cold = solve_phase(spec)
    warm = solve_phase(spec, warm=cold)
    assert warm.report.iterations <= cold.report.iterations
    np.testing.assert_allclose(warm.q, cold.q, atol=1e-6)


def test_failure_raises_with_last_iterate(robot) -> None:
    """A solve that does not converge raises PlanningFailed with status and iterate."""
    nlp, _ = build_phase(_spec(robot, "swing_1.5"))
    with pytest.raises(PlanningFailed, match="Maximum_Iterations_Exceeded") as info:
        solve_phase(_spec(robot, "swing_1.5"), solver=SolverOptions(max_iter=1))
    assert info.value.best_iterate.shape == (nlp.n_variables,)
    assert info.value.stats["iter_count"] == 1


def test_unreachable_bar_is_rejected_before_solving(robot) -> None:
    """A bar farther than the sum of the arm lengths raises UnreachableBar."""
    with pytest.raises(UnreachableBar, match="2.1000 m from the gripping hand.*2.0000 m") as e:
        PhaseSpec(robot, (2.1, 0.0), 20, index=3)
    assert (e.value.index, e.value.reach) == (3, pytest.approx(2.0))


def test_bar_inside_inner_reach_is_too_close() -> None:
    """Arms of 1.0 and 0.5 m keep the hands at least 0.5 m apart: a bar 0.3 m away is
    reported as too close (with the inner reach), not as too far."""
    from monkeybar_pin.robot.editing import edit_robot
    from monkeybar_pin.robot.model import nominal_robot

    robot = edit_robot(nominal_robot(), arm_lengths={"arm1": 1.0, "arm2": 0.5})
    with pytest.raises(UnreachableBar) as e:
        PhaseSpec(robot, (0.3, 0.0), 20, index=1)
    assert e.value.inner == pytest.approx(0.5)
    assert "0.3000 m from the gripping hand" in str(e.value)
    assert "the bar is too close" in str(e.value) and "closer" not in str(e.value).split(
        "too close")[0]


@pytest.mark.parametrize("knots", [2, 0, 20.5, True])
def test_bad_knot_counts(robot, knots) -> None:
    """Fewer than 3 knots or a non-integer count is refused."""
    with pytest.raises(InvalidParameter, match="knots must be an integer"):
        PhaseSpec(robot, (1.5, 0.0), knots)


@pytest.mark.parametrize("dt", [0.0, -0.05, float("nan")])
def test_bad_dt_goal(dt: float) -> None:
    """A non-positive or non-finite dt_goal is refused."""
    with pytest.raises(InvalidParameter, match="dt_goal must be a positive time step"):
        Transcription(dt_goal=dt)


def test_negative_weights_and_bad_names() -> None:
    """Negative weights and unknown option names are refused with the valid choices."""
    with pytest.raises(InvalidParameter, match="CostWeights.tau must be a finite number >= 0"):
        CostWeights(tau=-1.0)
    with pytest.raises(InvalidParameter, match="scheme must be one of"):
        Transcription(scheme="euler")


def test_saturated_torque_stays_within_its_limit() -> None:
    """With an 8 N m shoulder the swing-up saturates the torque, yet IPOPT's bound
    relaxation no longer pushes it past the limit: the verified margin is >= 0."""
    from monkeybar_pin.robot.editing import edit_robot
    from monkeybar_pin.robot.model import nominal_robot

    robot = edit_robot(nominal_robot(), efforts={"shoulder_joint": 8.0})
    res = solve_phase(PhaseSpec(robot, (1.5, 0.0), 30, (np.zeros(2), np.zeros(2))))
    assert np.abs(res.tau).max() > 8.0 - 1e-6  # saturated
    assert res.verification.torque_margin >= 0.0
