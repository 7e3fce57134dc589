"""Recovery: a missed catch is re-planned from the state at the miss and the traverse goes on."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, plan_traverse
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.dircol import PhaseSpec
from monkeybar_pin.robot.dynamics import dynamics_of
from monkeybar_pin.robot.model import load_robot
from monkeybar_pin.robot.rerooting import rooted_at
from monkeybar_pin.tracking.estimation import Filtered, FilterOptions
from monkeybar_pin.tracking.perturb import PerturbationSpec
from monkeybar_pin.tracking.recovery import Recovery, RecoveryOptions
from monkeybar_pin.tracking.simulate import SimOptions, simulate
from monkeybar_pin.tracking.tvlqr import TVLQRController


class WeakSwing:
    """TVLQR, except that phase ``weak`` gets 80 % of the feedforward and no feedback."""

    def __init__(self, tvlqr: TVLQRController, weak: int) -> None:
        self.tvlqr, self.weak = tvlqr, weak
        self.n_phases = tvlqr.n_phases

    def start_state(self, p: int = 0) -> np.ndarray:
        return self.tvlqr.start_state(p)

    def control(self, p: int, s: float, x: np.ndarray) -> np.ndarray:
        if p == self.weak:
            return 0.8 * self.tvlqr.phases[p](s)[1]
        return self.tvlqr.control(p, s, x)


@pytest.fixture(scope="module")
def traj(robot) -> Trajectory:  # noqa: ANN001
    """The nominal 3-bar plan."""
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3)))


@pytest.mark.parametrize("sampled", [False, True])
def test_forced_miss_is_recovered(traj, sampled) -> None:  # noqa: ANN001
    """A swing driven to miss is re-planned from the miss and caught; the traverse completes."""
    tvlqr = TVLQRController.from_trajectory(traj)
    weak = WeakSwing(tvlqr, 1)
    options = SimOptions(control_dt=0.005 if sampled else 0.0, rtol=1e-7, atol=1e-7)
    plain = simulate(traj, weak, options=options)
    assert not plain.success and not plain.phases[1].caught
    wrap = (lambda c, robots: Filtered(c, robots, FilterOptions(period=0.005))) if sampled \
        else None
    rec = Recovery(load_robot(traj.urdf), wrap=wrap)
    res = simulate(traj, weak, options=options, recovery=rec)
    assert res.success and res.recovered == 1
    assert len(res.missed) == 1 and not res.missed[0].caught and res.missed[0].phase == 1
    assert res.phases[1].hand_error < options.capture_radius
    assert rec.planned == 1 and rec.failed == 0
    assert res.to_dict()["recovered"] == 1


def test_catch_with_velocity_bounds_the_hand_speed(traj) -> None:  # noqa: ANN001
    """With a speed bound the recovery swing may arrive moving, its hand within the bound."""
    weak = WeakSwing(TVLQRController.from_trajectory(traj), 1)
    model = load_robot(traj.urdf)
    rec = Recovery(model, options=RecoveryOptions(catch_speed=0.3))
    res = simulate(traj, weak, recovery=rec)
    assert res.success and res.recovered == 1
    miss = res.missed[0].x[-1]
    robot = rooted_at(model, traj.grip_hand[1])
    spec = PhaseSpec(robot, tuple(traj.bars[2] - traj.bars[1]), 30, (miss[:2], miss[2:]),
                     end_at_rest=False)
    result = rec._solve(spec)
    assert result is not None
    pdot = dynamics_of(robot).frame(robot.free_hand_frame).pdot(result.q[-1], result.v[-1])
    assert float(np.linalg.norm(np.array(pdot))) <= 0.3 + 1e-6


def test_a_missed_recovery_is_re_aimed(traj) -> None:  # noqa: ANN001
    """With 30 % mass and inertia error the first recovery swing misses too.

    The second swing, aimed past the bar by the first one's closest-approach offset,
    catches; aimed at the bar again (``aim_gain=0``) it misses as the first did.
    """
    model = load_robot(traj.urdf)
    spec = PerturbationSpec(mass_error=0.3, inertia_error=0.3, length_error=0.012,
                            initial_error_deg=0.0)
    plant = spec.sample(model, np.random.default_rng([0, 7])).plant(model)
    tvlqr = TVLQRController.from_trajectory(traj)
    options = SimOptions(control_dt=0.005, rtol=1e-7, atol=1e-7)
    runs = {gain: simulate(traj, tvlqr, plant, options=options, recovery=Recovery(
        model, options=RecoveryOptions(attempts=2, aim_gain=gain))) for gain in (0.0, 1.0)}
    plain, aimed = runs[0.0], runs[1.0]
    assert [m.phase for m in plain.missed] == [m.phase for m in aimed.missed] == [1, 1]
    assert not plain.success and not plain.phases[-1].caught
    assert plain.phases[-1].miss_distance > options.capture_radius
    assert aimed.success and aimed.recovered == 1
    assert aimed.phases[1].hand_error < options.capture_radius


def test_no_attempts_means_no_recovery(traj) -> None:  # noqa: ANN001
    """With zero attempts the run stops at the miss as without recovery."""
    weak = WeakSwing(TVLQRController.from_trajectory(traj), 1)
    rec = Recovery(load_robot(traj.urdf), options=RecoveryOptions(attempts=0))
    res = simulate(traj, weak, recovery=rec)
    assert not res.success and res.recovered == 0 and rec.planned == 0


def test_options_are_validated() -> None:
    """Negative attempts, too few knots, a negative catch speed or aim gain are refused."""
    with pytest.raises(InvalidParameter):
        RecoveryOptions(attempts=-1)
    with pytest.raises(InvalidParameter):
        RecoveryOptions(knots=2)
    with pytest.raises(InvalidParameter):
        RecoveryOptions(catch_speed=-1.0)
    with pytest.raises(InvalidParameter):
        RecoveryOptions(aim_gain=-0.5)
