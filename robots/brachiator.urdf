<?xml version="1.0"?>
<!--
  brachiator.urdf - nominal two-link brachiating ("monkey bar") robot.

  Conventions (see docs/conventions.md):
  * Root link `bar` is the bar held by hand 1; it is welded to the world and
    carries no inertia.
  * Motion is in the world x-z plane, gravity is -z. Every joint axis is
    0 -1 0, so a positive angle swings a hanging hand toward +x.
  * Dead hang = all joint angles zero: both arms hang straight down (-z).
  * q = [theta1, theta2]: theta1 = `grip`, absolute angle of arm 1 from the
    downward vertical; theta2 = `shoulder_joint`, angle of arm 2 relative
    to arm 1.
  * Passive joints have <limit effort="0">; actuated joints have effort > 0,
    which is their torque limit [N m].
  * Masses: 1 kg gripper at each hand (`hand1` sits on the grip axis), 1 kg
    point mass at the shoulder; each arm is a massless rod with a rotational
    inertia of 0.2 kg m^2 (the arm links carry mass 0 and ixx=iyy=izz=0.2).
  * Arm length 1 m each (reach 2 m).
  * Shoulder torque limit 25 N m: the paper's traverses plan without saturating
    it (at 15 N m the swing-up became bang-bang).
-->
<robot name="brachiator">
  <material name="bar_grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <material name="arm1_blue"><color rgba="0.2 0.4 0.9 1"/></material>
  <material name="arm2_orange"><color rgba="0.95 0.55 0.1 1"/></material>
  <material name="mass_dark"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="hand_red"><color rgba="0.85 0.15 0.15 1"/></material>

  <link name="bar"/>

  <joint name="grip" type="revolute">
    <parent link="bar"/>
    <child link="arm1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="0" velocity="30" lower="-31.4" upper="31.4"/>
  </joint>

  <link name="arm1">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="1"/></geometry>
      <material name="arm1_blue"/>
    </visual>
  </link>

  <joint name="hand1_fixed" type="fixed">
    <parent link="arm1"/>
    <child link="hand1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="hand1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="hand_red"/>
    </visual>
  </link>

  <joint name="shoulder_fixed" type="fixed">
    <parent link="arm1"/>
    <child link="shoulder"/>
    <origin xyz="0 0 -1" rpy="0 0 0"/>
  </joint>

  <link name="shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="mass_dark"/>
    </visual>
  </link>

  <joint name="shoulder_joint" type="revolute">
    <parent link="arm1"/>
    <child link="arm2"/>
    <origin xyz="0 0 -1" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="25" velocity="30" lower="-31.4" upper="31.4"/>
  </joint>

  <link name="arm2">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="1"/></geometry>
      <material name="arm2_orange"/>
    </visual>
  </link>

  <joint name="hand2_fixed" type="fixed">
    <parent link="arm2"/>
    <child link="hand2"/>
    <origin xyz="0 0 -1" rpy="0 0 0"/>
  </joint>

  <link name="hand2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="hand_red"/>
    </visual>
  </link>
</robot>
