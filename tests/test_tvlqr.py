"""TVLQR: linearisation, reference interpolant, Riccati gains, weights."""

from __future__ import annotations

import numpy as np
import pytest

from monkeybar_pin import BarLayout, TraverseSpec, plan_traverse, reroot
from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.result.trajectory import Trajectory
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.tracking.tvlqr import (
    PhaseReference,
    TrackingWeights,
    TVLQRController,
    damping_vector,
    dynamics,
    linearize,
    open_loop_controller,
)


@pytest.fixture(scope="module", params=["hermite_simpson", "lobatto5"])
def traj(robot, request) -> Trajectory:  # noqa: ANN001
    """A three-bar plan (swing-up, one swing) with each interpolating scheme."""
    return plan_traverse(TraverseSpec(robot, BarLayout.equal(1.5, 3),
                                      transcription=Transcription(scheme=request.param)))


@pytest.mark.parametrize("rooting", ["source", "rerooted"])
@pytest.mark.parametrize("with_damping", [False, True])
def test_linearization_matches_finite_differences(robot, rooting,  # noqa: ANN001
                                                  with_damping) -> None:
    """A, B from computeABADerivatives equal central differences of aba to 1e-6."""
    model = robot if rooting == "source" else reroot(robot)
    damp = damping_vector(model, {"grip": 0.3, "shoulder_joint": 0.7}) if with_damping else None
    rng = np.random.default_rng(3)
    eps = 1e-6
    for _ in range(5):
        x = np.r_[rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2)]
        u = rng.uniform(-20, 20, 1)
        A, B = linearize(model, x, u, damp)
        A_fd = np.column_stack([(dynamics(model, x + eps * e, u, damp)
                                 - dynamics(model, x - eps * e, u, damp)) / (2 * eps)
                                for e in np.eye(4)])
        B_fd = np.column_stack([(dynamics(model, x, u + eps * e, damp)
                                 - dynamics(model, x, u - eps * e, damp)) / (2 * eps)
                                for e in np.eye(1)])
        assert np.abs(A - A_fd).max() < 1e-6
        assert np.abs(B - B_fd).max() < 1e-6


def test_reference_is_the_scheme_interpolant(traj) -> None:  # noqa: ANN001
    """PhaseReference reproduces Trajectory.sample inside each phase and the knots."""
    ctl = open_loop_controller(traj)
    rng = np.random.default_rng(0)
    for p, ref in enumerate(ctl.phases):
        s = traj.phase_slice(p)
        t0 = traj.time[s.start]
        for tau in rng.uniform(0.0, ref.duration, 10):
            q, v, u, _ = traj.sample(t0 + tau)
            x_ref, u_ff = ref(tau)
            assert np.allclose(x_ref, np.r_[q, v], atol=1e-10)
            assert np.allclose(u_ff, u, atol=1e-9)
        x_end, _ = ref(ref.duration + 1.0)  # held after T
        assert np.allclose(x_end, np.r_[traj.q[s.stop - 1], traj.v[s.stop - 1]], atol=1e-10)
        assert np.allclose(ref(0.0)[0], np.r_[traj.q[s.start], traj.v[s.start]], atol=1e-12)
        assert np.allclose(ref.target, traj.bars[p + 1] - traj.bars[p])


def test_gains_satisfy_the_riccati_end_condition(traj) -> None:  # noqa: ANN001
    """K(T) = R^-1 B(T)^T Qf, with Qf including the hand term; gains finite everywhere."""
    w = TrackingWeights()
    ctl = TVLQRController.from_trajectory(traj, w)
    for p, ref in enumerate(ctl.phases):
        x, u = ref(ref.duration)
        A, B = linearize(ref.robot, x, u)
        import pinocchio as pin

        data = ref.robot.model.createData()
        fid = ref.robot.frame_id(ref.robot.free_hand_frame)
        J6 = pin.computeFrameJacobian(ref.robot.model, data, x[:2], fid, pin.LOCAL_WORLD_ALIGNED)
        J = np.vstack([ref.robot.plane.horizontal, ref.robot.plane.vertical]) @ J6[:3]
        Qf = np.diag(w.qf)
        Qf[:2, :2] += w.hand * J.T @ J
        K_T = np.linalg.solve(np.diag(w.r), B.T @ Qf)
        assert np.allclose(ctl.gain(p, ref.duration), K_T, rtol=1e-6, atol=1e-6)
        assert np.all(np.isfinite(ctl.gains[p]))
        assert ctl.gains[p].shape[1:] == (1, 4)


def test_open_loop_is_feedforward(traj) -> None:  # noqa: ANN001
    """Open loop returns u_ff whatever the state; TVLQR equals u_ff on the reference."""
    ol = open_loop_controller(traj)
    cl = TVLQRController.from_trajectory(traj)
    x_ref, u_ff = cl.phases[1](0.7)
    assert np.allclose(ol.control(1, 0.7, x_ref + 0.3), u_ff)
    assert np.allclose(cl.control(1, 0.7, x_ref), u_ff)
    x_wrapped = x_ref + np.r_[2 * np.pi, -2 * np.pi, 0.0, 0.0]  # same configuration
    assert np.allclose(cl.control(1, 0.7, x_wrapped), u_ff)
    assert not np.allclose(cl.control(1, 0.7, x_ref + 0.01), u_ff)


def test_reference_phases_use_the_rooting_of_each_grip_hand(traj) -> None:  # noqa: ANN001
    """Phase p's model grips with traj.grip_hand[p]."""
    ctl = open_loop_controller(traj)
    assert [ref.robot.grip_frame for ref in ctl.phases] == list(traj.grip_hand)
    assert isinstance(ctl.phases[0], PhaseReference)


def test_weights_are_validated() -> None:
    """Bad weights raise InvalidParameter with what is wrong."""
    with pytest.raises(InvalidParameter, match="r must be > 0"):
        TrackingWeights(r=(0.0,))
    with pytest.raises(InvalidParameter, match="equally long"):
        TrackingWeights(q=(1.0, 1.0), qf=(1.0, 1.0, 1.0, 1.0))
    with pytest.raises(InvalidParameter, match="hand weight"):
        TrackingWeights(hand=-1.0)
    with pytest.raises(InvalidParameter, match="need 4 state"):
        TrackingWeights(q=(1.0,) * 3, qf=(1.0,) * 3).matrices(4, 1)


def test_damping_names_are_checked(robot) -> None:  # noqa: ANN001
    """Unknown joints or negative damping raise InvalidParameter."""
    with pytest.raises(InvalidParameter, match="joints are"):
        damping_vector(robot, {"elbow": 1.0})
    with pytest.raises(InvalidParameter, match=">= 0"):
        damping_vector(robot, {"grip": -1.0})
    assert damping_vector(robot, {"shoulder_joint": 2.0}).tolist() == [0.0, 2.0]
