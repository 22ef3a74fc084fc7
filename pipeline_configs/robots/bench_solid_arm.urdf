<?xml version="1.0"?>
<!-- SPDX-License-Identifier: Apache-2.0
     A bench arm of solid aluminium bars, written the way Franka's and
     KUKA's published URDFs run their links: along each frame's -y. A yaw
     on a rigid column, two pitch joints about x, a rigid hand with its own
     mass at the wrist. The two bars are flexible in bench_solid_arm.yaml;
     at zero joint angles the arm reaches out horizontally along the base's
     -y, the second bar's joint 20 mm above the first bar's axis. -->
<robot name="bench_solid_arm">
  <link name="bench"/>
  <joint name="yaw" type="revolute">
    <parent link="bench"/>
    <child link="column"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="2.0"/>
  </joint>
  <link name="column">
    <inertial><mass value="2.5"/><origin xyz="0 0 0.12"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="pitch_1" type="revolute">
    <parent link="column"/>
    <child link="bar_1"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.76" upper="1.76" effort="40" velocity="2.0"/>
  </joint>
  <link name="bar_1">
    <inertial><mass value="0.9"/><origin xyz="0 -0.25 0"/><inertia ixx="0.019" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.019"/></inertial>
  </link>
  <joint name="pitch_2" type="revolute">
    <parent link="bar_1"/>
    <child link="bar_2"/>
    <origin xyz="0 -0.50 0.02" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.6" upper="2.6" effort="20" velocity="2.5"/>
  </joint>
  <link name="bar_2"/>
  <joint name="wrist" type="fixed">
    <parent link="bar_2"/>
    <child link="hand"/>
    <origin xyz="0 -0.40 0" rpy="0 0 0"/>
  </joint>
  <link name="hand">
    <inertial><mass value="1.2"/><origin xyz="0.01 -0.05 0"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
</robot>
