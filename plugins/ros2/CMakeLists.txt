# SPDX-License-Identifier: Apache-2.0
# The ros2 sink: ROS 2 messages over Cyclone DDS (formats/dds/ros2_types.idl),
# with no ROS installed, built by formats/ros2 (strainflow_ros2_msgs). Its
# tests need a second DDS implementation (Fast DDS) and live in tests/fastdds.
strainflow_add_plugin(ros2 SOURCES ros2_sink.cpp LIBS strainflow_ros2_msgs)
strainflow_add_plugin(ros2_joints SOURCES ros2_joints.cpp LIBS strainflow::dds strainflow::recording)
