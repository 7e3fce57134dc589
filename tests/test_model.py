"""Tests of monkeybar_pin.robot.model: loading, identification, checks, numeric dynamics."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from acrobot_oracle import AcrobotParams, gravity, mass_matrix, nonlinear_effects

from monkeybar_pin.errors import (
    FrameNotFound,
    InertiaError,
    InvalidParameter,
    JointNotFound,
    MalformedURDF,
    ModelStructureError,
    URDFNotFound,
)
from monkeybar_pin.robot import dynamics as dynamics_module
from monkeybar_pin.robot import model as model_module
from monkeybar_pin.robot.dynamics import dynamics_of
from monkeybar_pin.robot.model import Plane, Robot, load_robot, nominal_robot, robots_dir

DOUBLE_PENDULUM = Path(pin.__file__).parents[4] / (
    "share/example-robot-data/robots/double_pendulum_description/urdf/double_pendulum_simple.urdf"
)  # example-robot-data installs next to pinocchio in the cmeel prefix

NOMINAL = (robots_dir() / "brachiator.urdf").read_text()
SHOULDER_LIMIT = '<limit effort="25"'
GRIP_LIMIT = '<limit effort="0"'


def states(seed: int, n: int = 5) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded random (q, v) pairs over several turns and fast speeds."""
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-4, 4, 2), rng.uniform(-6, 6, 2)) for _ in range(n)]


def test_load_from_path_and_text_agree() -> None:
    """A path and the same URDF text give the same robot and the same mass matrix."""
    a, b = load_robot(robots_dir() / "brachiator.urdf"), load_robot(NOMINAL)
    assert a.urdf == b.urdf == NOMINAL
    assert (a.name, a.grip_joint, a.actuated_joints) == (b.name, b.grip_joint, b.actuated_joints)
    q = np.array([0.4, -0.9])
    np.testing.assert_array_equal(pin.crba(a.model, a.data(), q), pin.crba(b.model, b.data(), q))
    assert load_robot("\n  " + NOMINAL).name == "brachiator"


def test_nominal_plane_is_xz_with_axis_minus_y() -> None:
    """The nominal plane has normal (0,-1,0), horizontal +x, vertical +z, origin 0."""
    plane = nominal_robot().plane
    np.testing.assert_allclose(plane.normal, [0, -1, 0])
    np.testing.assert_allclose(plane.horizontal, [1, 0, 0])
    np.testing.assert_allclose(plane.vertical, [0, 0, 1])
    np.testing.assert_allclose(plane.origin, [0, 0, 0])
    np.testing.assert_allclose(plane.to_world([0.3, -1.2]), [0.3, 0, -1.2])
    np.testing.assert_allclose(plane.to_plane(plane.to_world([0.3, -1.2])), [0.3, -1.2])


def test_plane_to_plane_drops_normal_component() -> None:
    """Plane.to_plane ignores the offset along the normal and to_world inverts it."""
    plane = Plane.from_normal([1, 0, 0], origin=[0.5, 0, 0])
    np.testing.assert_allclose(plane.horizontal, [0, 1, 0])
    np.testing.assert_allclose(plane.to_plane([2.0, 0.3, -0.7]), [0.3, -0.7])
    np.testing.assert_allclose(plane.to_world([0.3, -0.7]), [0.5, 0.3, -0.7])


def test_nominal_identification() -> None:
    """Grip, actuation, torque limit, hands, shoulder, lengths and reach are found."""
    r = nominal_robot()
    assert (r.nq, r.nv, r.nu) == (2, 2, 1)
    assert r.grip_joint == "grip"
    assert r.actuated_joints == ("shoulder_joint",)
    assert r.chain_joints == ("grip", "shoulder_joint")
    np.testing.assert_array_equal(r.torque_limits, [25.0])
    np.testing.assert_array_equal(r.actuation, [[0.0], [1.0]])
    assert (r.grip_frame, r.free_hand_frame, r.shoulder_frame) == ("hand1", "hand2", "shoulder")
    assert r.frame_names == ("bar", "arm1", "hand1", "shoulder", "arm2", "hand2")
    assert r.link_lengths == pytest.approx({"arm1": 1.0, "arm2": 1.0})
    assert r.reach == pytest.approx(2.0)
    assert r.masses == {"bar": 0, "arm1": 0, "hand1": 1, "shoulder": 1, "arm2": 0, "hand2": 1}
    assert r.body_masses == pytest.approx({"grip": 2.0, "shoulder_joint": 1.0})
    np.testing.assert_allclose(r.model.gravity.linear, [0, 0, -9.81])


def test_dead_hang_positions() -> None:
    """At q = 0 the arms hang straight down: shoulder at (0,0,-1), hand 2 at (0,0,-2)."""
    r = nominal_robot()
    data = r.data()
    pin.framesForwardKinematics(r.model, data, np.zeros(2))
    np.testing.assert_allclose(data.oMf[r.frame_id("hand2")].translation, [0, 0, -2], atol=1e-15)
    pos = r.frame_positions()
    np.testing.assert_allclose(pos["shoulder"], [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(pos["hand1"], [0, 0, 0], atol=1e-15)


def test_positive_angles_swing_toward_horizontal() -> None:
    """A positive grip angle, or a positive shoulder angle, moves hand 2 toward +x."""
    r = nominal_robot()
    assert r.frame_positions([0.3, 0.0])["hand2"] @ r.plane.horizontal > 0
    assert r.frame_positions([0.0, 0.3])["hand2"] @ r.plane.horizontal > 0
    np.testing.assert_allclose(r.frame_positions([np.pi / 2, 0])["hand2"], [2, 0, 0], atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_nominal_dynamics_equal_textbook_acrobot(seed: int) -> None:
    """Pinocchio's crba, nonLinearEffects and gravity equal the textbook acrobot."""
    r, p = nominal_robot(), AcrobotParams()
    data = r.data()
    for q, v in states(seed):
        np.testing.assert_allclose(pin.crba(r.model, data, q), mass_matrix(q, p), atol=1e-10)
        np.testing.assert_allclose(
            pin.nonLinearEffects(r.model, data, q, v), nonlinear_effects(q, v, p), atol=1e-10
        )
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(r.model, data, q), gravity(q, p), atol=1e-10
        )


def test_double_pendulum_with_overrides() -> None:
    """The example-robot-data double pendulum loads as a 2-link brachiator (axis x)."""
    r = load_robot(DOUBLE_PENDULUM, actuated=("joint2",))
    assert (r.grip_joint, r.actuated_joints) == ("joint1", ("joint2",))
    assert (r.grip_frame, r.free_hand_frame) == ("link1", "link3")
    np.testing.assert_allclose(r.plane.normal, [1, 0, 0])
    np.testing.assert_allclose(r.plane.horizontal, [0, 1, 0])
    np.testing.assert_array_equal(r.torque_limits, [np.inf])
    assert r.reach == pytest.approx(0.3)
    limited = load_robot(DOUBLE_PENDULUM, actuated=("joint2",), torque_limits={"joint2": 2.0})
    np.testing.assert_array_equal(limited.torque_limits, [2.0])
    np.testing.assert_array_equal(
        load_robot(
            DOUBLE_PENDULUM, grip_joint="joint1", actuated=["joint2"], torque_limits=[3.0]
        ).torque_limits,
        [3.0],
    )


def test_double_pendulum_without_overrides_has_no_actuated_joint() -> None:
    """Third-party URDFs whose efforts are all 0 need actuated=(...)."""
    with pytest.raises(ModelStructureError, match="no actuated joint.*actuated="):
        load_robot(DOUBLE_PENDULUM)


def test_dynamics_of_is_wired_to_symbolic_dynamics_and_cached(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """dynamics_of calls symbolic_dynamics(free_root=False/True) once per robot and variant."""
    calls: list[tuple[Robot, bool]] = []

    def fake(robot: Robot, free_root: bool) -> bool:
        calls.append((robot, free_root))
        return free_root

    monkeypatch.setattr(dynamics_module, "symbolic_dynamics", fake)
    r = nominal_robot()
    assert (dynamics_of(r), dynamics_of(r), dynamics_of(r, free_root=True)) == (False, False, True)
    assert calls == [(r, False), (r, True)]


# --- bad inputs ----------------------------------------------------------------


def test_missing_file() -> None:
    """A path that does not exist raises URDFNotFound naming the path."""
    with pytest.raises(URDFNotFound, match="URDF file not found: '/nonexistent/robot.urdf'"):
        load_robot("/nonexistent/robot.urdf")


def test_malformed_xml_is_chained() -> None:
    """Broken XML raises MalformedURDF chained to the parser error."""
    with pytest.raises(MalformedURDF, match="not well-formed XML") as info:
        load_robot(NOMINAL.replace("</robot>", ""))
    assert isinstance(info.value.__cause__, ET.ParseError)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("</robot>", "</robot><robot/>", "junk after document element"),
        ('<child link="arm2"/>', '<child link="arm9"/>', "unknown link 'arm9'"),
        ('<mass value="1"/>', '<mass value="one"/>', "'one' is not a number"),
        ('<origin xyz="0 0 -1" rpy="0 0 0"/>', '<origin xyz="0 -1"/>', "expected 3 numbers"),
        (
            SHOULDER_LIMIT + ' velocity="30" lower="-31.4" upper="31.4"/>',
            "",
            "revolute but has no <limit>",
        ),
    ],
)
def test_malformed_urdf(old: str, new: str, match: str) -> None:
    """URDF-level mistakes raise MalformedURDF with a specific message."""
    assert old in NOMINAL
    with pytest.raises(MalformedURDF, match=match):
        load_robot(NOMINAL.replace(old, new, 1))


def test_not_a_robot_element() -> None:
    """Well-formed XML whose root is not <robot> raises MalformedURDF."""
    with pytest.raises(MalformedURDF, match="root element is <sdf>, expected <robot>"):
        load_robot("<sdf version='1.6'><model name='x'/></sdf>")


def test_pinocchio_errors_are_wrapped(monkeypatch: pytest.MonkeyPatch) -> None:
    """An error from Pinocchio's URDF parser becomes MalformedURDF, chained."""

    def broken(text: str) -> None:
        raise ValueError("The XML stream does not contain a valid URDF model.")

    monkeypatch.setattr(model_module.pinocchio, "buildModelFromXML", broken)
    with pytest.raises(MalformedURDF, match="Pinocchio cannot build the URDF") as info:
        load_robot(NOMINAL)
    assert isinstance(info.value.__cause__, ValueError)


def _three_joints() -> str:
    """Nominal URDF with hand 2 on a passive revolute wrist."""
    return NOMINAL.replace(
        '<joint name="hand2_fixed" type="fixed">',
        '<joint name="hand2_fixed" type="revolute"><axis xyz="0 -1 0"/>'
        '<limit effort="0" velocity="1"/>',
    )


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (NOMINAL.replace(SHOULDER_LIMIT, '<limit effort="0"'), "no actuated joint"),
        (NOMINAL.replace(GRIP_LIMIT, '<limit effort="5"'), "no passive grip joint"),
        (_three_joints(), r"more than one passive joint \['grip', 'hand2_fixed'\]"),
        (
            NOMINAL.replace(GRIP_LIMIT, "<limit effort='5'").replace(SHOULDER_LIMIT, GRIP_LIMIT),
            "passive joint 'shoulder_joint' must hang from the root link 'bar'",
        ),
        (
            NOMINAL.replace(
                '<axis xyz="0 -1 0"/>\n    <limit effort="25"',
                '<axis xyz="1 0 0"/>\n    <limit effort="25"',
            ),
            "joint 'shoulder_joint' axis .* not parallel to the grip axis",
        ),
        (NOMINAL.replace('<axis xyz="0 -1 0"/>', '<axis xyz="0 0 1"/>'), "not horizontal"),
        (
            NOMINAL.replace(
                'name="shoulder_joint" type="revolute"', 'name="shoulder_joint" type="prismatic"'
            ),
            "'shoulder_joint' has type 'prismatic'.*make it fixed",
        ),
        (
            NOMINAL.replace('name="grip" type="revolute"', 'name="grip" type="floating"'),
            "'grip' has type 'floating'.*root the URDF at the bar",
        ),
    ],
)
def test_structure_errors(text: str, match: str) -> None:
    """Non-brachiator structures raise ModelStructureError with a specific message."""
    assert text != NOMINAL
    with pytest.raises(ModelStructureError, match=match):
        load_robot(text)


def test_rotated_plane_is_detected() -> None:
    """Axes rotated in the grip origin still define one vertical plane (normal +x)."""
    text = NOMINAL.replace(
        '<child link="arm1"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>',
        '<child link="arm1"/>\n    <origin xyz="0 0 0" rpy="0 0 1.5707963267948966"/>',
    )
    r = load_robot(text)
    np.testing.assert_allclose(r.plane.normal, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(r.frame_positions()["hand2"], [0, 0, -2], atol=1e-12)


def _zero(text: str, link: str, what: str) -> str:
    """Set the mass (what='mass') or inertia ('inertia') of one link to zero."""
    start = text.index(f'<link name="{link}">')
    end = text.index("</link>", start)
    block = text[start:end]
    if what == "mass":
        new = block.replace('<mass value="1"/>', '<mass value="0"/>')
    else:
        new = (
            block.replace('ixx="0.2"', 'ixx="0"')
            .replace('iyy="0.2"', 'iyy="0"')
            .replace('izz="0.2"', 'izz="0"')
        )
    return text[:start] + new + text[end:]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            NOMINAL.replace('<mass value="1"/>', '<mass value="-1"/>', 1),
            "link 'hand1' has a negative mass",
        ),
        (
            _zero(_zero(_zero(NOMINAL, "hand1", "mass"), "shoulder", "mass"), "hand2", "mass"),
            "carry no mass at all",
        ),
        (
            _zero(_zero(NOMINAL, "arm2", "inertia"), "hand2", "mass"),
            "joint 'shoulder_joint' .* no mass and no inertia",
        ),
        (
            _zero(NOMINAL, "arm2", "inertia").replace(
                '<child link="hand2"/>\n    <origin xyz="0 0 -1"',
                '<child link="hand2"/>\n    <origin xyz="0 0 0"',
            ),
            "mass matrix at dead hang is singular",
        ),
        (
            NOMINAL.replace('ixx="0.2"', 'ixx="-0.2"', 1),
            "link 'arm1' inertia is not positive definite",
        ),
        (
            NOMINAL.replace('izz="0.2"', 'izz="0.5"', 1),
            "link 'arm1' inertia violates the triangle inequality",
        ),
    ],
)
def test_inertia_errors(text: str, match: str) -> None:
    """Non-physical masses and inertias raise InertiaError with a specific message."""
    assert text != NOMINAL
    with pytest.raises(InertiaError, match=match):
        load_robot(text)


def test_bad_overrides() -> None:
    """Unknown names and inconsistent overrides raise the matching error."""
    with pytest.raises(FrameNotFound, match="unknown frame 'hand3'; available frames: bar, arm1"):
        load_robot(NOMINAL, free_hand_frame="hand3")
    with pytest.raises(JointNotFound, match="unknown joint 'elbow'"):
        load_robot(NOMINAL, actuated=("elbow",))
    with pytest.raises(ModelStructureError, match="joint 'hand2_fixed' is fixed"):
        load_robot(NOMINAL, actuated=("hand2_fixed",))
    with pytest.raises(ModelStructureError, match="'shoulder_joint' is named both as grip_joint"):
        load_robot(NOMINAL, grip_joint="shoulder_joint", actuated=("shoulder_joint",))
    with pytest.raises(InvalidParameter, match="torque_limits has 2 values for 1 actuated"):
        load_robot(NOMINAL, torque_limits=[1.0, 2.0])
    with pytest.raises(InvalidParameter, match="torque limits must be > 0"):
        load_robot(NOMINAL, torque_limits={"shoulder_joint": 0.0})
    with pytest.raises(
        JointNotFound, match="unknown joint 'grip'; available joints: shoulder_joint"
    ):
        load_robot(NOMINAL, torque_limits={"grip": 1.0})
