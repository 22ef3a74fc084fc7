# SPDX-License-Identifier: Apache-2.0
# The ros2 sink: ROS 2 messages over Cyclone DDS (formats/dds/ros2_types.idl),
# with no ROS installed. Its tests need a second DDS implementation (Fast DDS)
# and live in tests/ros2.
strainflow_add_plugin(ros2 SOURCES ros2_sink.cpp LIBS strainflow::dds strainflow_estimation yaml-cpp)
strainflow_add_plugin(ros2_joints SOURCES ros2_joints.cpp LIBS strainflow::dds)
