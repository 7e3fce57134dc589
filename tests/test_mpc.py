"""MPC: re-planning the current swing follows the plan; late solves fall back to TVLQR."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, plan_traverse
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.robot.model import load_robot
from monkeybar_pin.tracking.estimation import Filtered, FilterOptions
from monkeybar_pin.tracking.mpc import MPCController, MPCOptions
from monkeybar_pin.tracking.perturb import PerturbationSpec
from monkeybar_pin.tracking.simulate import SimOptions, simulate
from monkeybar_pin.tracking.tvlqr import TVLQRController

SAMPLED = SimOptions(control_dt=0.005, rtol=1e-7, atol=1e-7)


@pytest.fixture(scope="module")
def traj(robot) -> Trajectory:  # noqa: ANN001
    """The nominal 3-bar plan (swing-up and one swing)."""
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3)))


@pytest.fixture(scope="module")
def tvlqr(traj) -> TVLQRController:  # noqa: ANN001
    """TVLQR of the plan."""
    return TVLQRController.from_trajectory(traj)


def test_mpc_follows_the_plan_on_the_exact_model(traj, tvlqr) -> None:  # noqa: ANN001
    """Re-planning over each whole swing at 50 Hz catches every bar within 1 mm; on the
    exact model no re-plan fails and most converge well before the iteration cap
    (median at most half of it)."""
    mpc = MPCController(tvlqr, MPCOptions(window=None, budget=None, codegen=False))
    res = simulate(traj, mpc, options=SAMPLED)
    assert res.success
    assert max(ph.hand_error for ph in res.phases) < 1e-3
    assert len(mpc.stats.solve_times) > 100 and mpc.stats.failures == 0
    assert np.median(mpc.stats.iterations) <= mpc.opt.max_iter / 2


@pytest.fixture(scope="module")
def swing(robot) -> Trajectory:  # noqa: ANN001
    """One bar-to-bar swing of the nominal robot, from hanging on two bars."""
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3), start="two_bars"))


@pytest.mark.slow
def test_default_mpc_compiled_within_its_budget(swing) -> None:  # noqa: ANN001
    """MPC as shipped (re-plan NLP compiled to C, 20 ms wall-time budget, the approach
    window and the catch-speed bound) catches the bar within 1 mm on the exact model of
    a swing. Re-plans were adopted, each within the budget, and every re-plan over the
    budget was discarded. The first run compiles the swing's re-plan NLP (about 25 s;
    cached on disk after); a swing-up's is another, larger one."""
    traj, tvlqr = swing, TVLQRController.from_trajectory(swing)
    mpc = MPCController(tvlqr)
    assert mpc.opt == MPCOptions() and mpc.opt.codegen and mpc.opt.budget == 0.02
    solves: list[tuple[float, bool]] = []  # (wall time, adopted) of every solve
    replan = mpc.replan

    def recorded(p: int, s: float, x: np.ndarray) -> bool:
        before = len(mpc.stats.solve_times)
        ok = replan(p, s, x)
        if len(mpc.stats.solve_times) > before:
            solves.append((mpc.stats.solve_times[-1], ok))
        return ok

    mpc.replan = recorded  # type: ignore[method-assign]
    res = simulate(traj, mpc, options=SAMPLED)
    assert res.success
    assert max(ph.hand_error for ph in res.phases) < 1e-3
    assert any(ok for _, ok in solves)
    assert all(wall <= 0.02 for wall, ok in solves if ok)
    assert not any(ok for wall, ok in solves if wall > 0.02)
    assert mpc.stats.late + mpc.stats.failures == sum(not ok for _, ok in solves)


def test_first_replan_from_the_plan_is_the_plan(traj, tvlqr) -> None:  # noqa: ANN001
    """From the planned start state the re-plan reproduces the plan's remainder."""
    mpc = MPCController(tvlqr, MPCOptions(window=None, budget=None, codegen=False))
    ref = tvlqr.phases[1]
    assert mpc.replan(1, 0.3, ref(0.3)[0])
    assert mpc.plan is not None
    for t in np.linspace(0.0, mpc.plan.duration, 7):
        k = min(int(np.searchsorted(mpc.plan.time, t)), len(mpc.plan.time) - 1)
        q = mpc.plan.q[k]
        assert np.max(np.abs(q - ref(0.3 + mpc.plan.time[k])[0][:2])) < 2e-3


def test_late_solves_fall_back_to_tvlqr(traj, tvlqr) -> None:  # noqa: ANN001
    """With a budget no solve meets, every re-plan is discarded and MPC equals TVLQR."""
    mpc = MPCController(tvlqr, MPCOptions(budget=1e-9, codegen=False))
    res = simulate(traj, mpc, options=SAMPLED)
    ref = simulate(traj, tvlqr, options=SAMPLED)
    assert mpc.stats.late == len(mpc.stats.solve_times) > 0
    assert [ph.hand_error for ph in res.phases] == pytest.approx(
        [ph.hand_error for ph in ref.phases], abs=1e-12)


def test_options_are_validated(traj) -> None:  # noqa: ANN001
    """Bad MPC settings and an open-loop base controller are refused."""
    with pytest.raises(InvalidParameter):
        MPCOptions(period=0.0)
    with pytest.raises(InvalidParameter):
        MPCOptions(knots=2)
    with pytest.raises(InvalidParameter):
        MPCOptions(catch="glue")
    with pytest.raises(InvalidParameter):
        MPCOptions(catch_speed=-1.0)
    with pytest.raises(InvalidParameter):
        MPCOptions(trigger=-1.0)
    with pytest.raises(InvalidParameter, match="closed-loop"):
        MPCController(TVLQRController.from_trajectory(traj, open_loop=True))


def _hand_speed(robot, q: np.ndarray, v: np.ndarray) -> float:  # noqa: ANN001
    """Speed of the free hand [m/s] at ``(q, v)``."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, v)
    fid = robot.model.getFrameId(robot.free_hand_frame)
    return float(np.linalg.norm(pin.getFrameVelocity(
        robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear))


@pytest.mark.parametrize("speed", [None, 0.2])
def test_replan_arrives_at_the_bar_within_the_catch_speed(tvlqr, speed) -> None:  # noqa: ANN001
    """From a perturbed state the re-plan ends with the hand on the bar, at rest
    (``catch_speed=None``) or no faster than the bound."""
    mpc = MPCController(tvlqr, MPCOptions(window=None, budget=None, codegen=False,
                                          catch_speed=speed, max_iter=100))
    ref = tvlqr.phases[1]
    x = ref(0.5)[0] + np.r_[0.03, -0.03, 0.1, 0.0]
    assert mpc.replan(1, 0.5, x)
    plan = mpc.plan
    assert plan is not None and np.allclose(np.r_[plan.q[0], plan.v[0]], x)
    data = ref.robot.model.createData()
    pin.framesForwardKinematics(ref.robot.model, data, plan.q[-1])
    fid = ref.robot.model.getFrameId(ref.robot.free_hand_frame)
    hand = data.oMf[fid].translation
    assert np.hypot(hand[0] - ref.target[0], hand[2] - ref.target[1]) < 1e-5
    v_end = _hand_speed(ref.robot, plan.q[-1], plan.v[-1])
    if speed is None:
        assert np.max(np.abs(plan.v[-1])) < 1e-6
    else:
        assert v_end <= speed + 1e-6


def test_a_failed_replan_keeps_the_last_one(tvlqr) -> None:  # noqa: ANN001
    """A re-plan that fails (or runs late) leaves the last adopted re-plan in force."""
    mpc = MPCController(tvlqr, MPCOptions(window=None, budget=None, codegen=False))
    ref = tvlqr.phases[1]
    assert mpc.replan(1, 0.3, ref(0.3)[0])
    adopted = mpc.plan
    mpc._solve = lambda nlp: None  # type: ignore[method-assign]  # noqa: ARG005
    assert not mpc.replan(1, 0.32, ref(0.32)[0])
    assert mpc.plan is adopted and mpc.stats.failures == 1


def _filtered(tvlqr, trigger):  # noqa: ANN001, ANN202
    """MPC behind the EKF (angles and rates, 5 ms samples)."""
    mpc = MPCController(tvlqr, MPCOptions(budget=None, codegen=False, trigger=trigger))
    robots = tuple(ph.robot for ph in tvlqr.phases)
    return mpc, Filtered(mpc, robots, FilterOptions(period=0.005))


def test_no_replan_within_the_estimates_uncertainty(traj, tvlqr) -> None:  # noqa: ANN001
    """On the exact model the estimate stays within its uncertainty of the plan: MPC
    skips every re-plan and its torques are those of TVLQR on the same estimate."""
    mpc, ctl = _filtered(tvlqr, MPCOptions().trigger)
    res = simulate(traj, ctl, options=SAMPLED)
    robots = tuple(ph.robot for ph in tvlqr.phases)
    ref = simulate(traj, Filtered(tvlqr, robots, FilterOptions(period=0.005)),
                   options=SAMPLED)
    assert res.success and mpc.stats.skipped > 20 and not mpc.stats.solve_times
    assert [ph.hand_error for ph in res.phases] == pytest.approx(
        [ph.hand_error for ph in ref.phases], abs=1e-12)


def test_a_model_error_triggers_replans(traj, tvlqr) -> None:  # noqa: ANN001
    """With 30 % heavier, stiffer links the estimate leaves the plan: MPC re-plans, and
    re-plans less often than with the gate open."""
    model = load_robot(traj.urdf)
    pert = PerturbationSpec(mass_error=0.3, inertia_error=0.3).sample(
        model, np.random.default_rng(3))
    counts = {}
    gate = MPCOptions().trigger
    for trigger in (gate, None):
        mpc, ctl = _filtered(tvlqr, trigger)
        res = simulate(traj, ctl, pert.plant(model), options=SAMPLED)
        assert res.success
        counts[trigger] = len(mpc.stats.solve_times)
    assert 0 < counts[gate] < counts[None]
