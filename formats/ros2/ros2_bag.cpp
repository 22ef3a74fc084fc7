// SPDX-License-Identifier: Apache-2.0
#include "ros2_bag.hpp"

#include <dds/ddsi/ddsi_cdrstream.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>

namespace sf::ros2 {

namespace {

// Each type's own .msg definition (ROS 2 Humble's, comments left out; the
// fields in the order of formats/dds/ros2_types.idl) and the types it uses.
struct Definition {
  const char* text;
  std::vector<const char*> uses;
};

const std::map<std::string, Definition>& definitions() {
  static const std::map<std::string, Definition> d = {
      {"builtin_interfaces/Time", {"int32 sec\nuint32 nanosec\n", {}}},
      {"builtin_interfaces/Duration", {"int32 sec\nuint32 nanosec\n", {}}},
      {"std_msgs/Header", {"builtin_interfaces/Time stamp\nstring frame_id\n", {"builtin_interfaces/Time"}}},
      {"std_msgs/ColorRGBA", {"float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n", {}}},
      {"geometry_msgs/Point", {"float64 x\nfloat64 y\nfloat64 z\n", {}}},
      {"geometry_msgs/Vector3", {"float64 x\nfloat64 y\nfloat64 z\n", {}}},
      {"geometry_msgs/Quaternion", {"float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n", {}}},
      {"geometry_msgs/Pose",
       {"Point position\nQuaternion orientation\n", {"geometry_msgs/Point", "geometry_msgs/Quaternion"}}},
      {"geometry_msgs/PoseStamped", {"std_msgs/Header header\nPose pose\n", {"std_msgs/Header", "geometry_msgs/Pose"}}},
      {"geometry_msgs/Vector3Stamped",
       {"std_msgs/Header header\nVector3 vector\n", {"std_msgs/Header", "geometry_msgs/Vector3"}}},
      {"geometry_msgs/Transform",
       {"Vector3 translation\nQuaternion rotation\n", {"geometry_msgs/Vector3", "geometry_msgs/Quaternion"}}},
      {"geometry_msgs/TransformStamped",
       {"std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
        {"std_msgs/Header", "geometry_msgs/Transform"}}},
      {"sensor_msgs/JointState",
       {"std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        {"std_msgs/Header"}}},
      {"tf2_msgs/TFMessage", {"geometry_msgs/TransformStamped[] transforms\n", {"geometry_msgs/TransformStamped"}}},
      {"visualization_msgs/Marker",
       {"int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\n"
        "int32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\n"
        "int32 TRIANGLE_LIST=11\n\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n"
        "geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\n"
        "bool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring text\n"
        "string mesh_resource\nbool mesh_use_embedded_materials\n",
        {"std_msgs/Header", "geometry_msgs/Pose", "geometry_msgs/Vector3", "std_msgs/ColorRGBA",
         "builtin_interfaces/Duration", "geometry_msgs/Point"}}},
      {"visualization_msgs/MarkerArray", {"Marker[] markers\n", {"visualization_msgs/Marker"}}},
      {"diagnostic_msgs/KeyValue", {"string key\nstring value\n", {}}},
      {"diagnostic_msgs/DiagnosticStatus",
       {"byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\n\nbyte level\nstring name\nstring message\n"
        "string hardware_id\nKeyValue[] values\n",
        {"diagnostic_msgs/KeyValue"}}},
      {"diagnostic_msgs/DiagnosticArray",
       {"std_msgs/Header header\nDiagnosticStatus[] status\n",
        {"std_msgs/Header", "diagnostic_msgs/DiagnosticStatus"}}},
  };
  return d;
}

}  // namespace

std::string ros2msg_text(const std::string& type) {
  // "pkg/msg/Name" -> "pkg/Name", the form dependencies are named in.
  const size_t m = type.find("/msg/");
  if (m == std::string::npos) throw std::out_of_range("not a ROS 2 message type: '" + type + "'");
  const std::string root = type.substr(0, m) + type.substr(m + 4);
  const auto& d = definitions();
  std::string out = d.at(root).text;
  // Every type used, at any depth, once, in the order first met.
  std::vector<std::string> order;
  std::set<std::string> seen = {root};
  std::vector<std::string> todo(d.at(root).uses.begin(), d.at(root).uses.end());
  for (size_t k = 0; k < todo.size(); ++k) {
    if (!seen.insert(todo[k]).second) continue;
    order.push_back(todo[k]);
    for (const char* u : d.at(todo[k]).uses) todo.emplace_back(u);
  }
  for (const auto& t : order) out += std::string(80, '=') + "\nMSG: " + t + "\n" + d.at(t).text;
  return out;
}

ArmBag::ArmBag(mcap::ScanWriter& w, ArmMessages* arm, const std::string& ns, bool diagnostics)
    : w_(w), arm_(arm), has_diag_(diagnostics), diagnostics_(ns) {
  os_ = new dds_ostreamLE_t;
  dds_ostreamLE_init(os_, 0, 1);  // XCDR1 (CDR_ENC_VERSION_1), as rmw writes it
  const TopicNames t(ns);
  if (arm_) {
    pose_ = add(t.pose, "geometry_msgs/msg/PoseStamped", &geometry_msgs_msg_dds__PoseStamped__desc, kDepth);
    defl_ = add(t.deflection, "geometry_msgs/msg/Vector3Stamped", &geometry_msgs_msg_dds__Vector3Stamped__desc, kDepth);
    joints_ = add(t.joints, "sensor_msgs/msg/JointState", &sensor_msgs_msg_dds__JointState__desc, kDepth);
    tf_ = add(t.tf, "tf2_msgs/msg/TFMessage", &tf2_msgs_msg_dds__TFMessage__desc, kTfDepth);
    markers_ =
        add(t.markers, "visualization_msgs/msg/MarkerArray", &visualization_msgs_msg_dds__MarkerArray__desc, kDepth);
  }
  if (has_diag_)
    diag_ = add(t.diagnostics, "diagnostic_msgs/msg/DiagnosticArray", &diagnostic_msgs_msg_dds__DiagnosticArray__desc,
                kDepth);
}

ArmBag::~ArmBag() {
  dds_ostreamLE_fini(os_);
  delete os_;
}

ArmBag::Topic ArmBag::add(const std::string& name, const std::string& type, const dds_topic_descriptor_t* desc,
                          int depth) {
  Topic t;
  t.channel = w_.add_topic("/" + name, type, ros2msg_text(type), mcap::qos_profiles_yaml(true, depth));
  t.desc = desc;
  return t;
}

void ArmBag::put(Topic& t, const void* sample, uint64_t log_time, uint64_t publish) {
  os_->x.m_index = 0;
  dds_stream_writeLE(os_, static_cast<const char*>(sample), t.desc->m_ops);
  static constexpr char kCdrLe[4] = {0x00, 0x01, 0x00, 0x00};  // the encapsulation: plain CDR, little-endian
  buf_.assign(kCdrLe, 4);
  buf_.append(reinterpret_cast<const char*>(os_->x.m_buffer), os_->x.m_index);
  w_.writer().write(t.channel, t.sequence++, log_time, publish, buf_.data(), buf_.size());
}

void ArmBag::scan(const double* v, int64_t stamp_ns, uint64_t publish) {
  if (!arm_) return;
  arm_->scan(v, stamp_ns);
  const uint64_t log = stamp_ns > 0 ? static_cast<uint64_t>(stamp_ns) : 0;
  put(pose_, &arm_->pose(), log, publish);
  put(defl_, &arm_->deflection(), log, publish);
  put(joints_, &arm_->joint_state(), log, publish);
  put(tf_, &arm_->tf(), log, publish);
  put(markers_, &arm_->markers(), log, publish);
}

void ArmBag::diagnostics(const std::vector<sf_node_stats>& nodes, int64_t stamp_ns) {
  if (!has_diag_) return;
  const uint64_t t = stamp_ns > 0 ? static_cast<uint64_t>(stamp_ns) : 0;
  put(diag_, &diagnostics_.of(nodes, stamp_ns), t, t);
}

std::string ArmRows::missing(const ArmMessages& arm, const std::vector<std::string>& channels) {
  for (const auto& n : arm.inputs())
    if (std::find(channels.begin(), channels.end(), n) == channels.end()) return n;
  return "";
}

ArmRows::ArmRows(const ArmMessages& arm, const std::vector<std::string>& channels, double rate_hz)
    : rate_(Rate::of_hz(rate_hz)) {
  for (const auto& n : arm.inputs())
    cols_.push_back(static_cast<size_t>(std::find(channels.begin(), channels.end(), n) - channels.begin()));
  v_.resize(cols_.size());
}

void ArmRows::write(ArmBag& bag, const rec::BlockData& b, int64_t mono_to_epoch_ns, uint64_t publish) {
  for (uint32_t i = 0; i < b.n; ++i) {
    if (!rate_.due(b.t_ns[i])) continue;
    const double* row = b.samples.data() + static_cast<size_t>(i) * b.channels;
    for (size_t k = 0; k < cols_.size(); ++k) v_[k] = row[cols_[k]];
    bag.scan(v_.data(), b.t_ns[i] + mono_to_epoch_ns, publish);
  }
}

}  // namespace sf::ros2
