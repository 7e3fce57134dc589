"""RicMonk, a real three-link brachiator: its URDF loads as shipped and its plans obey our model.

``robots/ricmonk.urdf`` is the DFKI RIC Underactuated Lab's file, verbatim
(BSD-3-Clause, ``robots/LICENSE.ricmonk``, ``robots/PROVENANCE.ricmonk.txt``);
``tests/data/ricmonk/`` holds their published direct-collocation maneuvers (every
10th row of the 1 kHz files) with their hyperparameters and the same license.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from monkeybar_pin import (
    BarLayout,
    TraverseSpec,
    edit_robot,
    load_robot,
    plan_traverse,
    ricmonk_robot,
)
from monkeybar_pin.errors import ModelStructureError, PlanningFailed
from monkeybar_pin.ocp.planning.graph import build_graph
from monkeybar_pin.ocp.transcription.edges import ImpactCatch
from monkeybar_pin.ocp.transcription.problem import CostWeights, Transcription
from monkeybar_pin.robot.dynamics import free_root_model, free_root_visuals
from monkeybar_pin.robot.model import Robot, robots_dir
from monkeybar_pin.robot.rerooting import RootSwap, reroot

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # repo root: ``scripts``
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))  # its imports
from scripts.ricmonk_study import published, residual  # noqa: E402  (the study's reader)

SHIPPED = Path("/work/shared/thirdparty/ricmonk/finalRicMonkCurrent.urdf")
MANEUVERS = ("ZB", "ZF", "BF", "FB")
TAIL_MASS = 2.63096785521702  # [kg], from the URDF


@pytest.fixture(scope="module")
def ricmonk() -> Robot:
    return ricmonk_robot()


def test_the_repository_copy_is_the_file_as_shipped() -> None:
    """``robots/ricmonk.urdf`` is byte for byte the lab's file (no derived copy)."""
    if not SHIPPED.is_file():
        pytest.skip("the shared third-party folder is not mounted")
    assert (robots_dir() / "ricmonk.urdf").read_bytes() == SHIPPED.read_bytes()


def test_loads_as_shipped_with_options_only(ricmonk) -> None:
    """The export (undeclared world root, a 5.9 kg ladder frame welded to it, a hook
    joint with effort 16, transmissions) is a brachiator once the hook is named: two
    actuated joints at 6 N m, motion in the world y-z plane, 0.315 m arms with the tail
    on the shoulder axis, hook_1 gripping and hook_2 free."""
    assert ricmonk.grip_joint == "virtul_joint_hook_1"
    assert ricmonk.actuated_joints == ("Joint1", "Joint3")
    np.testing.assert_allclose(ricmonk.torque_limits, [6.0, 6.0])
    np.testing.assert_allclose(ricmonk.plane.normal, [1.0, 0.0, 0.0])
    assert (ricmonk.grip_frame, ricmonk.free_hand_frame, ricmonk.shoulder_frame) == (
        "hook_1", "hook_2", "tail")
    np.testing.assert_allclose(list(ricmonk.link_lengths.values()),
                               [np.hypot(0.31401, 0.02), 0.0, np.hypot(0.31401, 0.02)], atol=1e-4)
    # The ladder frame is welded to the world; Pinocchio counts the moving links only.
    assert pin.computeTotalMass(ricmonk.model) == pytest.approx(
        0.31253 + TAIL_MASS + 0.140647941711974 + 0.171894025592926)
    np.testing.assert_allclose(ricmonk.model.upperPositionLimit, [2.0943951, 0.9, 2.8797933])


def test_without_the_grip_option_the_message_names_it() -> None:
    """As shipped every joint has effort 16; the refusal says how to name the hook."""
    with pytest.raises(ModelStructureError, match="no passive grip joint.*grip_joint="):
        load_robot(robots_dir() / "ricmonk.urdf")


def test_root_swap_with_the_tail_on_the_shoulder_axis(ricmonk) -> None:
    """The rerooted RicMonk grips with hook_2; the swap keeps every chain point where it
    is although the tail segment has zero length in the plane."""
    other = reroot(ricmonk)
    assert (other.grip_frame, other.actuated_joints) == ("hook_2", ("Joint3", "Joint1"))
    swap = RootSwap.of(ricmonk)
    q = np.array([0.4, -0.3, 1.1])
    a = ricmonk.frame_positions(q)
    b = other.frame_positions(swap.apply(q, np.zeros(3))[0])
    offset = a["hook_2"] - b["hook_2"]
    for name in ("hook_2", "tail", "link2"):
        np.testing.assert_allclose(ricmonk.plane.to_plane(b[name] + offset),
                                   ricmonk.plane.to_plane(a[name]), atol=1e-9)


@pytest.mark.parametrize("maneuver", MANEUVERS)
def test_published_maneuvers_satisfy_our_dynamics(ricmonk, maneuver: str) -> None:
    """At the rows of each published maneuver (samples of the Drake plan, between its
    knots), M a + b - S tau of the URDF has a median below 3e-3 N m and stays below
    0.1 N m (1 N m for ZF, whose accelerations reach 540 rad/s^2)."""
    res = residual(ricmonk, published(maneuver))
    assert np.median(res) < 3e-3
    assert res.max() < (1.0 if maneuver == "ZF" else 0.1)


def test_the_residual_resolves_a_five_percent_mass_error(ricmonk) -> None:
    """A 5 % heavier tail raises the back-to-front maneuver's median residual 10-fold."""
    rows = published("BF")
    heavier = edit_robot(ricmonk, masses={"tail": 1.05 * TAIL_MASS})
    assert np.median(residual(heavier, rows)) > 10 * np.median(
        residual(ricmonk, rows))


def joint_limit_excess(spec: TraverseSpec, q: np.ndarray, phase: np.ndarray) -> float:
    """Largest excess [rad] of a plan's joint angles ``q`` over the URDF's position limits.

    The knots of phase ``p`` (``phase == p``) are checked against the limits of the
    model that phase is planned in (the robot or its re-rooted twin); joints without
    a range (lower = upper) are skipped. Negative when every angle is strictly inside.
    """
    robots = build_graph(spec).robots
    worst = -np.inf
    for p in np.unique(phase):
        model = robots[int(p)].model
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        ranged = lo < hi
        qp = q[phase == p][:, ranged]
        worst = max(worst, float(np.max(np.maximum(lo[ranged] - qp, qp - hi[ranged]))))
    return worst


def test_joint_limit_excess_sees_a_violation(ricmonk) -> None:
    """The limit check resolves a violation: one knot 0.1 rad past the middle joint's
    upper limit reads as 0.1 rad over; in the re-rooted phase that joint's limit is
    another's, and the same angles are within it."""
    spec = TraverseSpec(ricmonk, BarLayout.equal(0.34, 4), start="two_bars")
    hi = ricmonk.model.upperPositionLimit
    q = np.zeros((5, 3))
    q[2, 1] = hi[1] + 0.1
    assert joint_limit_excess(spec, q, np.zeros(5, int)) == pytest.approx(0.1)
    assert joint_limit_excess(spec, q, np.ones(5, int)) < 0


@pytest.mark.slow
def test_ricmonk_swing_along_its_ladder_verifies(ricmonk) -> None:
    """From hanging on two bars 0.34 m apart, one swing to the next bar within 6 N m,
    12 rad/s and RicMonk's joint limits (Lobatto, torque weight 100, 40 knots refined
    as needed): the catch on the bar and the re-integrated error below 1e-3."""
    tr = Transcription(scheme="lobatto5", dt_goal=0.02, max_speed=12.0, joint_limits=True,
                       weights=CostWeights(tau=100.0))
    spec = TraverseSpec(ricmonk, BarLayout.equal(0.34, 3), start="two_bars", mode="sequential",
                        swing_knots=40, transcription=tr)
    traj = plan_traverse(spec)
    assert traj.stats["success"] and traj.verification["max_state_error"] <= 1e-3
    assert traj.verification["max_hand_error"] < 1e-6
    assert np.abs(traj.tau).max() <= 6.0 + 1e-6 and np.abs(traj.v).max() <= 12.0 + 1e-6
    assert joint_limit_excess(spec, traj.q, traj.phase) <= 1e-6
    assert traj.roles == {"grip_hand": "hook_1", "free_hand": "hook_2", "shoulder": "tail"}


def test_free_root_model_matches_the_hanging_robot(ricmonk) -> None:
    """The free planar root (viewer, impact maps) puts every frame where the welded
    model does, for RicMonk (its hook frame turned a quarter turn by the grip origin)
    and its re-rooted twin: the root is re-expressed world-aligned."""
    rng = np.random.default_rng(3)
    for robot in (ricmonk, reroot(ricmonk)):
        model = free_root_model(robot)
        data = model.createData()
        for _ in range(3):
            q, xz = rng.uniform(-1.0, 1.0, robot.nq), rng.uniform(-1.0, 1.0, 2)
            pin.framesForwardKinematics(model, data, np.r_[xz, q])
            fixed = robot.frame_positions(q)
            shift = xz[0] * robot.plane.horizontal + xz[1] * robot.plane.vertical
            for frame in model.frames:
                if frame.type == pin.FrameType.BODY:
                    np.testing.assert_allclose(
                        data.oMf[model.getFrameId(frame.name)].translation + robot.plane.origin,
                        fixed[frame.name] + shift, atol=1e-12)


def test_missing_meshes_fall_back_to_simple_shapes(ricmonk) -> None:
    """The shipped URDF names meshes that did not come with it: the viewer's geometry is
    one sphere per visual, with a warning that names the missing file."""
    with pytest.warns(UserWarning, match="meshes/hook_1.obj could not be found"):
        geometry = free_root_visuals(ricmonk, free_root_model(ricmonk))
    assert geometry.ngeoms == 4


def test_impact_catch_stops_the_hand_and_loses_energy(ricmonk) -> None:
    """An impact catch of RicMonk (either rooting) leaves the catching hook at rest and
    never adds kinetic energy; the next rooting carries the same kinetic energy."""
    rng = np.random.default_rng(5)
    for robot in (ricmonk, reroot(ricmonk)):
        edge, model = ImpactCatch.from_robot(robot), free_root_model(robot)
        data = model.createData()
        fid = model.getFrameId(robot.free_hand_frame)
        for _ in range(5):
            q, v = rng.uniform(-1.5, 1.5, 3), rng.uniform(-4.0, 4.0, 3)
            qf, v_plus = np.r_[0.0, 0.0, q], np.asarray(edge.impulse_function()(q, v)[1]).ravel()
            pin.forwardKinematics(model, data, qf, v_plus)
            hand = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
            np.testing.assert_allclose(hand, 0.0, atol=1e-10)
            before = 0.5 * np.r_[0, 0, v] @ pin.crba(model, data, qf) @ np.r_[0, 0, v]
            after = 0.5 * v_plus @ pin.crba(model, data, qf) @ v_plus
            assert after <= before + 1e-12
            x = edge.apply(np.r_[q, v])
            target = edge.target
            kin = 0.5 * x[3:] @ pin.crba(target.model, target.data(), x[:3]) @ x[3:]
            assert kin == pytest.approx(after, abs=1e-9)


def test_ricmonk_swing_from_physical_data_only_is_verified_or_refused(ricmonk) -> None:
    """One swing along RicMonk's ladder (two bars held, the next 0.34 m on) with its
    physical data only: 6 N m, 12 rad/s and its joint limits, the step, scheme and
    weights from its own scales (Lobatto: its light arm's fastest motion is under
    four 20 ms steps). Verified or refused: either the catch is on the bar, the
    re-integrated error within the tolerance, torques, speeds and joint limits held;
    or the plan is refused because it does not verify, with the unverified plan
    attached. Never a success above the tolerance. (The 5-bar traverse from dead
    hang is ``scripts/benchmark_ricmonk.py``'s.)"""
    tr = Transcription(joint_limits=True, max_speed=12.0)
    spec = TraverseSpec(ricmonk, BarLayout.equal(0.34, 3), start="two_bars", transcription=tr)
    assert spec.transcription.scheme == "lobatto5" and spec.transcription.dt_goal == 0.02
    try:
        traj = plan_traverse(spec)
    except PlanningFailed as err:
        assert err.reason == "verification" and err.trajectory is not None
        ver = err.trajectory.verification
        assert not err.trajectory.stats["success"] and not ver["verified"]
        assert ver["max_state_error"] > ver["tolerance"] == spec.max_state_error
        return
    assert traj.n_phases == 1
    assert traj.stats["success"] and traj.verification["max_state_error"] <= 1e-3
    assert traj.verification["max_hand_error"] < 1e-6
    assert np.abs(traj.tau).max() <= 6.0 + 1e-6 and np.abs(traj.v).max() <= 12.0 + 1e-6
    assert joint_limit_excess(spec, traj.q, traj.phase) <= 1e-6
    # ...at the scheme's interior nodes too, not only at the knots
    nq = ricmonk.nq
    inner = traj.stages[:-1]
    assert inner.shape[1] == 3 and np.isfinite(inner).all()
    assert joint_limit_excess(spec, inner[:, :, :nq].reshape(-1, nq),
                              np.zeros(3 * len(inner), int)) <= 1e-6
    assert np.abs(inner[:, :, nq:2 * nq]).max() <= 12.0 + 1e-6
