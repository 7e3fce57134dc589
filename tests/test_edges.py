"""Catch edges (reset maps) against numeric Pinocchio, for two-link and N-link robots."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from urdf_builders import serial_chain

from monkeybar_pin.errors import InvalidParameter
from monkeybar_pin.ocp.transcription.edges import CatchEdge, ImpactCatch, RestCatch
from monkeybar_pin.robot.dynamics import free_root_model
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import Robot, load_robot, nominal_robot
from monkeybar_pin.robot.rerooting import RootSwap, reroot

NOMINAL = nominal_robot()
ASYMMETRIC = edit_robot(NOMINAL, masses={"arm1": 1.0, "arm2": 2.0}, arm_lengths={"arm2": 0.8})
ROBOTS = pytest.mark.parametrize("robot", [NOMINAL, ASYMMETRIC], ids=["nominal", "asymmetric"])
N_STATES = 20
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _states(seed: int, n: int = N_STATES):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-np.pi, np.pi, 2), rng.uniform(-4.0, 4.0, 2)


def _kinetic(model: pin.Model, q: np.ndarray, v: np.ndarray) -> float:
    return float(0.5 * v @ pin.crba(model, model.createData(), q) @ v)


def _velocity(model: pin.Model, q: np.ndarray, v: np.ndarray, frame: str) -> np.ndarray:
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    return pin.getFrameVelocity(model, data, model.getFrameId(frame), LWA).linear.copy()


def _world(robot: Robot, q: np.ndarray, bar: np.ndarray, frame: str) -> np.ndarray:
    return robot.plane.to_plane(robot.frame_positions(q)[frame]) + bar


def _potential(robot: Robot, q: np.ndarray, bar: np.ndarray) -> float:
    """Potential energy [J] with the robot's grip at plane point ``bar`` [m]."""
    data = robot.data()
    pe = pin.computePotentialEnergy(robot.model, data, q)
    mass = pin.computeTotalMass(robot.model)
    return float(pe + mass * 9.81 * bar[1])


@pytest.mark.parametrize("cls", [RestCatch, ImpactCatch])
def test_casadi_function_signature(cls: type[CatchEdge]) -> None:
    """casadi_function is one named SX Function edge_<kind>(q, v) -> (q_next, v_next)."""
    edge = cls.from_robot(NOMINAL)
    f = edge.casadi_function()
    assert f is edge.casadi_function()
    assert f.name() == f"edge_{cls.kind}"
    assert f.name_in() == ["q", "v"] and f.name_out() == ["q_next", "v_next"]
    assert f.is_a("SXFunction")
    assert edge.target is reroot(NOMINAL)


@ROBOTS
def test_rest_catch_maps_q_and_zeroes_v(robot: Robot) -> None:
    """RestCatch: q_next = E q + e0 and v_next = 0; it requires rest at the catch."""
    edge = RestCatch.from_robot(robot)
    assert edge.rest_required and not ImpactCatch.rest_required
    for q, v in _states(10, 5):
        out = edge.apply(np.concatenate([q, v]))
        np.testing.assert_allclose(out[:2], edge.swap.apply(q, v)[0], atol=1e-12)
        np.testing.assert_array_equal(out[2:], 0.0)
        np.testing.assert_allclose(edge.position_map(q), out[:2], atol=1e-12)


@ROBOTS
def test_rest_catch_energy_and_positions_continuous(robot: Robot) -> None:
    """RestCatch at rest: same world hand positions and same potential energy across the edge."""
    edge = RestCatch.from_robot(robot)
    bar = np.array([1.0, 3.0])
    for q, _ in _states(11):
        q_next = edge.position_map(q)
        bar_next = bar + edge.world_offset(q)
        for frame in ("hand1", "hand2", "shoulder"):
            np.testing.assert_allclose(_world(edge.target, q_next, bar_next, frame),
                                       _world(robot, q, bar, frame), atol=1e-9)
        assert _potential(edge.target, q_next, bar_next) == pytest.approx(
            _potential(robot, q, bar), abs=1e-9)


@ROBOTS
def test_impact_stops_the_catching_hand(robot: Robot) -> None:
    """After the impact the new grip hand has zero velocity (numeric free model)."""
    edge, model = ImpactCatch.from_robot(robot), free_root_model(robot)
    for q, v in _states(12):
        _, v_plus = edge.impulse_function()(q, v)
        qf, vf = np.r_[0.0, 0.0, q], np.asarray(v_plus).ravel()
        np.testing.assert_allclose(_velocity(model, qf, vf, robot.free_hand_frame), 0.0,
                                   atol=1e-10)


@ROBOTS
def test_impact_never_adds_energy(robot: Robot) -> None:
    """Kinetic energy after the impact <= before (+1e-12); target model gives the same after."""
    edge, model = ImpactCatch.from_robot(robot), free_root_model(robot)
    target = edge.target
    for q, v in _states(13):
        qf = np.r_[0.0, 0.0, q]
        before = _kinetic(model, qf, np.r_[0.0, 0.0, v])
        after = _kinetic(model, qf, np.asarray(edge.impulse_function()(q, v)[1]).ravel())
        assert after <= before + 1e-12
        x_next = edge.apply(np.concatenate([q, v]))
        assert _kinetic(target.model, x_next[:2], x_next[2:]) == pytest.approx(after, abs=1e-9)


@ROBOTS
def test_impact_state_is_the_same_motion_in_the_target(robot: Robot) -> None:
    """Hand and shoulder positions and velocities agree: free model at v+, target at x_next."""
    edge, model = ImpactCatch.from_robot(robot), free_root_model(robot)
    bar = np.array([-0.5, 1.0])
    for q, v in _states(14):
        qf, vf = np.r_[0.0, 0.0, q], np.asarray(edge.impulse_function()(q, v)[1]).ravel()
        x_next = edge.apply(np.concatenate([q, v]))
        for frame in ("hand1", "hand2", "shoulder"):
            np.testing.assert_allclose(
                _world(edge.target, x_next[:2], bar + edge.world_offset(q), frame),
                _world(robot, q, bar, frame), atol=1e-9)
            np.testing.assert_allclose(_velocity(edge.target.model, x_next[:2], x_next[2:], frame),
                                       _velocity(model, qf, vf, frame), atol=1e-9)


@ROBOTS
def test_impact_matches_numeric_kkt(robot: Robot) -> None:
    """v+ and impulse equal a numeric KKT solve from pin.crba and pin.computeFrameJacobian."""
    edge, model = ImpactCatch.from_robot(robot), free_root_model(robot)
    rows = np.vstack([robot.plane.horizontal, robot.plane.vertical])
    fid = model.getFrameId(robot.free_hand_frame)
    for q, v in _states(15):
        qf, vm = np.r_[0.0, 0.0, q], np.r_[0.0, 0.0, v]
        M = pin.crba(model, model.createData(), qf)
        J = rows @ pin.computeFrameJacobian(model, model.createData(), qf, fid, LWA)[:3]
        kkt = np.block([[M, J.T], [J, np.zeros((2, 2))]])
        sol = np.linalg.solve(kkt, np.r_[M @ vm, 0.0, 0.0])
        impulse, v_plus = (np.asarray(o).ravel() for o in edge.impulse_function()(q, v))
        np.testing.assert_allclose(v_plus, sol[:4], atol=1e-10)
        np.testing.assert_allclose(impulse, -sol[4:], atol=1e-10)
        np.testing.assert_allclose(edge.impulse(q, v), impulse, atol=1e-12)


def test_impact_matches_pinocchio_impulse_dynamics() -> None:
    """v+ and impulse agree with pinocchio.impulseDynamics (3D contact, proximal solver)."""
    robot = ASYMMETRIC
    edge, model = ImpactCatch.from_robot(robot), free_root_model(robot)
    data = model.createData()
    frame = model.frames[model.getFrameId(robot.free_hand_frame)]
    contact = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, frame.parentJoint,
                                       frame.placement, LWA)
    cdata = contact.createData()
    pin.initConstraintDynamics(model, data, [contact], [cdata])
    prox = pin.ProximalSettings(1e-14, 1e-10, 100)
    for q, v in _states(16, 5):
        v_pin = pin.impulseDynamics(model, data, np.r_[0.0, 0.0, q], np.r_[0.0, 0.0, v],
                                    [contact], [cdata], 0.0, prox)
        impulse, v_plus = (np.asarray(o).ravel() for o in edge.impulse_function()(q, v))
        np.testing.assert_allclose(v_plus, v_pin, atol=1e-6)
        plane_impulse = [data.impulse_c @ robot.plane.horizontal,
                         data.impulse_c @ robot.plane.vertical]
        np.testing.assert_allclose(impulse, plane_impulse, atol=1e-6)


def test_free_root_matches_fixed_model_at_the_bar() -> None:
    """The free model at [0, 0, q] places frames as the fixed model does (root angle = theta1)."""
    model = free_root_model(ASYMMETRIC)
    data = model.createData()
    for q, _ in _states(17, 5):
        pin.framesForwardKinematics(model, data, np.r_[0.0, 0.0, q])
        fixed = ASYMMETRIC.frame_positions(q)
        for name in ("hand1", "hand2", "shoulder"):
            np.testing.assert_allclose(data.oMf[model.getFrameId(name)].translation,
                                       fixed[name] - ASYMMETRIC.plane.origin, atol=1e-12)


def test_symbolic_maps_equal_numeric() -> None:
    """position_map, velocity_map and impulse on SX evaluate to their numeric values."""
    edge = ImpactCatch.from_robot(ASYMMETRIC, max_impulse=5.0)
    q, v = ca.SX.sym("q", 2), ca.SX.sym("v", 2)
    f = ca.Function("f", [q, v], [edge.position_map(q), edge.velocity_map(q, v),
                                  edge.impulse_margin(q, v)])
    for qa, va in _states(18, 5):
        q_next, v_next, margin = (np.asarray(o).ravel() for o in f(qa, va))
        np.testing.assert_allclose(np.r_[q_next, v_next], edge.apply(np.r_[qa, va]), atol=1e-12)
        np.testing.assert_allclose(margin, edge.impulse_margin(qa, va), atol=1e-10)
        lam = edge.impulse(qa, va)
        assert edge.impulse_margin(qa, va) == pytest.approx(25.0 - lam @ lam)


def test_invalid_edges_raise() -> None:
    """Bad max_impulse, missing max_impulse, and a swap of another robot are refused."""
    with pytest.raises(InvalidParameter, match="max_impulse must be > 0"):
        ImpactCatch.from_robot(NOMINAL, max_impulse=0.0)
    with pytest.raises(InvalidParameter, match="no max_impulse"):
        ImpactCatch.from_robot(NOMINAL).impulse_margin(np.zeros(2), np.zeros(2))
    with pytest.raises(InvalidParameter, match="swap does not map"):
        RestCatch(NOMINAL, reroot(NOMINAL), RootSwap.of(ASYMMETRIC))


CHAINS = {n: load_robot(serial_chain(n, 0.5)) for n in (3, 4)}
N_LINK = pytest.mark.parametrize("robot", list(CHAINS.values()), ids=["3-link", "4-link"])


def _chain_states(robot: Robot, seed: int, n: int = 8):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-np.pi, np.pi, robot.nq), rng.uniform(-4.0, 4.0, robot.nv)


def _shared_frames(edge: CatchEdge) -> list[str]:
    """The hands and the point masses at the joints: physical points, which a re-rooting
    keeps (it re-expresses the arms' own frames at their new parent joints)."""
    points = [n for n in edge.source.frame_names if n.startswith("hand") or n.endswith("_mass")]
    assert set(points) <= set(edge.target.frame_names)
    return points


@N_LINK
def test_n_link_rest_catch_keeps_every_link_in_place(robot: Robot) -> None:
    """RestCatch of a 3- and a 4-link chain: the target, gripping the next bar with the old
    free hand, puts both hands and every joint's mass where the source had them, its old
    grip hand now the free hand; v_next = 0 and the potential energy is continuous."""
    edge = RestCatch.from_robot(robot)
    assert edge.target.grip_frame == robot.free_hand_frame
    assert edge.target.free_hand_frame.startswith(robot.grip_frame)
    assert edge.target.nq == robot.nq and len(_shared_frames(edge)) == robot.nq + 1
    bar = np.array([0.7, 2.0])
    for q, v in _chain_states(robot, 21):
        out = edge.apply(np.concatenate([q, v]))
        np.testing.assert_array_equal(out[robot.nq:], 0.0)
        bar_next = bar + edge.world_offset(q)
        np.testing.assert_allclose(_world(robot, q, bar, robot.free_hand_frame), bar_next,
                                   atol=1e-12)
        for frame in _shared_frames(edge):
            np.testing.assert_allclose(_world(edge.target, out[:robot.nq], bar_next, frame),
                                       _world(robot, q, bar, frame), atol=1e-9)
        assert _potential(edge.target, out[:robot.nq], bar_next) == pytest.approx(
            _potential(robot, q, bar), abs=1e-9)


def _momentum_about(model: pin.Model, q: np.ndarray, v: np.ndarray, point: np.ndarray,
                    normal: np.ndarray) -> float:
    """Angular momentum [kg m^2/s] about ``point`` (world, free model frame) along ``normal``."""
    data = model.createData()
    pin.computeCentroidalMomentum(model, data, q, v)
    com = pin.centerOfMass(model, data, q)
    h = data.hg
    return float(normal @ (h.angular + np.cross(com - point, h.linear)))


@N_LINK
def test_n_link_impact_obeys_the_impulse_equations(robot: Robot) -> None:
    """ImpactCatch of a 3- and a 4-link chain (free planar root): the new grip hand stops,
    M (v+ - v-) = J^T impulse with J the hand's plane Jacobian, the angular momentum about
    the new grip point is conserved (the bar's impulse acts there), and kinetic energy
    never grows."""
    edge, model = ImpactCatch.from_robot(robot), free_root_model(robot)
    rows = np.vstack([robot.plane.horizontal, robot.plane.vertical])
    fid = model.getFrameId(robot.free_hand_frame)
    for q, v in _chain_states(robot, 22):
        qf, v_minus = np.r_[0.0, 0.0, q], np.r_[0.0, 0.0, v]
        impulse, v_plus = (np.asarray(o).ravel() for o in edge.impulse_function()(q, v))
        np.testing.assert_allclose(_velocity(model, qf, v_plus, robot.free_hand_frame), 0.0,
                                   atol=1e-10)
        M = pin.crba(model, model.createData(), qf)
        J = rows @ pin.computeFrameJacobian(model, model.createData(), qf, fid, LWA)[:3]
        np.testing.assert_allclose(M @ (v_plus - v_minus), J.T @ impulse, atol=1e-9)
        data = model.createData()
        pin.framesForwardKinematics(model, data, qf)
        grip = data.oMf[fid].translation
        assert _momentum_about(model, qf, v_plus, grip, robot.plane.normal) == pytest.approx(
            _momentum_about(model, qf, v_minus, grip, robot.plane.normal), abs=1e-9)
        assert _kinetic(model, qf, v_plus) <= _kinetic(model, qf, v_minus) + 1e-12


@N_LINK
def test_n_link_impact_state_is_the_same_motion_in_the_target(robot: Robot) -> None:
    """After the impact the target's state (gripping with the old free hand) places both
    hands and every joint's mass, and moves them at the free model's post-impact velocity;
    its grip hand is still."""
    edge, model = ImpactCatch.from_robot(robot), free_root_model(robot)
    bar = np.array([-0.5, 1.0])
    for q, v in _chain_states(robot, 23, 5):
        qf = np.r_[0.0, 0.0, q]
        vf = np.asarray(edge.impulse_function()(q, v)[1]).ravel()
        x_next = edge.apply(np.concatenate([q, v]))
        q_next, v_next = x_next[:robot.nq], x_next[robot.nq:]
        for frame in _shared_frames(edge):
            np.testing.assert_allclose(
                _world(edge.target, q_next, bar + edge.world_offset(q), frame),
                _world(robot, q, bar, frame), atol=1e-9)
            np.testing.assert_allclose(_velocity(edge.target.model, q_next, v_next, frame),
                                       _velocity(model, qf, vf, frame), atol=1e-9)
        np.testing.assert_allclose(
            _velocity(edge.target.model, q_next, v_next, edge.target.grip_frame), 0.0,
            atol=1e-10)
