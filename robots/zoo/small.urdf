<?xml version="1.0"?>
<!--
  small.urdf - a two-link brachiator at a third of the paper's scale: 0.3 m arms of
  0.4 kg, 0.15 kg hands, a 3 N m shoulder, 20 rad/s.
  Generated for the robot zoo (docs/zoo.md): rods of uniform mass (inertia m l^2 / 12),
  point-mass hands, motion in the x-z plane, axes 0 -1 0, dead hang at q = 0.
-->
<robot name="small">
  <link name="bar"/>
  <joint name="grip" type="revolute"><parent link="bar"/><child link="link1"/><origin xyz="0 0 0"/><axis xyz="0 -1 0"/><limit effort="0" velocity="20" lower="-31.4" upper="31.4"/></joint>
  <link name="link1">
    <inertial><origin xyz="0 0 -0.15"/><mass value="0.4"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.009" length="0.3"/></geometry></visual>
  </link>
  <link name="hand1"><inertial><mass value="0.15"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="hand1_fixed" type="fixed"><parent link="link1"/><child link="hand1"/><origin xyz="0 0 0"/></joint>
  <link name="link2">
    <inertial><origin xyz="0 0 -0.15"/><mass value="0.4"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.009" length="0.3"/></geometry></visual>
  </link>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 -0.3"/><axis xyz="0 -1 0"/><limit effort="3" velocity="20" lower="-31.4" upper="31.4"/></joint>
  <link name="hand2"><inertial><mass value="0.15"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="hand2_fixed" type="fixed"><parent link="link2"/><child link="hand2"/><origin xyz="0 0 -0.3"/></joint>
</robot>
