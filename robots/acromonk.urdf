<?xml version="1.0" encoding="utf-8"?>
<!--
  AcroMonk two-link brachiator, derived for monkeybar_pin by
  scripts/derive_acromonk.py from data/simulation_models/acromonk.urdf of
  github.com/dfki-ric-underactuated-lab/acromonk (snapshot ea0b53d).

  Copyright (c) 2022, DFKI RIC Underactuated Lab. All rights reserved.
  Redistributed under the BSD 3-Clause License; see robots/LICENSE.acromonk for the
  full text, its conditions and disclaimer.

  Changes: the base_weld joint to the undeclared "world" link removed (Base, which
  carries the bars, is the root); visual and collision geometry removed (meshes not
  distributed); hook joint passive (effort 0); elbow torque limit 3 N m; massless
  frames hand1, shoulder, hand2 added. Masses, inertias and joint origins unchanged
  (numbers reformatted; the derivation checks that Pinocchio's mass matrix and bias
  forces are those of the source).
  Plane of motion: world y-z (joint axes along x), gravity -z.
-->
<robot name="acromonk">
  <link name="Base">
    <inertial>
      <origin xyz="0.0536 0.69428 -0.16917" rpy="0.0 -0.0 0.0" />
      <mass value="5.9209" />
      <inertia ixx="0.86611" ixy="3.0201e-12" ixz="-8.3865e-08" iyy="0.13388" iyz="2.0135e-12" izz="0.76254" />
    </inertial>
  </link>
  <link name="stick_2">
    <inertial>
      <origin xyz="0.0536 0.0 0.0" rpy="0.0 -0.0 0.0" />
      <mass value="0.062168" />
      <inertia ixx="4.4463e-06" ixy="-1.0251e-21" ixz="1.5345e-20" iyy="0.00084889" iyz="-2.4293e-22" izz="0.00084889" />
    </inertial>
  </link>
  <link name="hook_1">
    <inertial>
      <origin xyz="-0.0074828 0.23347 -0.020697" rpy="0.0 -0.0 0.0" />
      <mass value="1.0419" />
      <inertia ixx="0.0017085" ixy="-1.1165e-05" ixz="-5.9438e-12" iyy="0.00071761" iyz="-4.3578e-06" izz="0.0011807" />
    </inertial>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.00039594 0.091773 3.1856e-05" rpy="0.0 -0.0 0.0" />
      <mass value="0.49759" />
      <inertia ixx="0.00099182" ixy="-2.7785e-06" ixz="-1.7253e-10" iyy="0.0003858" iyz="-2.3071e-08" izz="0.00063822" />
    </inertial>
  </link>
  <link name="hook_2">
    <inertial>
      <origin xyz="0.0236 -0.035143 0.027199" rpy="0.0 -0.0 0.0" />
      <mass value="0.1009" />
      <inertia ixx="0.00014182" ixy="-1.0624e-11" ixz="5.6845e-12" iyy="3.885e-05" iyz="-4.3578e-06" izz="0.00011814" />
    </inertial>
  </link>
  <link name="IMU">
    <inertial>
      <origin xyz="0.0071635 -0.0014434 0.00087298" rpy="0.0 -0.0 0.0" />
      <mass value="0.032575" />
      <inertia ixx="1.2236e-05" ixy="-3.9023e-07" ixz="-5.1339e-07" iyy="8.4139e-06" iyz="3.5873e-07" izz="2.0142e-05" />
    </inertial>
  </link>
  <link name="stick_1">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
      <mass value="0.0" />
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0" />
    </inertial>
  </link>
  <link name="hand1" />
  <link name="shoulder" />
  <link name="hand2" />
  <joint name="stick_2" type="fixed">
    <parent link="Base" />
    <child link="stick_2" />
    <origin xyz="0.0 0.34 0.0" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 0.0 0.0" />
  </joint>
  <joint name="virtul_joint_hook_1" type="revolute">
    <parent link="Base" />
    <child link="hook_1" />
    <origin xyz="0.0 0.0 0.0" rpy="-1.5708 -0.0 0.0" />
    <axis xyz="1.0 0.0 0.0" />
    <limit effort="0.0" velocity="43.0" lower="-3.1415926" upper="3.1415926" />
  </joint>
  <joint name="joint_1" type="revolute">
    <parent link="hook_1" />
    <child link="link_2" />
    <origin xyz="0.0221 0.31401 -0.02" rpy="0.0 -0.0 0.0" />
    <axis xyz="1.0 0.0 0.0" />
    <limit effort="3.0" velocity="43.0" lower="-3.1415926" upper="3.1415926" />
  </joint>
  <joint name="virtual_joint_hook_2" type="fixed">
    <parent link="link_2" />
    <child link="hook_2" />
    <origin xyz="-0.0221 0.31401 -0.02" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 0.0 0.0" />
  </joint>
  <joint name="IMU" type="fixed">
    <parent link="link_2" />
    <child link="IMU" />
    <origin xyz="0.00959 0.15306 0.0015645" rpy="3.141592653589793 1.5707926535897934 3.141592653589793" />
    <axis xyz="0.0 0.0 0.0" />
  </joint>
  <joint name="stick_1" type="fixed">
    <parent link="Base" />
    <child link="stick_1" />
    <origin xyz="0.0 -0.34 0.0" rpy="0.0 -0.0 0.0" />
    <axis xyz="0.0 0.0 0.0" />
  </joint>
  <joint name="hand1_fixed" type="fixed">
    <parent link="hook_1" />
    <child link="hand1" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
  </joint>
  <joint name="shoulder_fixed" type="fixed">
    <parent link="hook_1" />
    <child link="shoulder" />
    <origin xyz="0.0 0.31401 -0.02" rpy="0.0 -0.0 0.0" />
  </joint>
  <joint name="hand2_fixed" type="fixed">
    <parent link="hook_2" />
    <child link="hand2" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0" />
  </joint>
</robot>
