// SPDX-License-Identifier: Apache-2.0
// ros2 sink: the estimate as standard ROS 2 messages on the DDS wire, with
// no ROS installed (issue 13). ROS 2's conventions: topics rt/<namespace>/
// <name>, type names <pkg>::msg::dds_::<Type>_ (formats/dds/ros2_types.idl),
// ROS 2's default QoS (reliable, volatile, keep last 10), XCDR1 as rmw
// writes it, header stamps from the acquisition time on the Unix epoch.
// The messages, their names and frames are ros2_arm.hpp's (what MCAP bags
// hold too): ee_pose, ee_deflection, joint_states, tf, arm_markers,
// diagnostics.
// Writes never wait longer than max_block_ms; a sample not delivered in
// that time is counted and reported at stop.
#include <dds/dds.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/recording.hpp>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "formats/dds/dds_common.hpp"
#include "formats/ros2/ros2_arm.hpp"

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
  Ros2Sink(const sf::Params& p, const sf_robot& robot) {
    ns_ = p.str("namespace");
    if (const std::string why = sf::ros2::namespace_error(ns_); !why.empty()) throw sf::ParamError("namespace", why);
    // Its links' names must make a tf tree.
    arm_ = std::make_unique<sf::ros2::ArmMessages>(robot, ns_);
    inputs_ = arm_->inputs();
    diagnostics_ = sf::ros2::Diagnostics(ns_);
    domain_ = static_cast<uint32_t>(p.integer("domain"));
    reliable_ = p.str("reliability") == "reliable";
    depth_ = static_cast<int32_t>(p.integer("depth"));
    rate_ = sf::ros2::Rate::of_hz(p.num("rate_hz"));
    tf_rate_ = sf::ros2::Rate::of_hz(p.num("tf_rate_hz"));
    const double dhz = p.num("diagnostics_hz");
    diag_ = dhz > 0;
    diag_rate_ = sf::ros2::Rate::of_hz(diag_ ? dhz : 1);
    tf_ = p.flag("tf");
    markers_ = p.flag("markers");
    epoch_ = p.str("stamp") == "epoch";
    max_block_ms_ = p.num("max_block_ms");
    wait_readers_ = static_cast<uint32_t>(p.integer("wait_readers"));
    wait_ms_ = p.num("wait_ms");
  }

  void start() override {
    to_epoch_ns_ = epoch_ ? sf::rec::measure_epoch_offset_ns() : 0;
    pp_ = std::make_unique<sf::dds::Participant>(domain_);
    try {
      const dds_entity_t pub = pub_ =
          sf::dds::check(dds_create_publisher(pp_->get(), nullptr, nullptr), "dds_create_publisher");
      const sf::ros2::TopicNames t(ns_);
      pose_ = writer(pub, "rt/" + t.pose, &geometry_msgs_msg_dds__PoseStamped__desc, depth_);
      defl_ = writer(pub, "rt/" + t.deflection, &geometry_msgs_msg_dds__Vector3Stamped__desc, depth_);
      joints_ = writer(pub, "rt/" + t.joints, &sensor_msgs_msg_dds__JointState__desc, depth_);
      // tf2's broadcaster: keep last 100.
      if (tf_)
        tfw_ = writer(pub, "rt/" + t.tf, &tf2_msgs_msg_dds__TFMessage__desc, std::max(depth_, sf::ros2::kTfDepth));
      if (markers_) markw_ = writer(pub, "rt/" + t.markers, &visualization_msgs_msg_dds__MarkerArray__desc, depth_);
      if (diag_) diagw_ = writer(pub, "rt/" + t.diagnostics, &diagnostic_msgs_msg_dds__DiagnosticArray__desc, depth_);
    } catch (...) {
      pp_.reset();
      throw;
    }
    rate_.next = tf_rate_.next = diag_rate_.next = INT64_MIN;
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
    v_.resize(inputs_.size());
    for (uint32_t i = 0; i < b.n; ++i) {
      const int64_t t = b.t_ns[i];
      const bool every = rate_.due(t), vis = (tf_ || markers_) && tf_rate_.due(t);
      if (!every && !vis) continue;
      for (size_t k = 0; k < v_.size(); ++k) v_[k] = sf::column(b, in_col(k))[i];
      arm_->scan(v_.data(), t + to_epoch_ns_);
      if (every) {
        if (const int rc = write(pose_, &arm_->pose()); rc < 0) return rc;
        if (const int rc = write(defl_, &arm_->deflection()); rc < 0) return rc;
        if (const int rc = write(joints_, &arm_->joint_state()); rc < 0) return rc;
      }
      if (vis && tf_) {
        if (const int rc = write(tfw_, &arm_->tf()); rc < 0) return rc;
      }
      if (vis && markers_) {
        if (const int rc = write(markw_, &arm_->markers()); rc < 0) return rc;
      }
    }
    if (diag_ && diag_rate_.due(now)) return write_diagnostics(now);
    return SF_OK;
  }

  void stop() override {
    if (diag_ && pp_) write_diagnostics(sf::mono_ns());  // the run's last figures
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

  // One DiagnosticStatus per node: OK, or WARN when it dropped or lost scans.
  int write_diagnostics(int64_t now) {
    sf_run_stats run{};
    if (!sf::run_stats(binding_, run, nodes_)) return SF_OK;
    return write(diagw_, &diagnostics_.of(nodes_, now + to_epoch_ns_));
  }

  std::unique_ptr<sf::ros2::ArmMessages> arm_;  // the messages, one definition with the MCAP bags'
  std::string ns_;
  uint32_t domain_ = 0, wait_readers_ = 0;
  bool reliable_ = true, tf_ = true, markers_ = true, epoch_ = true, diag_ = true;
  int32_t depth_ = 10;
  sf::ros2::Rate rate_, tf_rate_, diag_rate_;
  int64_t to_epoch_ns_ = 0;
  double max_block_ms_ = 100, wait_ms_ = 0;
  std::unique_ptr<sf::dds::Participant> pp_;  // the writers live under it
  Writer pose_, defl_, joints_, tfw_, markw_, diagw_;
  dds_entity_t pub_ = 0;
  uint64_t undelivered_ = 0;
  std::vector<double> v_;
  std::vector<sf_node_stats> nodes_;
  sf::ros2::Diagnostics diagnostics_{""};
};

}  // namespace

STRAINFLOW_PLUGIN(
    Ros2Sink, SF_KIND_SINK, "ros2", "1.0", "sink",
    "publishes the estimate as ROS 2 messages (PoseStamped, JointState, tf, markers, diagnostics) over DDS", kParams)
