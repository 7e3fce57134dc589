"""Tests of monkeybar_pin.robot.editing: parameter swaps, round trips, the free-root URDF."""

from __future__ import annotations

import hashlib
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from acrobot_oracle import AcrobotParams, mass_matrix, nonlinear_effects

from monkeybar_pin.errors import InvalidParameter, JointNotFound, LinkNotFound, ModelStructureError
from monkeybar_pin.robot.editing import edit_robot, edit_urdf, without_grip
from monkeybar_pin.robot.model import Robot, load_robot, nominal_robot, robots_dir

NOMINAL_PATH = robots_dir() / "brachiator.urdf"


def assert_matches_oracle(robot: Robot, params: AcrobotParams, seed: int) -> None:
    """Check crba and nonLinearEffects against the textbook acrobot at random states."""
    rng = np.random.default_rng(seed)
    data = robot.data()
    for _ in range(5):
        q, v = rng.uniform(-4, 4, 2), rng.uniform(-6, 6, 2)
        np.testing.assert_allclose(
            pin.crba(robot.model, data, q), mass_matrix(q, params), atol=1e-10
        )
        np.testing.assert_allclose(
            pin.nonLinearEffects(robot.model, data, q, v),
            nonlinear_effects(q, v, params),
            atol=1e-10,
        )


@pytest.mark.parametrize(
    ("masses", "params"),
    [
        ({"shoulder": 1.5, "hand1": 0.5, "hand2": 0.5}, AcrobotParams(m1=1.5, m2=0.5)),  # 3:1
        ({"shoulder": 0.5, "hand1": 1.0, "hand2": 1.0}, AcrobotParams(m1=0.5, m2=1.0)),  # 1:2
    ],
)
def test_mass_ratios_match_oracle(masses: dict[str, float], params: AcrobotParams) -> None:
    """Edited shoulder:hand mass ratios give the textbook acrobot with those masses."""
    robot = edit_robot(nominal_robot(), masses=masses)
    assert robot.masses["shoulder"] == masses["shoulder"]
    assert_matches_oracle(robot, params, seed=3)


@pytest.mark.parametrize(("l1", "l2"), [(1.0, 0.8), (0.8, 1.0)])
def test_unequal_arms_match_oracle(l1: float, l2: float) -> None:
    """Unequal arm lengths give the textbook acrobot with l1 != l2 (catches l1/l2 swaps)."""
    robot = edit_robot(nominal_robot(), arm_lengths={"arm1": l1, "arm2": l2})
    assert robot.link_lengths == pytest.approx({"arm1": l1, "arm2": l2})
    assert robot.reach == pytest.approx(l1 + l2)
    pos = robot.frame_positions()
    np.testing.assert_allclose(pos["shoulder"], [0, 0, -l1], atol=1e-12)
    np.testing.assert_allclose(pos["hand2"], [0, 0, -l1 - l2], atol=1e-12)
    assert_matches_oracle(robot, AcrobotParams(l1=l1, l2=l2), seed=4)


def test_inertia_edit_matches_oracle() -> None:
    """A scalar inertia sets the rotational inertia about the plane normal."""
    robot = edit_robot(nominal_robot(), inertias={"arm1": 0.3, "arm2": np.diag([0.1, 0.05, 0.1])})
    assert_matches_oracle(robot, AcrobotParams(J1=0.3, J2=0.05), seed=5)


def test_arm_length_scales_visuals_and_com() -> None:
    """Scaling an arm moves its cylinder, COM and child joints along the arm."""
    root = ET.fromstring(edit_urdf(NOMINAL_PATH.read_text(), arm_lengths={"arm2": 0.8}))
    arm2 = root.find("link[@name='arm2']")
    assert arm2 is not None
    assert float(arm2.find("visual/geometry/cylinder").get("length")) == pytest.approx(0.8)
    assert float(arm2.find("visual/geometry/cylinder").get("radius")) == pytest.approx(0.025)
    assert [float(x) for x in arm2.find("visual/origin").get("xyz").split()] == pytest.approx(
        [0, 0, -0.4]
    )
    assert [float(x) for x in arm2.find("inertial/origin").get("xyz").split()] == pytest.approx(
        [0, 0, -0.4]
    )
    hand = root.find("joint[@name='hand2_fixed']/origin")
    assert [float(x) for x in hand.get("xyz").split()] == pytest.approx([0, 0, -0.8])


def test_efforts_edit_torque_limits() -> None:
    """Editing an effort changes the torque limit; effort 0 makes the joint passive."""
    assert edit_robot(nominal_robot(), efforts={"shoulder_joint": 7.0}).torque_limits.tolist() == [
        7.0
    ]
    with pytest.raises(ModelStructureError, match="no actuated joint"):
        edit_robot(nominal_robot(), efforts={"shoulder_joint": 0.0})


def test_edit_keeps_load_options(double_pendulum: Path) -> None:
    """Editing a robot loaded with overrides reuses them; the edited effort is its limit."""
    robot = load_robot(double_pendulum, actuated=("joint2",))
    edited = edit_robot(robot, efforts={"joint2": 5.0}, masses={"link2": 0.6})
    assert (edited.grip_joint, edited.actuated_joints) == ("joint1", ("joint2",))
    assert edited.torque_limits.tolist() == [5.0]
    assert edited.masses["link2"] == 0.6 and robot.masses["link2"] == 0.3
    np.testing.assert_allclose(edited.model.damping, robot.model.damping)


@pytest.fixture
def double_pendulum() -> Path:
    """Path of example-robot-data's double_pendulum_simple.urdf (next to pinocchio)."""
    return Path(pin.__file__).parents[4] / (
        "share/example-robot-data/robots/double_pendulum_description/urdf/double_pendulum_simple.urdf"
    )


def test_source_file_untouched(tmp_path: Path) -> None:
    """Editing from a path returns a new robot and leaves the file byte-identical."""
    path = tmp_path / "b.urdf"
    shutil.copy(NOMINAL_PATH, path)
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    original = load_robot(path)
    edited = edit_robot(path, masses={"hand2": 2.0}, arm_lengths={"arm1": 0.5})
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
    assert edited.masses["hand2"] == 2.0 and original.masses["hand2"] == 1.0
    assert load_robot(path).reach == pytest.approx(2.0)
    assert edited.reach == pytest.approx(1.5)


def test_round_trip_without_edits_keeps_dynamics() -> None:
    """An edit-free round trip through yourdfpy keeps the numeric model exactly."""
    robot = nominal_robot()
    again = load_robot(edit_urdf(robot.urdf))
    q, v = np.array([0.7, -2.1]), np.array([1.3, 0.4])
    np.testing.assert_allclose(
        pin.crba(again.model, again.data(), q), pin.crba(robot.model, robot.data(), q)
    )
    np.testing.assert_allclose(
        pin.nonLinearEffects(again.model, again.data(), q, v),
        pin.nonLinearEffects(robot.model, robot.data(), q, v),
    )
    assert again.masses == robot.masses and again.torque_limits.tolist() == [25.0]


def test_round_trip_damping_and_dropped_tags() -> None:
    """Damping/friction survive as numbers; comments, <gazebo>, custom tags are dropped."""
    text = (
        NOMINAL_PATH.read_text()
        .replace(
            '<limit effort="25" velocity="30" lower="-31.4" upper="31.4"/>',
            '<limit effort="25" velocity="30" lower="-31.4" upper="31.4"/>\n'
            '<dynamics damping="0.05" friction="0.1"/>',
        )
        .replace(
            "</robot>",
            '<gazebo reference="arm1"><material>Gazebo/Blue</material></gazebo>\n'
            '<transmission name="t"><type>simple</type></transmission>\n'
            '<my_tag answer="42"/>\n</robot>',
        )
    )
    out = edit_urdf(text, masses={"hand2": 0.9})
    root = ET.fromstring(out)
    dyn = root.find("joint[@name='shoulder_joint']/dynamics")
    assert (float(dyn.get("damping")), float(dyn.get("friction"))) == (0.05, 0.1)
    assert (
        root.find("gazebo") is None
        and root.find("transmission") is None
        and root.find("my_tag") is None
    )
    assert "<!--" not in out
    assert {m.get("name") for m in root.findall("material")} >= {"arm1_blue", "hand_red"}
    robot = load_robot(out)
    np.testing.assert_allclose(robot.model.damping, [0.0, 0.05])
    np.testing.assert_allclose(robot.model.friction, [0.0, 0.1])


def test_edit_errors() -> None:
    """Unknown names and non-physical values raise specific errors listing what exists."""
    robot = nominal_robot()
    with pytest.raises(
        LinkNotFound, match="unknown link 'arm3'; available links: bar, arm1, hand1"
    ):
        edit_robot(robot, masses={"arm3": 1.0})
    with pytest.raises(LinkNotFound, match="unknown link 'forearm'"):
        edit_robot(robot, arm_lengths={"forearm": 1.0})
    with pytest.raises(
        JointNotFound, match="unknown joint 'elbow'; available joints: grip, shoulder_joint"
    ):
        edit_robot(robot, efforts={"elbow": 1.0})
    with pytest.raises(JointNotFound, match="unknown joint 'hand2_fixed'"):
        edit_robot(robot, efforts={"hand2_fixed": 1.0})
    with pytest.raises(InvalidParameter, match="mass of link 'hand2' must be >= 0 kg"):
        edit_robot(robot, masses={"hand2": -0.1})
    with pytest.raises(InvalidParameter, match="arm length of link 'arm1' must be > 0 m"):
        edit_robot(robot, arm_lengths={"arm1": 0.0})
    with pytest.raises(
        InvalidParameter, match="link 'hand2' has no child joint away from its origin"
    ):
        edit_robot(robot, arm_lengths={"hand2": 0.5})
    with pytest.raises(InvalidParameter, match="inertia of link 'arm1' must be > 0"):
        edit_robot(robot, inertias={"arm1": -1.0})
    with pytest.raises(InvalidParameter, match="scalar or a symmetric 3x3"):
        edit_robot(robot, inertias={"arm1": [1.0, 2.0]})
    with pytest.raises(InvalidParameter, match="effort of joint 'shoulder_joint' must be >= 0"):
        edit_robot(robot, efforts={"shoulder_joint": -3.0})


def test_without_grip_makes_arm1_the_root() -> None:
    """without_grip removes the bar and grip joint; arm1 becomes the URDF root."""
    text = without_grip(nominal_robot().urdf, "grip")
    root = ET.fromstring(text)
    assert {lk.get("name") for lk in root.findall("link")} == {
        "arm1",
        "hand1",
        "shoulder",
        "arm2",
        "hand2",
    }
    assert "grip" not in {j.get("name") for j in root.findall("joint")}
    model = pin.buildModelFromXML(text)
    assert (model.nq, model.names[1]) == (1, "shoulder_joint")
    assert model.frames[1].name == "arm1"
    free = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    assert (free.nv, free.names[1]) == (7, "root_joint")
    assert sum(i.mass for i in free.inertias) == pytest.approx(3.0)
    with pytest.raises(JointNotFound, match="unknown joint 'wrist'"):
        without_grip(text, "wrist")


@pytest.mark.parametrize("edits,message", [
    ({"masses": {"shoulder": float("inf")}}, "mass of link 'shoulder' must be >= 0 kg and "
                                             "finite, got inf"),
    ({"masses": {"shoulder": "heavy"}}, "mass of link 'shoulder' must be >= 0 kg and finite, "
                                        "got 'heavy'"),
    ({"inertias": {"arm1": float("nan")}}, "inertia of link 'arm1' must be > 0 kg m^2 and "
                                           "finite, got nan"),
    ({"inertias": {"arm1": np.full((3, 3), np.inf)}}, "symmetric 3x3 matrix of finite numbers"),
    ({"arm_lengths": {"arm1": float("inf")}}, "arm length of link 'arm1' must be > 0 m and "
                                              "finite, got inf"),
    ({"efforts": {"shoulder_joint": float("nan")}}, "effort of joint 'shoulder_joint' must be "
                                                    ">= 0 N m and finite, got nan"),
])
def test_non_finite_edits_are_refused(edits: dict, message: str) -> None:
    """Every edited mass, inertia, length and effort must be a finite physical number."""
    with pytest.raises(InvalidParameter) as err:
        edit_robot(nominal_robot(), **edits)
    assert message in str(err.value)
