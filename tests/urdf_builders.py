"""URDF texts of serial brachiators for the tests: N links, ROS-style extras optional.

``serial_chain`` writes a planar chain of ``n`` equal arms hanging from a bar, in the
world x-z plane (axes ``0 -1 0``): a passive grip joint, ``n - 1`` actuated joints, a
point mass at every joint and at the free hand. With ``ros_style`` the file looks
like a lab's export: an undeclared ``world`` root welded to a ``ladder`` link, a
``continuous`` hook without limits, hands named ``left_hook`` / ``right_hook``, fixed
massless sensor links, a ``<transmission>`` and a ``<gazebo>`` tag.
"""

from __future__ import annotations


def _point(name: str, mass: float) -> str:
    return (f'<link name="{name}"><inertial><mass value="{mass}"/>'
            '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>')


def _rod(name: str, length: float) -> str:
    return (f'<link name="{name}"><inertial><origin xyz="0 0 {-length / 2}"/><mass value="0"/>'
            '<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>'
            f'<visual><origin xyz="0 0 {-length / 2}"/><geometry><cylinder radius="0.02" '
            f'length="{length}"/></geometry></visual></link>')


def _fixed(name: str, parent: str, child: str, z: float = 0.0, x: float = 0.0) -> str:
    return (f'<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{x} 0 {z}"/></joint>')


def _revolute(name: str, parent: str, child: str, z: float, effort: float) -> str:
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="0 0 {z}"/><axis xyz="0 -1 0"/>'
            f'<limit effort="{effort}" velocity="30" lower="-31.4" upper="31.4"/></joint>')


def serial_chain(n: int, length: float = 0.5, mass: float = 1.0, effort: float = 25.0,
                 ros_style: bool = False) -> str:
    """URDF text of an ``n``-link brachiator with arms of ``length`` [m]."""
    grip_hand, free_hand = ("left_hook", "right_hook") if ros_style else ("hand1", "hand2")
    parts = [_rod("arm1", length), _point(grip_hand, mass)]
    if ros_style:
        parts += ['<link name="ladder"/>', _fixed("world_to_ladder", "world", "ladder"),
                  '<joint name="hook" type="continuous"><parent link="ladder"/>'
                  '<child link="arm1"/><axis xyz="0 -1 0"/></joint>']
    else:
        parts += ['<link name="bar"/>', _revolute("grip", "bar", "arm1", 0.0, 0.0)]
    parts.append(_fixed(f"{grip_hand}_fixed", "arm1", grip_hand))
    for k in range(2, n + 1):
        joint = "shoulder" if k == 2 else f"joint{k}"
        parts += [_rod(f"arm{k}", length), _point(f"{joint}_mass", mass),
                  _fixed(f"{joint}_mass_fixed", f"arm{k - 1}", f"{joint}_mass", -length),
                  _revolute(f"{joint}_joint", f"arm{k - 1}", f"arm{k}", -length, effort)]
    parts += [_point(free_hand, mass), _fixed(f"{free_hand}_fixed", f"arm{n}", free_hand, -length)]
    if ros_style:
        parts += ['<link name="imu_link"/>', _fixed("imu_fixed", "arm1", "imu_link", -length / 2),
                  '<link name="camera_link"/>',
                  _fixed("camera_fixed", "arm2", "camera_link", -length / 3, 0.03),
                  '<transmission name="shoulder_tr"><type>transmission_interface/'
                  'SimpleTransmission</type><joint name="shoulder_joint"/>'
                  '<actuator name="shoulder_motor"><mechanicalReduction>1'
                  '</mechanicalReduction></actuator></transmission>',
                  '<gazebo><plugin name="ros_control" filename="libgazebo_ros_control.so"/>'
                  '</gazebo>']
    return f'<?xml version="1.0"?>\n<robot name="chain{n}">\n' + "\n".join(parts) + "\n</robot>\n"


_LINK1 = ('<link name="arm1"><inertial><origin xyz="0 0 -0.25"/><mass value="1"/>'
          '<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>')
_JOINTS = ('<link name="bar"/><joint name="grip" type="revolute"><parent link="bar"/>'
           '<child link="arm1"/><axis xyz="0 -1 0"/>'
           '<limit effort="0" velocity="30" lower="-31" upper="31"/></joint>'
           '<joint name="elbow" type="revolute"><parent link="arm1"/><child link="arm2"/>'
           '<origin xyz="0 0 -0.5"/><axis xyz="0 -1 0"/>'
           '<limit effort="10" velocity="30" lower="-31" upper="31"/></joint>')


def tipless_chain(com: str, *geometry: str) -> str:
    """URDF text of a two-link chain whose last link ``arm2`` ends at its joint ``elbow``.

    ``arm2`` has 1 kg at ``com`` ("x y z" [m], in its frame at the elbow) and the given
    ``<collision>``/``<visual>`` elements; the chain hangs in the x-z plane.
    """
    arm2 = (f'<link name="arm2"><inertial><origin xyz="{com}"/><mass value="1"/>'
            '<inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>'
            + "".join(geometry) + "</link>")
    return f'<robot name="tipless">{_LINK1}{arm2}{_JOINTS}</robot>'
