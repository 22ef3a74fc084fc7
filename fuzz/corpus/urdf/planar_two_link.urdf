<?xml version="1.0"?>
<!-- SPDX-License-Identifier: Apache-2.0
     A planar arm of two flexible aluminium links on a bench, moving in the
     horizontal plane: shoulder and elbow about +Z (docs/robots.md). Its
     gages are in the sidecar, planar_two_link.yaml. -->
<robot name="planar_two_link">
  <link name="bench"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="bench"/>
    <child link="upper"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/>
    <child link="fore"/>
    <origin xyz="0.60 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="2"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="fore"/>
    <child link="tool"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
  </joint>
</robot>
