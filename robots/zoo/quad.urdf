<?xml version="1.0"?>
<!--
  quad.urdf - a four-link brachiator: 0.25 m links of 0.3 kg, 0.05 kg hands, three
  3 N m motors, 25 rad/s.
  Generated for the robot zoo (docs/zoo.md): rods of uniform mass (inertia m l^2 / 12),
  point-mass hands, motion in the x-z plane, axes 0 -1 0, dead hang at q = 0.
-->
<robot name="quad">
  <link name="bar"/>
  <joint name="grip" type="revolute"><parent link="bar"/><child link="link1"/><origin xyz="0 0 0"/><axis xyz="0 -1 0"/><limit effort="0" velocity="25" lower="-31.4" upper="31.4"/></joint>
  <link name="link1">
    <inertial><origin xyz="0 0 -0.125"/><mass value="0.3"/><inertia ixx="0.0015625" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/></inertial>
    <visual><origin xyz="0 0 -0.125"/><geometry><cylinder radius="0.0075" length="0.25"/></geometry></visual>
  </link>
  <link name="hand1"><inertial><mass value="0.05"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="hand1_fixed" type="fixed"><parent link="link1"/><child link="hand1"/><origin xyz="0 0 0"/></joint>
  <link name="link2">
    <inertial><origin xyz="0 0 -0.125"/><mass value="0.3"/><inertia ixx="0.0015625" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/></inertial>
    <visual><origin xyz="0 0 -0.125"/><geometry><cylinder radius="0.0075" length="0.25"/></geometry></visual>
  </link>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 -0.25"/><axis xyz="0 -1 0"/><limit effort="3" velocity="25" lower="-31.4" upper="31.4"/></joint>
  <link name="link3">
    <inertial><origin xyz="0 0 -0.125"/><mass value="0.3"/><inertia ixx="0.0015625" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/></inertial>
    <visual><origin xyz="0 0 -0.125"/><geometry><cylinder radius="0.0075" length="0.25"/></geometry></visual>
  </link>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0 0 -0.25"/><axis xyz="0 -1 0"/><limit effort="3" velocity="25" lower="-31.4" upper="31.4"/></joint>
  <link name="link4">
    <inertial><origin xyz="0 0 -0.125"/><mass value="0.3"/><inertia ixx="0.0015625" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/></inertial>
    <visual><origin xyz="0 0 -0.125"/><geometry><cylinder radius="0.0075" length="0.25"/></geometry></visual>
  </link>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0 0 -0.25"/><axis xyz="0 -1 0"/><limit effort="3" velocity="25" lower="-31.4" upper="31.4"/></joint>
  <link name="hand2"><inertial><mass value="0.05"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="hand2_fixed" type="fixed"><parent link="link4"/><child link="hand2"/><origin xyz="0 0 -0.25"/></joint>
</robot>
