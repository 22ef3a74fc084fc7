# SPDX-License-Identifier: Apache-2.0
# The ros2 sink: ROS 2 messages over Cyclone DDS (formats/dds/ros2_types.idl),
# with no ROS installed. Its tests need a second DDS implementation (Fast DDS)
# and live in tests/ros2.
# strainflow_ros2_msgs: the arm's ROS 2 messages (ros2_arm.hpp), one
# definition for the ros2 sink, the mcap sink and convert (ros2_bag.hpp).
add_library(strainflow_ros2_msgs STATIC ros2_arm.cpp ros2_bag.cpp)
target_include_directories(strainflow_ros2_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(strainflow_ros2_msgs PUBLIC strainflow::dds strainflow::mcap strainflow_estimation PRIVATE yaml-cpp)
strainflow_add_plugin(ros2 SOURCES ros2_sink.cpp LIBS strainflow_ros2_msgs)
strainflow_add_plugin(ros2_joints SOURCES ros2_joints.cpp LIBS strainflow::dds strainflow::recording)
