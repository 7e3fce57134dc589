"""URDFs as labs ship them, and serial brachiators of more than two links.

The robots are written by ``tests/urdf_builders.py`` (a ROS-style export of the
nominal robot: undeclared ``world`` root, fixed ladder link, continuous hook, hands
``left_hook`` / ``right_hook``, sensor links, transmission and gazebo tags; and
plain N-link chains), or come from example-robot-data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from urdf_builders import serial_chain

from monkeybar_pin import (
    BarLayout,
    Trajectory,
    TraverseSpec,
    TVLQRController,
    load_robot,
    plan_traverse,
    simulate,
)
from monkeybar_pin.errors import MalformedURDF, ModelStructureError
from monkeybar_pin.ocp.transcription.problem import Transcription
from monkeybar_pin.robot.model import Robot
from monkeybar_pin.robot.rerooting import RootSwap, reroot
from monkeybar_pin.robot.urdf import UNBOUNDED, normalize_urdf, parse_urdf

ROBOTS = Path(pin.__file__).parents[4] / "share" / "example-robot-data" / "robots"
PENDULUMS = ROBOTS / "double_pendulum_description" / "urdf"
TWO_DOFS = ROBOTS / "asr_twodof_description" / "urdf" / "TwoDofs.urdf"


@pytest.fixture(scope="module")
def ros_robot() -> Robot:
    return load_robot(serial_chain(2, 1.0, ros_style=True))


@pytest.fixture(scope="module")
def four_link() -> Robot:
    return load_robot(serial_chain(4, 0.5))


def test_ros_style_export_loads_with_no_options(ros_robot) -> None:
    """The undeclared world root, the fixed ladder link, the continuous hook, the
    sensor links and the extra tags leave the nominal robot: hook passive, shoulder
    actuated at 25 N m, hands by their hook names, the hook unbounded."""
    r = ros_robot
    assert (r.grip_joint, r.actuated_joints) == ("hook", ("shoulder_joint",))
    assert (r.grip_frame, r.free_hand_frame) == ("left_hook", "right_hook")
    np.testing.assert_allclose(r.torque_limits, [25.0])
    np.testing.assert_allclose(list(r.link_lengths.values()), [1.0, 1.0])
    assert r.model.nq == r.model.nv == 2  # the continuous hook is one angle
    assert r.model.upperPositionLimit[0] == UNBOUNDED
    assert "world" in r.urdf and parse_urdf(r.urdf).root == "world"


def test_normalize_keeps_a_plain_file_unchanged() -> None:
    """A file that needs nothing is returned as it is (same text, same bridge cache)."""
    text = serial_chain(2)
    assert normalize_urdf(text) is text


def test_undeclared_links_other_than_a_root_are_malformed() -> None:
    """Only the root may be undeclared: an unknown child link is still an error."""
    text = serial_chain(2).replace('<child link="hand2"/>', '<child link="nowhere"/>')
    with pytest.raises(MalformedURDF, match="unknown link 'nowhere'"):
        load_robot(text)


def test_branching_tree_is_refused_with_the_joint_named() -> None:
    """A second moving joint hanging off the chain is named, with the fix."""
    branch = ('<link name="flap"><inertial><mass value="0.1"/><inertia ixx="0.01" ixy="0" '
              'ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
              '<joint name="flap_joint" type="revolute"><parent link="arm1"/>'
              '<child link="flap"/><origin xyz="0 0 -0.5"/><axis xyz="0 -1 0"/>'
              '<limit effort="5" velocity="1" lower="-1" upper="1"/></joint></robot>')
    with pytest.raises(ModelStructureError, match=r"\['flap_joint'\] are off the chain.*"
                                                  "branching"):
        load_robot(serial_chain(2).replace("</robot>", branch))


def test_frames_chosen_by_the_user_are_used() -> None:
    """``shoulder_frame=`` overrides the detected shoulder; an unknown one is refused."""
    text = serial_chain(2, 1.0, ros_style=True)
    assert load_robot(text, shoulder_frame="imu_link").shoulder_frame == "imu_link"
    with pytest.raises(KeyError, match="unknown frame 'elbow'"):
        load_robot(text, shoulder_frame="elbow")


def test_four_link_root_swap_keeps_every_joint(four_link) -> None:
    """The four-link chain re-roots; the swap maps hands and all joints onto themselves."""
    b = reroot(four_link)
    assert (b.grip_frame, b.nq, b.nu) == ("hand2", 4, 3)
    swap = RootSwap.of(four_link)
    assert np.allclose(np.abs(swap.E).sum(axis=1), [4, 1, 1, 1])


@pytest.mark.slow
def test_ros_style_export_plans_four_bars(ros_robot) -> None:
    """With no options the export plans a 4-bar traverse from dead hang, verified, and
    records its own hand names as the roles; the file round-trips and its robot rebuilds."""
    traj = plan_traverse(TraverseSpec(ros_robot, BarLayout.equal(1.5, 4)))
    ver = traj.verification
    assert traj.n_phases == 3 and ver["max_state_error"] <= ver["tolerance"]
    assert traj.roles == {"grip_hand": "left_hook", "free_hand": "right_hook",
                          "shoulder": "shoulder_mass"}
    assert traj.grip_hand == ("left_hook", "right_hook", "left_hook")
    assert traj.verification["max_catch_position_jump"] < 1e-9


@pytest.fixture(scope="module")
def four_link_traj(four_link) -> Trajectory:
    # The first rung's verified plan, caught in another pose than the hanging one: the
    # ladder's search for a hanging catch (which this chain does not reach) is not what
    # this module tests.
    return plan_traverse(TraverseSpec(four_link, BarLayout.equal(1.2, 3), start="two_bars",
                                      transcription=Transcription(scheme="lobatto5"),
                                      retry_budget=0.0))


@pytest.mark.slow
def test_four_link_chain_plans(four_link_traj) -> None:
    """Hanging from two bars 1.2 m apart, the four-link chain (three actuated joints)
    swings to the next bar (Lobatto, 20 knots); the catch lands on its bar and the plan
    verifies."""
    traj = four_link_traj
    assert traj.n_phases == 1 and traj.q.shape[1] == 4 and traj.tau.shape[1] == 3
    assert traj.verification["max_hand_error"] < 1e-6
    assert traj.verification["max_state_error"] <= traj.verification["tolerance"]
    assert traj.verification["max_catch_position_jump"] < 1e-9


@pytest.mark.slow
def test_four_link_plan_files_plots_and_tracking(four_link_traj, tmp_path) -> None:
    """The four-link plan writes its CSV (4 angles, 3 torques) and round-trips its .npz;
    TVLQR on the exact model makes the catch within 1 cm."""
    traj = four_link_traj
    header = traj.csv_header()
    assert sum(h.startswith("q_") for h in header) == 4
    assert sum(h.startswith("tau_") for h in header) == 3
    traj.to_csv(tmp_path / "t.csv")
    again = Trajectory.load(traj.save(tmp_path / "t.npz"))
    assert again.roles == traj.roles and again.robot().nq == 4
    result = simulate(traj, TVLQRController.from_trajectory(traj))
    assert result.success
    assert max(ph.hand_error for ph in result.phases) < 1e-2


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:robot '2dof_planar'")  # the tip placed (tests/test_tip.py)
@pytest.mark.parametrize(("name", "tip"), [("double_pendulum_simple.urdf", 0.2),
                                           ("double_pendulum.urdf", 0.22),
                                           ("double_pendulum_continuous.urdf", 0.22)])
def test_double_pendulums_plan_four_bars(name: str, tip: float) -> None:
    """Each example-robot-data double pendulum, with only ``actuated=`` (its step, scheme
    and weights from its own scales: 20 ms, the torque weight from its gravity torque),
    plans a verified 4-bar traverse hanging from two bars 0.2 m apart. The simple one
    has a tip link 0.2 m past the elbow; the other two end at the elbow and get a hand
    where link2's mesh ends, 0.22 m past it. All three are drawn standing up (q = 0
    upright) and hang by turning over."""
    robot = load_robot(PENDULUMS / name, actuated=("joint2",))
    assert list(robot.link_lengths.values()) == pytest.approx([0.1, tip], abs=1e-8)
    spec = TraverseSpec(robot, BarLayout.equal(0.2, 4), start="two_bars")
    assert spec.transcription.dt_goal == 0.02
    traj = plan_traverse(spec)
    assert traj.n_phases == 2 and traj.verification["max_hand_error"] < 1e-6
    assert traj.verification["max_state_error"] <= traj.verification["tolerance"]
    assert traj.verification["max_catch_position_jump"] < 1e-9
    elbow = traj.frames[traj.roles["shoulder"]] @ robot.plane.vertical
    assert np.max(elbow) < np.min(np.asarray(traj.bars)[:, 1]) - 0.05  # hanging, not over


def test_two_dofs_gets_a_message_naming_what_it_lacks() -> None:
    """asr_twodof: both joints are motors (no passive grip); naming one as the grip, its
    vertical axis is refused: the robot moves in a horizontal plane, not under gravity."""
    with pytest.raises(ModelStructureError, match="no passive grip joint.*grip_joint="):
        load_robot(TWO_DOFS)
    with pytest.raises(ModelStructureError, match=r"'J1' axis \[0.0, 0.0, 1.0\].*not "
                                                  "horizontal"):
        load_robot(TWO_DOFS, grip_joint="J1")
