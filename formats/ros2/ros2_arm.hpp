// SPDX-License-Identifier: Apache-2.0
// The arm as ROS 2 messages: one definition of each, for the ros2 sink
// (on the DDS wire) and for MCAP bags (ros2_bag.hpp, the mcap sink and
// convert). The messages are the C types of formats/dds/ros2_types.idl;
// names, frames and shapes as docs/dds-and-ros2.md gives them:
//   <ns>/ee_pose        geometry_msgs/PoseStamped        EECP, orientation Exp(rotation vector)
//   <ns>/ee_deflection  geometry_msgs/Vector3Stamped     EECP deflection
//   <ns>/joint_states   sensor_msgs/JointState           the moving joints
//   tf                  tf2_msgs/TFMessage               world -> ... -> eecp (ros2_frames.hpp)
//   <ns>/arm_markers    visualization_msgs/MarkerArray   the deflected links as line strips
//   diagnostics         diagnostic_msgs/DiagnosticArray  the per-node statistics
// Every arm in its base link's frame, through its URDF links.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/arm.hpp>
#include <strainflow/channels.hpp>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "ros2_frames.hpp"
#include "ros2_names.hpp"
#include "ros2_types.h"

namespace sf::ros2 {

using Time = builtin_interfaces_msg_dds__Time_;
Time to_time(int64_t ns);

// One sample per period (every one for period 0), evenly in time.
struct Rate {
  int64_t period_ns = 0, next = INT64_MIN;
  static Rate of_hz(double hz) { return Rate{hz > 0 ? static_cast<int64_t>(1e9 / hz) : 0, INT64_MIN}; }
  bool due(int64_t t) {
    if (period_ns == 0) return true;
    if (next != INT64_MIN && t < next) return false;
    next = (next == INT64_MIN || t - next > period_ns) ? t + period_ns : next + period_ns;
    return true;
  }
};

// The topics' names under a namespace, without DDS's "rt/" or ROS's "/".
struct TopicNames {
  std::string pose, deflection, joints, markers, tf = "tf", diagnostics = "diagnostics";
  explicit TopicNames(const std::string& ns);
};

// ROS 2's defaults as the ros2 sink offers them: keep last 10, tf 100.
inline constexpr int kDepth = 10, kTfDepth = 100;

class ArmMessages {
 public:
  // The frames' names are the robot's (sf::world_frame, sf::eecp_frame).
  // Refused (std::invalid_argument): links that make no tf tree.
  ArmMessages(const sf_robot& robot, const std::string& ns);
  ArmMessages(const ArmMessages&) = delete;  // the messages point into it
  ArmMessages& operator=(const ArmMessages&) = delete;

  // The channels a scan's messages are made of, in the order scan() takes
  // their values: the EECP's x .. rz, the joints, each flexible link's tips.
  const std::vector<std::string>& inputs() const { return inputs_; }
  // One scan's values (inputs() order), stamped (ns on the caller's clock).
  void scan(const double* v, int64_t stamp_ns);
  // That scan's messages (valid until the next scan()).
  const geometry_msgs_msg_dds__PoseStamped_& pose();
  const geometry_msgs_msg_dds__Vector3Stamped_& deflection();
  const sensor_msgs_msg_dds__JointState_& joint_state();
  const tf2_msgs_msg_dds__TFMessage_& tf();
  const visualization_msgs_msg_dds__MarkerArray_& markers();

 private:
  void prepare();
  sf_robot robot_abi_;
  std::unique_ptr<AnyArmTf> any_;
  std::string pose_frame_;
  std::vector<std::string> inputs_, joint_names_, marker_frames_;
  std::string marker_ns_;
  std::vector<double> v_, q_;
  std::vector<std::array<double, sf::channels::kTipQuantities>> tips_;
  Time stamp_{};
  char empty_[1] = {0};
  std::vector<char*> names_;
  std::vector<AnyArmTf::Edge> edges_;
  std::vector<Transform> transforms_;
  std::vector<geometry_msgs_msg_dds__TransformStamped_> tfs_;
  std::vector<visualization_msgs_msg_dds__Marker_> markers_v_;
  std::vector<std::vector<geometry_msgs_msg_dds__Point_>> points_;
  geometry_msgs_msg_dds__PoseStamped_ pose_{};
  geometry_msgs_msg_dds__Vector3Stamped_ defl_{};
  sensor_msgs_msg_dds__JointState_ js_{};
  tf2_msgs_msg_dds__TFMessage_ tf_{};
  visualization_msgs_msg_dds__MarkerArray_ ma_{};
};

// The run's per-node statistics as one DiagnosticArray (OK, or WARN for a
// node that dropped or lost scans).
class Diagnostics {
 public:
  explicit Diagnostics(std::string ns) : ns_(std::move(ns)) {}
  const diagnostic_msgs_msg_dds__DiagnosticArray_& of(const std::vector<sf_node_stats>& nodes, int64_t stamp_ns);

 private:
  std::string ns_;
  char empty_[1] = {0};
  std::vector<NodeDiagnostic> diag_;
  std::vector<diagnostic_msgs_msg_dds__DiagnosticStatus_> status_;
  diagnostic_msgs_msg_dds__DiagnosticArray_ a_{};
};

}  // namespace sf::ros2
