<?xml version="1.0"?>
<!--
  trio.urdf - a three-link (arm, body, arm) brachiator: 0.6 m arms of 0.8 kg, a 0.3 m
  body of 1.5 kg, 0.1 kg hands, two 12 N m motors, 20 rad/s.
  Generated for the robot zoo (docs/zoo.md): rods of uniform mass (inertia m l^2 / 12),
  point-mass hands, motion in the x-z plane, axes 0 -1 0, dead hang at q = 0.
-->
<robot name="trio">
  <link name="bar"/>
  <joint name="grip" type="revolute"><parent link="bar"/><child link="link1"/><origin xyz="0 0 0"/><axis xyz="0 -1 0"/><limit effort="0" velocity="20" lower="-31.4" upper="31.4"/></joint>
  <link name="link1">
    <inertial><origin xyz="0 0 -0.3"/><mass value="0.8"/><inertia ixx="0.024" ixy="0" ixz="0" iyy="0.024" iyz="0" izz="0.024"/></inertial>
    <visual><origin xyz="0 0 -0.3"/><geometry><cylinder radius="0.018" length="0.6"/></geometry></visual>
  </link>
  <link name="hand1"><inertial><mass value="0.1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="hand1_fixed" type="fixed"><parent link="link1"/><child link="hand1"/><origin xyz="0 0 0"/></joint>
  <link name="link2">
    <inertial><origin xyz="0 0 -0.15"/><mass value="1.5"/><inertia ixx="0.01125" ixy="0" ixz="0" iyy="0.01125" iyz="0" izz="0.01125"/></inertial>
    <visual><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.009" length="0.3"/></geometry></visual>
  </link>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 -0.6"/><axis xyz="0 -1 0"/><limit effort="12" velocity="20" lower="-31.4" upper="31.4"/></joint>
  <link name="link3">
    <inertial><origin xyz="0 0 -0.3"/><mass value="0.8"/><inertia ixx="0.024" ixy="0" ixz="0" iyy="0.024" iyz="0" izz="0.024"/></inertial>
    <visual><origin xyz="0 0 -0.3"/><geometry><cylinder radius="0.018" length="0.6"/></geometry></visual>
  </link>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0 0 -0.3"/><axis xyz="0 -1 0"/><limit effort="12" velocity="20" lower="-31.4" upper="31.4"/></joint>
  <link name="hand2"><inertial><mass value="0.1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="hand2_fixed" type="fixed"><parent link="link3"/><child link="hand2"/><origin xyz="0 0 -0.6"/></joint>
</robot>
