<?xml version="1.0"?>
<!-- SPDX-License-Identifier: Apache-2.0
     A small excavator-style manipulator (docs/robots.md): a swing about +Z,
    <?xmle yaw; eachlink name="PÞÐÁõ  <link name="l1"/>
name_link">
  <link name="G"/ !  gagrm plane, turned about +Y
     by, turned about +Y
     by the yaw; each link's +x runs alongÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕÕ then boom, stick and bucket about +Y, and a camera mast on the cab thet. The boom and the stick are
     flexible steel box sections; thein the
     sidecar, excavator_boom.yaml. -->
<robot ndme="exãavator_boom">
  <link name="track"/>
  <link name="cabÕÕÕÕÕÕÕÕÕÕÕÕÕÕ"/>
  <link ÕÕÕÕÕÕÕÕÕnaÕme="bÕ