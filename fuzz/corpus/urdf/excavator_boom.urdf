<?xml version="1.0"?>
<!-- SPDX-License-Identifier: Apache-2.0
     A small excavator-style manipulator (docs/robots.md): a swing about +Z,
     then boom, stick and bucket about +Y, and a camera mast on the cab the
     chain to the bucket's tip leaves out. The boom and the stick are
     flexible steel box sections; their gages and cylinders are in the
     sidecar, excavator_boom.yaml. -->
<robot name="excavator_boom">
  <link name="track"/>
  <link name="cab"/>
  <link name="boom"/>
  <link name="stick"/>
  <link name="bucket"/>
  <link name="bucket_tip"/>
  <link name="mast"/>
  <joint name="swing" type="continuous">
    <parent link="track"/>
    <child link="cab"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <!-- The boom foot, ahead of the swing axis; the boom rises at rest. -->
  <joint name="boom" type="revolute">
    <parent link="cab"/>
    <child link="boom"/>
    <origin xyz="0.25 0 0.30" rpy="0 -0.6 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.5" upper="1.2" effort="80000" velocity="0.5"/>
  </joint>
  <joint name="stick" type="revolute">
    <parent link="boom"/>
    <child link="stick"/>
    <origin xyz="2.20 0 0" rpy="0 1.9 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="1.0" effort="50000" velocity="0.6"/>
  </joint>
  <joint name="bucket" type="revolute">
    <parent link="stick"/>
    <child link="bucket"/>
    <origin xyz="1.30 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="1.5" effort="20000" velocity="1.0"/>
  </joint>
  <joint name="bucket_teeth" type="fixed">
    <parent link="bucket"/>
    <child link="bucket_tip"/>
    <origin xyz="0.40 0 -0.10" rpy="0 0 0"/>
  </joint>
  <joint name="mast_mount" type="fixed">
    <parent link="cab"/>
    <child link="mast"/>
    <origin xyz="-0.4 0.3 1.2" rpy="0 0 0"/>
  </joint>
</robot>
