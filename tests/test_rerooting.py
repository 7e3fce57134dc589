"""Re-rooting at the other hand and the root-swap coordinate map."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from monkeybar_pin.errors import ModelStructureError
from monkeybar_pin.robot.editing import _load, edit_robot
from monkeybar_pin.robot.model import Robot, nominal_robot
from monkeybar_pin.robot.rerooting import RootSwap, reroot

NOMINAL = nominal_robot()
ASYMMETRIC = edit_robot(NOMINAL, masses={"arm1": 1.0, "arm2": 2.0}, arm_lengths={"arm2": 0.8})
N_STATES = 20


def _configs(seed: int, n: int = N_STATES) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (n, 2))


def _wrapped(x: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * x))


def _world_points(robot: Robot, q: np.ndarray, bar: np.ndarray) -> dict[str, np.ndarray]:
    """Plane positions [m] of the hands, the shoulder and every link COM, bar at ``bar``."""
    data = robot.data()
    pin.framesForwardKinematics(robot.model, data, q)
    links = {lk.name: lk for lk in _load(robot.urdf).robot.links}
    out = {}
    for name in ("hand1", "hand2", "shoulder", "arm1", "arm2"):
        pose = data.oMf[robot.frame_id(name)]
        com = links[name].inertial.origin[:3, 3]
        out[f"com_{name}"] = robot.plane.to_plane(pose.act(com)) + bar
        if name != "arm1" and name != "arm2":
            out[name] = robot.plane.to_plane(pose.translation) + bar
    return out


def test_nominal_swap_is_the_textbook_map() -> None:
    """Nominal robot: theta1' = theta1 + theta2 + pi, theta2' = -theta2 (mod 2 pi)."""
    swap = RootSwap.of(NOMINAL)
    np.testing.assert_array_equal(swap.E, [[1.0, 1.0], [0.0, -1.0]])
    np.testing.assert_allclose(_wrapped(swap.e0 - [np.pi, 0.0]), 0.0, atol=1e-12)


def test_asymmetric_swap_matches_nominal_map() -> None:
    """The map depends only on the chain topology: same E, e0 for unequal arms."""
    swap = RootSwap.of(ASYMMETRIC)
    np.testing.assert_array_equal(swap.E, [[1.0, 1.0], [0.0, -1.0]])
    np.testing.assert_allclose(_wrapped(swap.e0 - [np.pi, 0.0]), 0.0, atol=1e-12)


def test_rerooted_robot_roles_and_conventions() -> None:
    """Grip/free hands swap, names, torque limits and plane are kept, dead hang is q = 0."""
    b = reroot(ASYMMETRIC)
    assert (b.grip_frame, b.free_hand_frame) == ("hand2", "hand1")
    assert b.grip_joint == "grip" and b.actuated_joints == ("shoulder_joint",)
    assert b.shoulder_frame == "shoulder"
    np.testing.assert_array_equal(b.torque_limits, ASYMMETRIC.torque_limits)
    np.testing.assert_allclose(b.plane.normal, ASYMMETRIC.plane.normal, atol=1e-12)
    np.testing.assert_allclose(b.plane.horizontal, ASYMMETRIC.plane.horizontal, atol=1e-12)
    pos = {k: b.plane.to_plane(p) for k, p in b.frame_positions().items()}
    np.testing.assert_allclose(pos["hand2"], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(pos["shoulder"], [0.0, -0.8], atol=1e-12)
    np.testing.assert_allclose(pos["hand1"], [0.0, -1.8], atol=1e-12)
    assert b.reach == pytest.approx(ASYMMETRIC.reach)
    for joint in range(2):  # a positive angle swings the hanging hand toward +horizontal
        q = np.zeros(2)
        q[joint] = 1e-3
        assert b.plane.to_plane(b.frame_positions(q)["hand1"])[0] > 0.0


def test_reroot_is_cached_by_urdf() -> None:
    """Rerooting the same URDF twice returns the same Robot object."""
    assert reroot(NOMINAL) is reroot(nominal_robot())


def test_symmetric_reroot_has_equal_dynamics() -> None:
    """Nominal robot: M(q) and b(q, v) of reroot(robot) equal those of robot."""
    a, b = NOMINAL, reroot(NOMINAL)
    rng = np.random.default_rng(1)
    for q in _configs(1):
        v = rng.uniform(-5.0, 5.0, 2)
        np.testing.assert_allclose(pin.crba(b.model, b.data(), q), pin.crba(a.model, a.data(), q),
                                   atol=1e-12)
        np.testing.assert_allclose(pin.nonLinearEffects(b.model, b.data(), q, v),
                                   pin.nonLinearEffects(a.model, a.data(), q, v), atol=1e-10)


def test_double_reroot_gives_the_original_dynamics() -> None:
    """reroot(reroot(A)) has A's M, b at the composed-swap image of q, itself q mod 2 pi."""
    a = ASYMMETRIC
    b = reroot(a)
    c = reroot(b)
    ab, bc = RootSwap.between(a, b), RootSwap.between(b, c)
    assert (c.grip_frame, c.free_hand_frame) == (a.grip_frame, a.free_hand_frame)
    rng = np.random.default_rng(2)
    for q in _configs(2):
        v = rng.uniform(-5.0, 5.0, 2)
        qc, vc = bc.apply(*ab.apply(q, v))
        np.testing.assert_allclose(_wrapped(qc - q), 0.0, atol=1e-12)
        np.testing.assert_allclose(vc, v, atol=1e-12)
        np.testing.assert_allclose(pin.crba(c.model, c.data(), qc), pin.crba(a.model, a.data(), q),
                                   atol=1e-12)
        np.testing.assert_allclose(pin.nonLinearEffects(c.model, c.data(), qc, vc),
                                   pin.nonLinearEffects(a.model, a.data(), q, v), atol=1e-10)


@pytest.mark.parametrize("robot", [NOMINAL, ASYMMETRIC], ids=["nominal", "asymmetric"])
def test_world_positions_agree_across_swap(robot: Robot) -> None:
    """Hands, shoulder and every link COM keep their world position (1e-9 m) at a swap."""
    b = reroot(robot)
    swap = RootSwap.between(robot, b)
    bar = np.array([0.3, 2.0])
    for q in _configs(3):
        before = _world_points(robot, q, bar)
        after = _world_points(b, swap.apply(q, np.zeros(2))[0], bar + swap.world_offset(q))
        for key, p in before.items():
            np.testing.assert_allclose(after[key], p, atol=1e-9, err_msg=key)


def test_total_mass_and_inertial_content_kept() -> None:
    """The rerooted robot carries the same link masses."""
    b = reroot(ASYMMETRIC)
    for name, mass in ASYMMETRIC.masses.items():
        assert b.masses[name] == pytest.approx(mass)


def test_apply_works_on_casadi_and_numpy_alike() -> None:
    """RootSwap.apply and world_offset on SX equal their numeric values."""
    swap = RootSwap.of(ASYMMETRIC)
    q, v = ca.SX.sym("q", 2), ca.SX.sym("v", 2)
    qn, vn = swap.apply(q, v)
    f = ca.Function("swap", [q, v], [qn, vn, swap.world_offset(q)])
    rng = np.random.default_rng(4)
    for qa in _configs(4, 5):
        va = rng.uniform(-3.0, 3.0, 2)
        q_b, v_b, off = (np.asarray(o).ravel() for o in f(qa, va))
        q_ref, v_ref = swap.apply(qa, va)
        np.testing.assert_allclose(q_b, q_ref, atol=1e-12)
        np.testing.assert_allclose(v_b, v_ref, atol=1e-12)
        np.testing.assert_allclose(off, swap.world_offset(qa), atol=1e-12)


def test_inverse_swap_undoes_the_swap() -> None:
    """swap.inverse() maps B's coordinates back to A's (mod 2 pi)."""
    swap = RootSwap.of(ASYMMETRIC)
    for q in _configs(5, 5):
        back, _ = swap.inverse().apply(*swap.apply(q, np.zeros(2)))
        np.testing.assert_allclose(_wrapped(back - q), 0.0, atol=1e-12)


def test_swap_between_unrelated_robots_raises() -> None:
    """A robot is not its own rerooting when its arms differ: between() refuses."""
    with pytest.raises(ModelStructureError, match="rooted at its free hand"):
        RootSwap.between(ASYMMETRIC, ASYMMETRIC)


def test_rooted_at_picks_the_gripping_rooting() -> None:
    """rooted_at returns the robot for its own grip hand, the twin for the other,
    and names both hands for an unknown one."""
    from monkeybar_pin.errors import InvalidParameter
    from monkeybar_pin.robot.model import nominal_robot
    from monkeybar_pin.robot.rerooting import reroot, rooted_at

    robot = nominal_robot()
    assert rooted_at(robot, "hand1") is robot
    assert rooted_at(robot, "hand2") is reroot(robot)
    with pytest.raises(InvalidParameter, match="no hand 'elbow'.*'hand1' and 'hand2'"):
        rooted_at(robot, "elbow")
