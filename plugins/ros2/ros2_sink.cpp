// SPDX-License-Identifier: Apache-2.0
// ros2 sink: the estimate as standard ROS 2 messages on the DDS wire, with
// no ROS installed (issue 13). ROS 2's conventions: topics rt/<namespace>/
// <name>, type names <pkg>::msg::dds_::<Type>_ (formats/dds/ros2_types.idl),
// ROS 2's default QoS (reliable, volatile, keep last 10), XCDR1 as rmw
// writes it, header stamps from the acquisition time on the Unix epoch,
// frame ids from the robot file's `frames:`.
//   rt/<ns>/ee_pose        geometry_msgs/PoseStamped    EECP in G, orientation Exp(rotation vector)
//   rt/<ns>/ee_deflection  geometry_msgs/Vector3Stamped EECP deflection in G
//   rt/<ns>/joint_states   sensor_msgs/JointState       yaw, shoulder, elbow
//   rt/tf                  tf2_msgs/TFMessage           world -> G -> base -> link2 -> ... -> eecp
//   rt/<ns>/arm_markers    visualization_msgs/MarkerArray  the deflected links as line strips
//   rt/diagnostics         diagnostic_msgs/DiagnosticArray the per-node statistics
// Any other arm (docs/robots.md): the same in its base link's frame, its
// URDF joints' names, and tf through its URDF links (ros2_frames.hpp).
// Writes never wait longer than max_block_ms; a sample not delivered in
// that time is counted and reported at stop.
#include <dds/dds.h>
#include <yaml-cpp/yaml.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "dds_common.hpp"
#include "ros2_frames.hpp"
#include "ros2_names.hpp"
#include "ros2_types.h"

namespace {

namespace ch = sf::channels;

constexpr sf_param_desc kParams[] = {
    sf::param_string("namespace", "strainflow", "ROS 2 namespace of the arm's topics (rt/<namespace>/ee_pose, ...)"),
    sf::param_int("domain", "", "0", 0, 230, "DDS domain id (ROS_DOMAIN_ID)"),
    sf::param_enum("reliability", "reliable|best_effort", "reliable", "ROS 2's default is reliable"),
    sf::param_int("depth", "samples", "10", 1, 1000000, "history depth (keep last; ROS 2's default is 10)"),
    sf::param_double("rate_hz", "Hz", "0", 0, 1e6, "ee_pose, ee_deflection, joint_states: samples/s (0: every scan)"),
    sf::param_double("tf_rate_hz", "Hz", "30", 0, 1e6, "tf and arm_markers: samples/s (0: every scan)"),
    sf::param_double("diagnostics_hz", "Hz", "1", 0, 100, "diagnostics: samples/s (0: none)"),
    sf::param_bool("tf", "true", "publish rt/tf"),
    sf::param_bool("markers", "true", "publish rt/<namespace>/arm_markers"),
    sf::param_enum("stamp", "epoch|monotonic", "epoch",
                   "header stamps: acquisition time on the Unix epoch (ROS time), or the raw CLOCK_MONOTONIC"),
    sf::param_double("max_block_ms", "ms", "100", 0, 60000, "reliable: longest a write waits for readers"),
    sf::param_int("wait_readers", "", "0", 0, 1000, "at start, wait for this many matched ee_pose readers"),
    sf::param_double("wait_ms", "ms", "5000", 0, 600000, "how long start waits for them"),
};

using Time = builtin_interfaces_msg_dds__Time_;

// A writer on one ROS 2 topic.
struct Writer {
  dds_entity_t w = 0;
  std::string topic;
};

class Ros2Sink : public sf::Node {
 public:
  static constexpr const char* kHints = "io";  // writes files or sockets: a thread of its own under threads: auto

 public:
  Ros2Sink(const sf::Params& p, const sf_robot& robot) : robot_abi_(robot) {
    paper_ = sf::paper_arm_of(robot, robot_).empty();
    // Any other arm: its links' names must make a tf tree (checked again
    // at bind with the robot file's world and eecp frame names).
    if (!paper_)
      any_ = std::make_unique<sf::ros2::AnyArmTf>(robot, ch::kFrameDefaults[ch::kFrameWorld],
                                                  ch::kFrameDefaults[ch::kFrameEecp]);
    ns_ = p.str("namespace");
    if (const std::string why = sf::ros2::namespace_error(ns_); !why.empty()) throw sf::ParamError("namespace", why);
    domain_ = static_cast<uint32_t>(p.integer("domain"));
    reliable_ = p.str("reliability") == "reliable";
    depth_ = static_cast<int32_t>(p.integer("depth"));
    period_ns_ = period(p.num("rate_hz"));
    tf_period_ns_ = period(p.num("tf_rate_hz"));
    const double dhz = p.num("diagnostics_hz");
    diag_period_ns_ = dhz > 0 ? static_cast<int64_t>(1e9 / dhz) : -1;
    tf_ = p.flag("tf");
    markers_ = p.flag("markers");
    epoch_ = p.str("stamp") == "epoch";
    max_block_ms_ = p.num("max_block_ms");
    wait_readers_ = static_cast<uint32_t>(p.integer("wait_readers"));
    wait_ms_ = p.num("wait_ms");
    inputs_ = ch::eecp_outputs();
    joint_names_ = paper_ ? ch::joints() : std::vector<std::string>{};
    for (const sf_joint* j : sf::joints(robot))
      if (!paper_ && j->type != SF_JOINT_FIXED) joint_names_.push_back(j->name);
    for (auto& c : paper_ ? ch::joints() : sf::joint_channels(robot)) inputs_.push_back(c);
    for (auto& c : ch::all_tips(robot)) inputs_.push_back(c);
    for (int k = 0; k < ch::kFrames; ++k) frames_[k] = ch::kFrameDefaults[k];
  }

  void bind(const sf_binding& b) override {
    sf::Node::bind(b);
    // The robot's frame names (checked by the host when it loaded the file).
    if (b.robot_yaml && *b.robot_yaml) {
      const YAML::Node root = YAML::Load(b.robot_yaml);
      if (const YAML::Node f = root["frames"]; f && f.IsMap())
        for (int k = 0; k < ch::kFrames; ++k)
          if (f[ch::kFrameKeys[k]]) frames_[k] = f[ch::kFrameKeys[k]].as<std::string>();
    }
    if (!paper_) {
      // The arm's frames: its URDF links', world and eecp by the robot file.
      any_ = std::make_unique<sf::ros2::AnyArmTf>(robot_abi_, frames_[ch::kFrameWorld], frames_[ch::kFrameEecp]);
      frames_[ch::kFrameGlobal] = robot_abi_.base_link;  // what ee_pose is in
    }
  }

  void start() override {
    to_epoch_ns_ = epoch_ ? sf::ros2::mono_to_epoch_ns() : 0;
    pp_ = std::make_unique<sf::dds::Participant>(domain_);
    try {
      const dds_entity_t pub = pub_ =
          sf::dds::check(dds_create_publisher(pp_->get(), nullptr, nullptr), "dds_create_publisher");
      const std::string pre = ns_.empty() ? "rt/" : "rt/" + ns_ + "/";
      pose_ = writer(pub, pre + "ee_pose", &geometry_msgs_msg_dds__PoseStamped__desc, depth_);
      defl_ = writer(pub, pre + "ee_deflection", &geometry_msgs_msg_dds__Vector3Stamped__desc, depth_);
      joints_ = writer(pub, pre + "joint_states", &sensor_msgs_msg_dds__JointState__desc, depth_);
      // tf2's broadcaster: keep last 100.
      if (tf_) tfw_ = writer(pub, "rt/tf", &tf2_msgs_msg_dds__TFMessage__desc, std::max(depth_, 100));
      if (markers_) markw_ = writer(pub, pre + "arm_markers", &visualization_msgs_msg_dds__MarkerArray__desc, depth_);
      if (diag_period_ns_ > 0)
        diagw_ = writer(pub, "rt/diagnostics", &diagnostic_msgs_msg_dds__DiagnosticArray__desc, depth_);
    } catch (...) {
      pp_.reset();
      throw;
    }
    prepare_samples();
    next_ns_ = next_tf_ns_ = next_diag_ns_ = INT64_MIN;
    undelivered_ = 0;
    if (wait_readers_) {
      const auto until = sf::mono_ns() + static_cast<int64_t>(wait_ms_ * 1e6);
      dds_publication_matched_status_t st{};
      while ((dds_get_publication_matched_status(pose_.w, &st) != DDS_RETCODE_OK || st.current_count < wait_readers_) &&
             sf::mono_ns() < until)
        sf::sleep_until_ns(sf::mono_ns() + 10'000'000);
      if (st.current_count < wait_readers_)
        std::fprintf(stderr, "ros2 sink: %s: %u of %u reader(s) matched after %.0f ms, publishing anyway\n",
                     pose_.topic.c_str(), st.current_count, wait_readers_, wait_ms_);
    }
  }

  int process(sf_block& b) override {
    const int64_t now = sf::mono_ns();
    for (uint32_t i = 0; i < b.n; ++i) {
      const int64_t t = b.t_ns[i];
      const bool every = due(t, period_ns_, next_ns_), vis = (tf_ || markers_) && due(t, tf_period_ns_, next_tf_ns_);
      if (!every && !vis) continue;
      const Time stamp = to_time(t + to_epoch_ns_);
      if (every) {
        if (const int rc = write_pose(b, i, stamp); rc < 0) return rc;
      }
      if (vis) {
        if (const int rc = write_tf(b, i, stamp); rc < 0) return rc;
      }
    }
    if (diag_period_ns_ > 0 && due(now, diag_period_ns_, next_diag_ns_)) return write_diagnostics(now);
    return SF_OK;
  }

  void stop() override {
    if (diag_period_ns_ > 0 && pp_) write_diagnostics(sf::mono_ns());  // the run's last figures
    // Deleting the participant discards what matched readers have not yet
    // acknowledged: the run's last samples (the final diagnostics) would be
    // lost to a slow reader. Wait for them, within a bound.
    if (pp_ && dds_wait_for_acks(pub_, DDS_SECS(2)) == DDS_RETCODE_TIMEOUT)
      std::fprintf(stderr, "ros2 sink: the last samples were not acknowledged by every reader within 2 s\n");
    if (undelivered_)
      std::fprintf(stderr, "ros2 sink: %llu samples not delivered within max_block_ms\n",
                   static_cast<unsigned long long>(undelivered_));
    pp_.reset();
  }

 private:
  static int64_t period(double hz) { return hz > 0 ? static_cast<int64_t>(1e9 / hz) : 0; }
  // Keeps samples evenly in time: one per period (every one for period 0).
  static bool due(int64_t t, int64_t period_ns, int64_t& next) {
    if (period_ns == 0) return true;
    if (next != INT64_MIN && t < next) return false;
    next = (next == INT64_MIN || t - next > period_ns) ? t + period_ns : next + period_ns;
    return true;
  }
  static Time to_time(int64_t ns) {
    int64_t s = ns / 1'000'000'000, r = ns % 1'000'000'000;
    if (r < 0) --s, r += 1'000'000'000;
    return Time{static_cast<int32_t>(s), static_cast<uint32_t>(r)};
  }

  Writer writer(dds_entity_t pub, const std::string& name, const dds_topic_descriptor_t* desc, int32_t depth) {
    const dds_entity_t tp = sf::dds::check(dds_create_topic(pp_->get(), desc, name.c_str(), nullptr, nullptr),
                                           "dds_create_topic(" + name + ")");
    dds_qos_t* q = sf::ros2::ros2_qos(reliable_, depth, max_block_ms_);
    const dds_entity_t w = dds_create_writer(pub, tp, q, nullptr);
    dds_delete_qos(q);
    sf::dds::check(w, "dds_create_writer(" + name + ")");
    return Writer{w, name};
  }

  int write(const Writer& w, const void* sample) {
    const dds_return_t rc = dds_write(w.w, sample);
    if (rc == DDS_RETCODE_TIMEOUT) {
      ++undelivered_;
      return SF_OK;
    }
    if (rc < 0) return fail("dds_write(" + w.topic + "): " + dds_strretcode(rc));
    return SF_OK;
  }

  // Column k of the inputs (the EECP's x .. rz, then the joints, then the tips).
  double in(const sf_block& b, size_t k, uint32_t i) const { return sf::column(b, in_col(k))[i]; }
  static constexpr size_t kJointsAt = 3 * ch::kJoint2;
  size_t tips_at() const { return kJointsAt + joint_names_.size(); }

  // One scan's flexible links' tip values, the robot's order.
  void read_tips(const sf_block& b, uint32_t i) {
    for (size_t f = 0; f < tips_.size(); ++f)
      for (int k = 0; k < ch::kTipQuantities; ++k) tips_[f][k] = in(b, tips_at() + ch::kTipQuantities * f + k, i);
  }

  sf::ros2::ArmState arm_state() const {
    sf::ros2::ArmState s;
    s.yaw = q_[0], s.shoulder = q_[1], s.elbow = q_[2];
    s.l2 = tips_[0], s.l3 = tips_[1];
    return s;
  }

  void prepare_samples() {
    names_.clear();
    for (const auto& n : joint_names_) names_.push_back(const_cast<char*>(n.c_str()));
    q_.assign(joint_names_.size(), 0.0);
    tips_.assign(static_cast<size_t>(ch::flexible_count(robot_abi_)), {});
    // The tf tree's edges: the paper's chain of frames, or any arm's tree.
    edges_.clear();
    if (paper_) {
      for (int k = 0; k + 1 < ch::kFrames; ++k) edges_.push_back({frames_[k], frames_[k + 1]});
    } else {
      edges_ = any_->edges();
    }
    tfs_.assign(edges_.size(), geometry_msgs_msg_dds__TransformStamped_{});
    for (size_t k = 0; k < edges_.size(); ++k) {
      tfs_[k].header.frame_id = const_cast<char*>(edges_[k].parent.c_str());
      tfs_[k].child_frame_id = const_cast<char*>(edges_[k].child.c_str());
    }
    // A marker per flexible link, in the link's own frame.
    marker_frames_.clear();
    for (int l = 0; l < ch::flexible_count(robot_abi_); ++l)
      marker_frames_.push_back(paper_ ? frames_[l == 0 ? ch::kFrameLink2 : ch::kFrameLink3]
                                      : std::string(sf_robot_flexible(&robot_abi_, static_cast<uint32_t>(l))->link));
    const size_t nf = marker_frames_.size();
    marker_ns_ = ns_.empty() ? "strainflow" : ns_;
    markers_v_.assign(nf, visualization_msgs_msg_dds__Marker_{});
    points_.assign(nf, std::vector<geometry_msgs_msg_dds__Point_>(sf::ros2::kLinkSegments + 1));
    for (size_t l = 0; l < nf; ++l) {
      auto& m = markers_v_[l];
      m.header.frame_id = const_cast<char*>(marker_frames_[l].c_str());
      m.ns = const_cast<char*>(marker_ns_.c_str());
      m.id = static_cast<int32_t>(l) + 2;
      m.type = 4;    // LINE_STRIP
      m.action = 0;  // ADD
      m.pose.orientation.w = 1;
      m.scale.x = 0.02;  // line width, m
      m.color = std_msgs_msg_dds__ColorRGBA_{0.15f, 0.45f, 0.9f, 1.0f};
      m.frame_locked = true;
      m.text = empty_;
      m.mesh_resource = empty_;
      m.points = {static_cast<uint32_t>(points_[l].size()), static_cast<uint32_t>(points_[l].size()), points_[l].data(),
                  false};
    }
  }

  int write_pose(const sf_block& b, uint32_t i, const Time& stamp) {
    geometry_msgs_msg_dds__PoseStamped_ pose{};
    pose.header.stamp = stamp;
    pose.header.frame_id = const_cast<char*>(frames_[ch::kFrameGlobal].c_str());
    pose.pose.position = {in(b, 0, i), in(b, 1, i), in(b, 2, i)};
    const Eigen::Quaterniond q = sf::ros2::quaternion_of(in(b, 3 * ch::kRotation, i), in(b, 3 * ch::kRotation + 1, i),
                                                         in(b, 3 * ch::kRotation + 2, i));
    pose.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
    if (const int rc = write(pose_, &pose); rc < 0) return rc;
    geometry_msgs_msg_dds__Vector3Stamped_ d{};
    d.header = pose.header;
    const size_t dk = 3 * ch::kDeflection;
    d.vector = {in(b, dk, i), in(b, dk + 1, i), in(b, dk + 2, i)};
    if (const int rc = write(defl_, &d); rc < 0) return rc;
    sensor_msgs_msg_dds__JointState_ js{};
    js.header = pose.header;
    js.header.frame_id = empty_;
    for (size_t k = 0; k < q_.size(); ++k) q_[k] = in(b, kJointsAt + k, i);
    const auto nq = static_cast<uint32_t>(q_.size());
    js.name = {nq, nq, names_.data(), false};
    js.position = {nq, nq, q_.data(), false};
    return write(joints_, &js);
  }

  int write_tf(const sf_block& b, uint32_t i, const Time& stamp) {
    for (size_t k = 0; k < q_.size(); ++k) q_[k] = in(b, kJointsAt + k, i);
    read_tips(b, i);
    if (tf_) {
      if (paper_) {
        const auto tr = sf::ros2::arm_transforms(robot_, arm_state());
        transforms_.assign(tr.begin(), tr.end());
      } else {
        any_->transforms(q_.data(), tips_.data(), transforms_);
      }
      const auto& tr = transforms_;
      for (size_t k = 0; k < tr.size(); ++k) {
        tfs_[k].header.stamp = stamp;
        tfs_[k].transform.translation = {tr[k].t.x(), tr[k].t.y(), tr[k].t.z()};
        tfs_[k].transform.rotation = {tr[k].q.x(), tr[k].q.y(), tr[k].q.z(), tr[k].q.w()};
      }
      tf2_msgs_msg_dds__TFMessage_ m{};
      m.transforms = {static_cast<uint32_t>(tfs_.size()), static_cast<uint32_t>(tfs_.size()), tfs_.data(), false};
      if (const int rc = write(tfw_, &m); rc < 0) return rc;
    }
    if (markers_) {
      for (size_t l = 0; l < markers_v_.size(); ++l) {
        const auto shape = sf::ros2::link_shape(tips_[l], ch::link_geometry(robot_abi_, static_cast<int>(l)).length);
        for (size_t j = 0; j < shape.size(); ++j) points_[l][j] = {shape[j].x(), shape[j].y(), shape[j].z()};
        markers_v_[l].header.stamp = stamp;
      }
      visualization_msgs_msg_dds__MarkerArray_ ma{};
      ma.markers = {static_cast<uint32_t>(markers_v_.size()), static_cast<uint32_t>(markers_v_.size()),
                    markers_v_.data(), false};
      if (const int rc = write(markw_, &ma); rc < 0) return rc;
    }
    return SF_OK;
  }

  // One DiagnosticStatus per node: OK, or WARN when it dropped or lost scans.
  int write_diagnostics(int64_t now) {
    sf_run_stats run{};
    if (!sf::run_stats(binding_, run, nodes_)) return SF_OK;
    diag_.resize(nodes_.size());
    for (size_t k = 0; k < nodes_.size(); ++k) diag_[k].fill(nodes_[k], ns_);
    status_.resize(nodes_.size());
    for (size_t k = 0; k < nodes_.size(); ++k) status_[k] = diag_[k].status();
    diagnostic_msgs_msg_dds__DiagnosticArray_ a{};
    a.header.stamp = to_time(now + to_epoch_ns_);
    a.header.frame_id = empty_;
    a.status = {static_cast<uint32_t>(status_.size()), static_cast<uint32_t>(status_.size()), status_.data(), false};
    return write(diagw_, &a);
  }

  sf_robot robot_abi_;
  sf_paper_arm robot_{};  // the paper's arm's own tf tree (docs/dds-and-ros2.md), when it is that arm
  bool paper_ = true;
  std::unique_ptr<sf::ros2::AnyArmTf> any_;  // any other arm's
  std::vector<std::string> joint_names_;     // JointState names, one per moving joint
  std::string ns_;
  uint32_t domain_ = 0, wait_readers_ = 0;
  bool reliable_ = true, tf_ = true, markers_ = true, epoch_ = true;
  int32_t depth_ = 10;
  int64_t period_ns_ = 0, tf_period_ns_ = 0, diag_period_ns_ = 0;
  int64_t next_ns_ = 0, next_tf_ns_ = 0, next_diag_ns_ = 0, to_epoch_ns_ = 0;
  double max_block_ms_ = 100, wait_ms_ = 0;
  std::string frames_[ch::kFrames];
  std::unique_ptr<sf::dds::Participant> pp_;  // the writers live under it
  Writer pose_, defl_, joints_, tfw_, markw_, diagw_;
  dds_entity_t pub_ = 0;
  uint64_t undelivered_ = 0;
  char empty_[1] = {0};
  std::vector<char*> names_;
  std::vector<double> q_;
  std::vector<std::array<double, ch::kTipQuantities>> tips_;
  std::vector<sf::ros2::AnyArmTf::Edge> edges_;
  std::vector<sf::ros2::Transform> transforms_;
  std::vector<std::string> marker_frames_;
  std::vector<geometry_msgs_msg_dds__TransformStamped_> tfs_;
  std::string marker_ns_;
  std::vector<visualization_msgs_msg_dds__Marker_> markers_v_;
  std::vector<std::vector<geometry_msgs_msg_dds__Point_>> points_;
  std::vector<sf_node_stats> nodes_;
  std::vector<sf::ros2::NodeDiagnostic> diag_;
  std::vector<diagnostic_msgs_msg_dds__DiagnosticStatus_> status_;
};

}  // namespace

STRAINFLOW_PLUGIN(
    Ros2Sink, SF_KIND_SINK, "ros2", "1.0", "sink",
    "publishes the estimate as ROS 2 messages (PoseStamped, JointState, tf, markers, diagnostics) over DDS", kParams)
