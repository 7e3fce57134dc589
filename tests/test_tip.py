"""Tests of monkeybar_pin.robot.tip: the free hand of a last link that ends at its joint."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import trimesh
from urdf_builders import tipless_chain

from monkeybar_pin import BarLayout, TraverseSpec
from monkeybar_pin.errors import InvalidParameter, ModelStructureError
from monkeybar_pin.robot.editing import edit_robot
from monkeybar_pin.robot.model import load_robot
from monkeybar_pin.robot.rerooting import reroot

PENDULUMS = (Path(pin.__file__).parents[4] / "share" / "example-robot-data" / "robots"
             / "double_pendulum_description")


def _hand_offset(robot, link: str) -> np.ndarray:
    """In-plane vector [m] from the frame of ``link`` (at its joint) to the free hand, q = 0."""
    pos = robot.frame_positions()
    return robot.plane.to_plane(pos[robot.free_hand_frame]) - robot.plane.to_plane(pos[link])


@pytest.mark.parametrize("name", ["double_pendulum.urdf", "double_pendulum_continuous.urdf"])
def test_pendulum_hand_is_at_the_far_end_of_its_mesh(name: str) -> None:
    """example-robot-data's pendulums get a massless tip on link2 where its collision mesh
    ends along the line from joint2 through link2's centre of mass: 0.22 m (the STL's
    farthest vertex); the masses and the dead-hang mass matrix do not change."""
    with pytest.warns(UserWarning, match=r"'link2_tip' is put 0.2200 m .* far end of its "
                                         "collision geometry"):
        robot = load_robot(PENDULUMS / "urdf" / name, actuated=("joint2",))
    vertices = trimesh.load(PENDULUMS / "meshes" / "link2.stl", force="mesh").vertices
    com = np.array([-0.0050107, 1.9371e-10, 0.10088])  # link2's <inertial> origin
    axis = com - com[0] * np.array([1.0, 0.0, 0.0])  # joint axis: x
    reach = float(np.max(vertices @ axis / np.linalg.norm(axis)))
    assert robot.free_hand_frame == "link2_tip"
    np.testing.assert_allclose(list(robot.link_lengths.values()), [0.1, reach], atol=1e-9)
    in_plane = np.array([robot.plane.horizontal @ axis, robot.plane.vertical @ axis])
    np.testing.assert_allclose(_hand_offset(robot, "link2"),
                               reach * in_plane / np.linalg.norm(in_plane), atol=1e-9)
    assert sum(robot.body_masses.values()) == pytest.approx(0.26703 + 0.33238)
    plain = load_robot(PENDULUMS / "urdf" / name, actuated=("joint2",), free_hand_frame="link2")
    np.testing.assert_allclose(pin.crba(robot.model, robot.data(), np.zeros(2)),
                               pin.crba(plain.model, plain.data(), np.zeros(2)), atol=1e-15)


@pytest.mark.parametrize(("geometry", "reach"), [
    ('<collision><origin xyz="0 0 -0.3"/><geometry><box size="0.04 0.04 0.6"/></geometry>'
     '</collision>', 0.6),
    ('<collision><origin xyz="0 0 -0.3" rpy="1.5707963267948966 0 0"/><geometry><cylinder '
     'radius="0.02" length="0.6"/></geometry></collision>', 0.32),
    ('<visual><origin xyz="0 0 -0.5"/><geometry><sphere radius="0.05"/></geometry></visual>',
     0.55),
    ('<collision><origin xyz="0 0 -0.2"/><geometry><sphere radius="0.05"/></geometry>'
     '</collision><visual><origin xyz="0 0 -0.5"/><geometry><sphere radius="0.05"/>'
     '</geometry></visual>', 0.25),
])
def test_primitive_shapes_give_their_far_end(geometry: str, reach: float) -> None:
    """Boxes, cylinders (also one lying along the joint axis) and spheres end where their extent
    along the link axis (straight down here) ends; collision geometry wins over visual."""
    with pytest.warns(UserWarning, match="far end of its (collision|visual) geometry"):
        robot = load_robot(tipless_chain("0 0 -0.25", geometry))
    np.testing.assert_allclose(_hand_offset(robot, "arm2"), [0.0, -reach], atol=1e-12)


def test_no_readable_geometry_gives_a_uniform_rods_end(caplog: pytest.LogCaptureFixture,
                                                       ) -> None:
    """Without geometry, or with a mesh file that does not exist, the hand is at twice the
    centre-of-mass distance (the end of a uniform rod), with the COM's direction (here
    down and to the side); the warning says so and nothing is logged."""
    missing = ('<collision><geometry><mesh filename="package://nowhere/meshes/arm2.stl"/>'
               '</geometry></collision>')
    for text in (tipless_chain("0.3 0 -0.4"), tipless_chain("0.3 0 -0.4", missing)):
        with pytest.warns(UserWarning, match="twice its centre of mass distance"):
            robot = load_robot(text)
        np.testing.assert_allclose(_hand_offset(robot, "arm2"), [0.6, -0.8], atol=1e-12)
    assert caplog.records == []


def test_com_on_the_joint_axis_gets_no_hand_and_a_traverse_is_refused() -> None:
    """A last link whose centre of mass lies on its joint axis gives no direction: no tip
    is added, and a traverse is refused naming the hand, the joint and the fix."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = load_robot(tipless_chain("0 0 0"))
    assert robot.free_hand_frame == "arm2"
    with pytest.raises(ModelStructureError, match="free hand 'arm2' sits on the axis of "
                                                  "'elbow'.*free_hand_frame="):
        TraverseSpec(robot, BarLayout.equal(0.5, 3))


def test_a_tipped_robot_edits_and_reroots_without_a_new_tip() -> None:
    """The tip is part of Robot.urdf: edits and the re-rooted robot keep it (no second tip,
    no second warning), and a given free_hand_frame adds none."""
    with pytest.warns(UserWarning):
        robot = load_robot(tipless_chain("0 0 -0.25"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        edited = edit_robot(robot, masses={"arm1": 2.0})
        back = reroot(robot)
        given = load_robot(tipless_chain("0 0 -0.25"), free_hand_frame="arm2")
    assert edited.free_hand_frame == "arm2_tip" and back.grip_frame == "arm2_tip"
    assert edited.urdf.count('name="arm2_tip"') == 1
    assert "arm2_tip" not in given.frame_names


def test_a_refused_file_gets_its_error_and_no_tip_warning() -> None:
    """The tip warning comes only with a valid robot, so a refused file's one error line is
    all the command line prints."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(InvalidParameter, match="torque_limits has 2 values"):
            load_robot(PENDULUMS / "urdf" / "double_pendulum.urdf", actuated=("joint2",),
                       torque_limits=(1.0, 2.0))
    assert caught == []
