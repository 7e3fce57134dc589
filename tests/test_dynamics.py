"""Symbolic dynamics from the bridge against numeric Pinocchio and a closed form."""

from __future__ import annotations

from pathlib import Path

import acrobot_oracle as oracle
import numpy as np
import pinocchio as pin
import pytest

from monkeybar_pin.errors import FrameNotFound
from monkeybar_pin.robot.dynamics import (
    SymbolicDynamics,
    dynamics_of,
    free_root_model,
    symbolic_dynamics,
)
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import Robot, acromonk_robot, load_robot, nominal_robot

N_STATES = 100
TOL = 1e-10
EXAMPLE_ROBOTS = Path(pin.__file__).parents[4] / "share" / "example-robot-data" / "robots"
DOUBLE_PENDULUM = EXAMPLE_ROBOTS / "double_pendulum_description/urdf/double_pendulum_simple.urdf"


def _variants() -> dict[str, Robot]:
    nominal = nominal_robot()
    return {
        "nominal": nominal,
        "mass_3_to_1": edit_robot(nominal, masses={"shoulder": 3.0}),
        "mass_1_to_2": edit_robot(nominal, masses={"hand1": 2.0, "hand2": 2.0}),
        "arms_1.0_0.8": edit_robot(nominal, arm_lengths={"arm2": 0.8}),
        "acromonk": acromonk_robot(),  # a real robot: CAD inertias, offsets along the axis
        "double_pendulum": load_robot(DOUBLE_PENDULUM, grip_joint="joint1",
                                      actuated=("joint2",), torque_limits=(5.0,),
                                      free_hand_frame="link3"),
    }


VARIANTS = _variants()


def _states(model: pin.Model, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        yield (rng.uniform(-np.pi, np.pi, model.nq), rng.uniform(-5, 5, model.nv),
               rng.uniform(-10, 10, model.nv))


def _compare(sym: SymbolicDynamics, model: pin.Model, seed: int) -> None:
    data = model.createData()
    frames = [f for f in sym.frames]
    assert frames, "no frame functions were generated"
    for q, v, tau in _states(model, seed):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(np.array(sym.M(q)), M, atol=TOL, rtol=0)
        np.testing.assert_allclose(np.array(sym.b(q, v)).ravel(),
                                   pin.nonLinearEffects(model, data, q, v), atol=TOL, rtol=0)
        np.testing.assert_allclose(np.array(sym.g(q)).ravel(),
                                   pin.computeGeneralizedGravity(model, data, q), atol=TOL, rtol=0)
        np.testing.assert_allclose(np.array(sym.ddq(q, v, tau)).ravel(),
                                   pin.aba(model, data, q, v, tau), atol=1e-9, rtol=1e-10)
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        for name in frames:
            fid = model.getFrameId(name, pin.FrameType.BODY)
            f = sym.frame(name)
            np.testing.assert_allclose(np.array(f.p(q)).ravel(),
                                       data.oMf[fid].translation, atol=TOL, rtol=0)
            vel = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
            np.testing.assert_allclose(np.array(f.pdot(q, v)).ravel(), vel, atol=TOL, rtol=0)
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
            np.testing.assert_allclose(np.array(f.J(q)), J, atol=TOL, rtol=0)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_fixed_root_matches_numeric_pinocchio(name: str) -> None:
    """M, b, g, ddq, p, pdot, J of the welded robot equal numeric Pinocchio to 1e-10."""
    robot = VARIANTS[name]
    sym = dynamics_of(robot)
    assert (sym.nq, sym.nv) == (robot.model.nq, robot.model.nv)
    assert {robot.grip_frame, robot.free_hand_frame} <= set(sym.frames)
    _compare(sym, robot.model, seed=1)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_free_root_matches_numeric_pinocchio(name: str) -> None:
    """The free planar-root variant equals numeric Pinocchio with the same root joint."""
    robot = VARIANTS[name]
    sym = dynamics_of(robot, free_root=True)
    model = free_root_model(robot)
    assert sym.free_root and sym.nq == robot.model.nq + 2
    _compare(sym, model, seed=2)


def test_free_root_coordinates_extend_fixed_ones() -> None:
    """With the root at the bar, q_free = [0, 0, q] places every frame where q does."""
    robot = nominal_robot()
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 2)
        for name in (robot.grip_frame, robot.free_hand_frame, robot.shoulder_frame):
            p_fixed = np.array(dynamics_of(robot).frame(name).p(q)).ravel()
            free = dynamics_of(robot, free_root=True)
            p_free = np.array(free.frame(name).p(np.r_[0.0, 0.0, q])).ravel()
            np.testing.assert_allclose(p_free, p_fixed, atol=1e-12)


def test_nominal_matches_textbook_acrobot() -> None:
    """For the nominal robot, symbolic M and b equal the textbook acrobot to 1e-10."""
    sym = dynamics_of(nominal_robot())
    params = oracle.AcrobotParams()
    rng = np.random.default_rng(4)
    for _ in range(N_STATES):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2)
        np.testing.assert_allclose(np.array(sym.M(q)), oracle.mass_matrix(q, params),
                                   atol=TOL, rtol=0)
        np.testing.assert_allclose(np.array(sym.b(q, v)).ravel(),
                                   oracle.nonlinear_effects(q, v, params), atol=TOL, rtol=0)


def _energy(robot: Robot, q: np.ndarray, v: np.ndarray) -> float:
    data = robot.data()
    return (pin.computeKineticEnergy(robot.model, data, q, v)
            + pin.computePotentialEnergy(robot.model, data, q))


def test_passive_motion_conserves_energy() -> None:
    """A 2 s passive simulation (tau = 0, RK4, h = 1 ms) keeps energy to 1e-6 relative."""
    robot = nominal_robot()
    ddq = dynamics_of(robot).ddq
    tau = np.zeros(robot.nv)

    def f(x: np.ndarray) -> np.ndarray:
        q, v = x[:2], x[2:]
        return np.r_[v, np.array(ddq(q, v, tau)).ravel()]

    x = np.array([2.5, 0.3, 0.0, 1.0])
    e0 = _energy(robot, x[:2], x[2:])
    h = 1e-3
    worst = 0.0
    for _ in range(2000):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        worst = max(worst, abs(_energy(robot, x[:2], x[2:]) - e0))
    assert abs(e0) > 1.0
    assert worst / abs(e0) < 1e-6


def test_unknown_frame_is_reported_with_alternatives() -> None:
    """Asking for a frame that does not exist names the ones that do."""
    with pytest.raises(FrameNotFound, match="unknown frame 'elbow'.*hand2"):
        dynamics_of(nominal_robot()).frame("elbow")


def test_second_load_comes_from_cache(tmp_path, monkeypatch) -> None:
    """Functions are generated once per URDF content and then read from the disk cache."""
    from monkeybar_pin.robot import bridge as _bridge

    monkeypatch.setenv("MONKEYBAR_CACHE_DIR", str(tmp_path))
    _bridge._load_or_generate.cache_clear()
    robot = edit_robot(nominal_robot(), masses={"shoulder": 1.25})
    first = symbolic_dynamics(robot)
    entries = list(tmp_path.iterdir())
    assert len(entries) == 1 and (entries[0] / "manifest.txt").is_file()
    _bridge._load_or_generate.cache_clear()
    calls = []
    monkeypatch.setattr(_bridge, "_run", lambda *a: calls.append(a))
    second = symbolic_dynamics(robot)
    assert calls == []
    q = np.array([0.3, -0.7])
    np.testing.assert_array_equal(np.array(first.M(q)), np.array(second.M(q)))
