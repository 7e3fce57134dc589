"""Hybrid simulator: energy, catches and misses, resets, saturation, noise."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, plan_traverse, reroot
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.tracking.noise import Noise
from monkeybar_pin.tracking.perturb import exact_model_runs
from monkeybar_pin.tracking.simulate import (
    Plant,
    SimOptions,
    energy,
    simulate,
    simulate_phase,
)
from monkeybar_pin.tracking.tvlqr import TVLQRController, damping_vector, open_loop_controller


@pytest.fixture(scope="module")
def traj(robot) -> Trajectory:  # noqa: ANN001
    """The nominal 6-bar plan (1.5 m spacing)."""
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 6)))


@pytest.fixture(scope="module")
def runs(traj) -> dict:  # noqa: ANN001
    """TVLQR and open loop on the exact planning model."""
    return {"tvlqr": simulate(traj, TVLQRController.from_trajectory(traj)),
            "open_loop": simulate(traj, open_loop_controller(traj))}


def _zero(s: float, x: np.ndarray) -> np.ndarray:
    return np.zeros(1)


@pytest.mark.parametrize("rooting", ["source", "rerooted"])
def test_energy_is_conserved_without_torque(robot, rooting) -> None:  # noqa: ANN001
    """tau = 0, no catch: total energy constant to 1e-6 (relative) over 2 s."""
    model = robot if rooting == "source" else reroot(robot)
    x0 = np.array([1.2, -0.8, 0.5, 2.0])
    out = simulate_phase(model, x0, _zero, 2.0, None,
                         options=SimOptions(rtol=1e-11, atol=1e-11))
    assert out.reason == "no_target" and out.time[-1] == pytest.approx(2.0)
    e = np.array([energy(model, x) for x in out.x])
    assert np.abs(e - e[0]).max() / abs(e[0]) < 1e-6
    assert np.abs(out.x[-1] - x0).max() > 0.1  # it did move


def test_damping_dissipates(robot) -> None:  # noqa: ANN001
    """With joint damping and tau = 0 the energy never increases."""
    x0 = np.array([1.2, -0.8, 0.5, 2.0])
    out = simulate_phase(robot, x0, _zero, 2.0, None,
                         damping=damping_vector(robot, {"grip": 0.2, "shoulder_joint": 0.2}))
    e = np.array([energy(robot, x) for x in out.x])
    assert np.all(np.diff(e) < 1e-9) and e[-1] < e[0] - 0.1


def test_tvlqr_exact_model_catches_every_bar_within_1mm(runs) -> None:  # noqa: ANN001
    """Nominal 6-bar plan, TVLQR, exact model: 5 catches, hand error < 1 mm at each."""
    run = runs["tvlqr"]
    assert run.success and len(run.phases) == 5
    for ph in run.phases:
        assert ph.caught and ph.hand_error < 1e-3
        assert abs(ph.end_time - ph.scheduled_time) < 0.05  # caught on schedule


def test_open_loop_exact_model_also_catches(runs) -> None:  # noqa: ANN001
    """The plan is feasible: feedforward alone catches every bar (2 cm radius)."""
    run = runs["open_loop"]
    assert run.success
    assert max(ph.hand_error for ph in run.phases) < 0.02


def test_accurate_plan_is_followed_open_loop(robot) -> None:  # noqa: ANN001
    """A Lobatto plan (re-integration error ~1e-7) replayed open loop on its own model
    reaches every bar within 0.01 mm: the feedforward alone carries it."""
    plan = plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 6),
                                      transcription=Transcription(scheme="lobatto5")))
    run = exact_model_runs(plan)["open_loop"]
    assert run.success
    assert max(ph.hand_error for ph in run.phases) < 1e-5


def test_catch_resets_to_rest_with_the_hand_on_the_bar(traj, runs) -> None:  # noqa: ANN001
    """After a catch the next phase starts at rest, its grip hand at the caught bar."""
    run = runs["tvlqr"]
    plant = Plant.of(traj)
    for p in range(1, len(run.phases)):
        prev, ph = run.phases[p - 1], run.phases[p]
        assert np.all(ph.x[0, 2:] == 0.0)
        assert ph.time[0] == 0.0
        assert run.start_times[p] == pytest.approx(run.start_times[p - 1] + prev.end_time)
        old = plant.rooted(traj.grip_hand[p - 1])
        new = plant.rooted(traj.grip_hand[p])
        pos_old = old.frame_positions(prev.x[-1, :2])
        pos_new = new.frame_positions(ph.x[0, :2])
        shift = (traj.bars[p] - traj.bars[p - 1])
        # the old grip hand moves by at most the snap (hand error) when re-anchored
        a = old.plane.to_plane(pos_old[old.grip_frame])
        b = new.plane.to_plane(pos_new[old.grip_frame]) + shift
        assert np.linalg.norm(a - b) <= prev.hand_error + 1e-9


def test_miss_reports_overrun_and_distance(traj) -> None:  # noqa: ANN001
    """A bar 5 cm beyond the planned catch point is missed; the miss distance is ~5 cm."""
    ctl = open_loop_controller(traj)
    ref = ctl.phases[1]
    target = ref.target + np.array([0.05, 0.0])
    out = simulate_phase(ctl.phases[1].robot, ref(0.0)[0], lambda s, x: ctl.control(1, s, x),
                         ref.duration, target, index=1, breaks=ref.knots)
    assert not out.caught and out.reason in ("overrun", "passed_bar")
    assert np.isnan(out.hand_error)
    assert 0.03 < out.miss_distance < 0.06
    assert out.end_time <= ref.duration + SimOptions().overrun + 1e-9


def test_torque_saturates_at_the_urdf_limit(robot) -> None:  # noqa: ANN001
    """A controller asking 1000 N m gets the 25 N m limit."""
    out = simulate_phase(robot, np.zeros(4), lambda s, x: np.array([1e3]), 0.2, None)
    assert np.allclose(out.u, robot.torque_limits[0])
    assert out.peak_torque == pytest.approx(25.0)


def test_noise_is_seeded(traj) -> None:  # noqa: ANN001
    """Same noise seed, same run; another seed, another run."""
    ctl = TVLQRController.from_trajectory(traj)
    ref = ctl.phases[1]

    def run(seed: int) -> np.ndarray:
        return simulate_phase(ref.robot, ref(0.0)[0], lambda s, x: ctl.control(1, s, x), 0.3,
                              ref.target, noise=Noise(torque=0.5, angle=1e-3, velocity=1e-2,
                                                      seed=seed)).x[-1]

    assert np.array_equal(run(1), run(1))
    assert not np.allclose(run(1), run(2))


def test_errors_are_explicit(traj, robot) -> None:  # noqa: ANN001
    """Bad options, unknown hands and mismatched controllers raise InvalidParameter."""
    with pytest.raises(InvalidParameter, match="capture_radius"):
        SimOptions(capture_radius=0.0)
    with pytest.raises(InvalidParameter, match="noise"):
        Noise(torque=-1.0)
    with pytest.raises(InvalidParameter, match="no hand"):
        Plant(robot).rooted("foot")
    short = plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3)))
    with pytest.raises(InvalidParameter, match="phases"):
        simulate(traj, open_loop_controller(short))


def test_impact_plan_is_tracked_with_the_impact_reset(robot) -> None:  # noqa: ANN001
    """An impact-catch plan: the reset is the inelastic impact (velocity kept), all caught."""
    plan = plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3), catch="impact"))
    run = simulate(plan, TVLQRController.from_trajectory(plan))
    assert run.success and max(ph.hand_error for ph in run.phases) < 1e-3
    s = plan.phase_slice(1)
    assert np.abs(run.phases[1].x[0, 2:]).max() > 0.1  # moving after the impact
    assert np.allclose(run.phases[1].x[0, 2:], plan.v[s.start], atol=0.05)
    with pytest.raises(InvalidParameter, match="catch must be"):
        simulate(plan, open_loop_controller(plan), catch="bounce")
