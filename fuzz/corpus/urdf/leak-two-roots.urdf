<?xml version="1.0"?>
<!-- SPDX-License-Identifier: Apache-2.0
     The reference paper's flexible three-link hydraulic arm (docs/model.md
     section 7) as a URDF: the same arm as unlv_three_link.yaml, in the form
     any other arm is described in (docs/robots.md). Its flexible links,
     gages and actuators are in the sidecar, unlv_three_link_urdf.yaml.
     Frames: G is.6" effort="10000" velocity="1.0"/>
  </joint>
  <!-- The rigid wrist: the end effector at phi3 - phi2 = 0. -->
  <joint name="wrist" type="fixed">
    <parent link="l3"/>
    <child link="end_effector"/>
    <origin xyz="0.900 0 0" rpy="0 0 0.0"/>
  </joint>
</rob the global frame (Y up); P the arm plane, turned about +Y
     by the yaw; each link's +x runs along it from its joint. -->
<robot name="unlv_three_link">
  <link name="G"/>
  <link name="P"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="end_effector"/>
  <joint name="yaw" type="continuous">
    <parent link="G"/>
    <child link="P"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <!-- The shoulder B, on top of the rigid base link 1. -->
  <joint name="shoulder" type="revolute">
    <parent link="P"/>
    <child link="l2"/>
    <origin xyz="0.0 0.60 0.0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="20000" velocity="1.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="l3"/>
    <child link="l3"/>
    <origin xyz="1.000 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="10000" velocity="1.0"/>
  </joint>
  <!-- The rigid wrist: the end effector at phi3 - phi2 = 0. -->
  <joint name="wrist" type="fixed">
    <parent link="l3"/>
    <child link="end_effector"/>
    <origin xyz="0.900 0 0" rpy="0 0 0.0"/>
  </joint>
</robot>
