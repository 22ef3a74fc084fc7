// SPDX-License-Identifier: Apache-2.0
#include "ros2_arm.hpp"

#include <utility>

namespace sf::ros2 {

namespace ch = sf::channels;

Time to_time(int64_t ns) {
  int64_t s = ns / 1'000'000'000, r = ns % 1'000'000'000;
  if (r < 0) --s, r += 1'000'000'000;
  return Time{static_cast<int32_t>(s), static_cast<uint32_t>(r)};
}

TopicNames::TopicNames(const std::string& ns) {
  const std::string pre = ns.empty() ? "" : ns + "/";
  pose = pre + "ee_pose";
  deflection = pre + "ee_deflection";
  joints = pre + "joint_states";
  markers = pre + "arm_markers";
}

ArmMessages::ArmMessages(const sf_robot& robot, const std::string& ns)
    : robot_abi_(robot), marker_ns_(ns.empty() ? "strainflow" : ns) {
  // Its links' names must make a tf tree (the host checked the frames'
  // names when it loaded the robot file).
  any_ = std::make_unique<AnyArmTf>(robot, sf::world_frame(robot), sf::eecp_frame(robot));
  pose_frame_ = robot.base_link;  // what ee_pose is in: the chain's frame
  for (const sf_joint* j : sf::joints(robot))
    if (sf::channelled(robot, *j)) joint_names_.push_back(j->name);
  inputs_ = ch::eecp_outputs();
  for (auto& c : sf::joint_channels(robot)) inputs_.push_back(c);
  for (auto& c : ch::all_tips(robot)) inputs_.push_back(c);
  prepare();
}

void ArmMessages::prepare() {
  v_.assign(inputs_.size(), 0.0);
  for (const auto& n : joint_names_) names_.push_back(const_cast<char*>(n.c_str()));
  q_.assign(joint_names_.size(), 0.0);
  tips_.assign(static_cast<size_t>(ch::flexible_count(robot_abi_)), {});
  edges_ = any_->edges();
  tfs_.assign(edges_.size(), geometry_msgs_msg_dds__TransformStamped_{});
  for (size_t k = 0; k < edges_.size(); ++k) {
    tfs_[k].header.frame_id = const_cast<char*>(edges_[k].parent.c_str());
    tfs_[k].child_frame_id = const_cast<char*>(edges_[k].child.c_str());
  }
  // A marker per flexible link, in the link's own frame.
  for (int l = 0; l < ch::flexible_count(robot_abi_); ++l)
    marker_frames_.push_back(sf_robot_flexible(&robot_abi_, static_cast<uint32_t>(l))->link);
  const size_t nf = marker_frames_.size();
  markers_v_.assign(nf, visualization_msgs_msg_dds__Marker_{});
  points_.assign(nf, std::vector<geometry_msgs_msg_dds__Point_>(kLinkSegments + 1));
  for (size_t l = 0; l < nf; ++l) {
    auto& m = markers_v_[l];
    m.header.frame_id = const_cast<char*>(marker_frames_[l].c_str());
    m.ns = const_cast<char*>(marker_ns_.c_str());
    m.id = static_cast<int32_t>(l) + 2;
    m.type = 4;    // LINE_STRIP
    m.action = 0;  // ADD
    // The points run along the beam, in its frame: the marker's pose turns
    // them into the link's.
    const Eigen::Quaterniond bq(
        sf::est::beam_matrix(robot_abi_, *sf_robot_flexible(&robot_abi_, static_cast<uint32_t>(l))));
    m.pose.orientation = {bq.x(), bq.y(), bq.z(), bq.w()};
    m.scale.x = 0.02;  // line width, m
    m.color = std_msgs_msg_dds__ColorRGBA_{0.15f, 0.45f, 0.9f, 1.0f};
    m.frame_locked = true;
    m.text = empty_;
    m.mesh_resource = empty_;
    m.points = {static_cast<uint32_t>(points_[l].size()), static_cast<uint32_t>(points_[l].size()), points_[l].data(),
                false};
  }
  pose_.header.frame_id = const_cast<char*>(pose_frame_.c_str());
  defl_.header.frame_id = pose_.header.frame_id;
  js_.header.frame_id = empty_;
  const auto nq = static_cast<uint32_t>(q_.size());
  js_.name = {nq, nq, names_.data(), false};
  js_.position = {nq, nq, q_.data(), false};
  tf_.transforms = {static_cast<uint32_t>(tfs_.size()), static_cast<uint32_t>(tfs_.size()), tfs_.data(), false};
  ma_.markers = {static_cast<uint32_t>(markers_v_.size()), static_cast<uint32_t>(markers_v_.size()), markers_v_.data(),
                 false};
}

void ArmMessages::scan(const double* v, int64_t stamp_ns) {
  v_.assign(v, v + inputs_.size());
  stamp_ = to_time(stamp_ns);
  const size_t joints_at = ch::kEecpOutputs, tips_at = joints_at + q_.size();
  for (size_t k = 0; k < q_.size(); ++k) q_[k] = v_[joints_at + k];
  for (size_t f = 0; f < tips_.size(); ++f)
    for (int k = 0; k < ch::kTipQuantities; ++k) tips_[f][k] = v_[tips_at + ch::kTipQuantities * f + k];
}

const geometry_msgs_msg_dds__PoseStamped_& ArmMessages::pose() {
  pose_.header.stamp = stamp_;
  pose_.pose.position = {v_[0], v_[1], v_[2]};
  const size_t r = 3 * ch::kRotation;
  const Eigen::Quaterniond q = quaternion_of(v_[r], v_[r + 1], v_[r + 2]);
  pose_.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
  return pose_;
}

const geometry_msgs_msg_dds__Vector3Stamped_& ArmMessages::deflection() {
  defl_.header.stamp = stamp_;
  const size_t d = 3 * ch::kDeflection;
  defl_.vector = {v_[d], v_[d + 1], v_[d + 2]};
  return defl_;
}

const sensor_msgs_msg_dds__JointState_& ArmMessages::joint_state() {
  js_.header.stamp = stamp_;
  return js_;
}

const tf2_msgs_msg_dds__TFMessage_& ArmMessages::tf() {
  any_->transforms(q_.data(), tips_.data(), transforms_);
  for (size_t k = 0; k < transforms_.size(); ++k) {
    const Transform& t = transforms_[k];
    tfs_[k].header.stamp = stamp_;
    tfs_[k].transform.translation = {t.t.x(), t.t.y(), t.t.z()};
    tfs_[k].transform.rotation = {t.q.x(), t.q.y(), t.q.z(), t.q.w()};
  }
  return tf_;
}

const visualization_msgs_msg_dds__MarkerArray_& ArmMessages::markers() {
  for (size_t l = 0; l < markers_v_.size(); ++l) {
    const auto shape = link_shape(tips_[l], ch::link_geometry(robot_abi_, static_cast<int>(l)).length);
    for (size_t j = 0; j < shape.size(); ++j) points_[l][j] = {shape[j].x(), shape[j].y(), shape[j].z()};
    markers_v_[l].header.stamp = stamp_;
  }
  return ma_;
}

const diagnostic_msgs_msg_dds__DiagnosticArray_& Diagnostics::of(const std::vector<sf_node_stats>& nodes,
                                                                 int64_t stamp_ns) {
  diag_.resize(nodes.size());
  status_.resize(nodes.size());
  for (size_t k = 0; k < nodes.size(); ++k) {
    diag_[k].fill(nodes[k], ns_);
    status_[k] = diag_[k].status();
  }
  a_.header.stamp = to_time(stamp_ns);
  a_.header.frame_id = empty_;
  a_.status = {static_cast<uint32_t>(status_.size()), static_cast<uint32_t>(status_.size()), status_.data(), false};
  return a_;
}

}  // namespace sf::ros2
