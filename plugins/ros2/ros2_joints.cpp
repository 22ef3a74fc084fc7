// SPDX-License-Identifier: Apache-2.0
// ros2_joints stage: the joint angles from a ROS 2 sensor_msgs/JointState
// topic (what robot controllers publish) instead of the board's encoder
// channels (issue 13). It replaces yaw, shoulder and elbow in every scan
// with the controller's positions at the scan's acquisition time: linear
// interpolation between the two JointState samples around it, or, for a
// scan newer than the newest sample, that sample's value. A scan whose
// nearest sample is more than max_age_ms away is flagged (SF_FLAG_RANGE:
// the angles are out of the time range the controller covered). The
// stamps are ROS time (the Unix epoch) unless `stamp: monotonic`.
//
// Never waits in process(): it takes what has arrived. At start it waits
// up to wait_ms for the first sample, and fails naming the topic if none
// comes (wait_ms: 0 starts at once, flagging scans until one arrives).
#include <dds/dds.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/recording.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "formats/dds/dds_common.hpp"
#include "formats/ros2/ros2_names.hpp"
#include "ros2_types.h"

namespace {

namespace ch = sf::channels;

constexpr sf_param_desc kParams[] = {
    sf::param_string("topic", "joint_states", "the JointState topic's ROS 2 name (DDS topic rt/<topic>)"),
    sf::param_int("domain", "", "0", 0, 230, "DDS domain id (ROS_DOMAIN_ID)"),
    sf::param_list("names", "",
                   "the JointState names of the robot's moving joints, in chain order ('-': keep that encoder "
                   "channel); default: the URDF's joint names (yaw, shoulder, elbow on the paper's arm)"),
    sf::param_enum("reliability", "reliable|best_effort", "reliable", "the reader's (ROS 2's default is reliable)"),
    sf::param_double("max_age_ms", "ms", "50", 0, 60000, "a scan farther than this from every sample is flagged"),
    sf::param_double("wait_ms", "ms", "5000", 0, 600000, "at start, wait this long for the first JointState"),
    sf::param_enum("stamp", "epoch|monotonic", "epoch", "the stamps' clock: ROS time, or CLOCK_MONOTONIC"),
};

constexpr size_t kHistory = 4096;  // JointState samples kept (4 s at 1 kHz)

class Ros2Joints : public sf::Node {
 public:
  Ros2Joints(const sf::Params& p, const sf_robot& robot) {
    const std::string t = p.str("topic");
    if (const std::string why = sf::ros2::namespace_error(t); !why.empty() || t.empty())
      throw sf::ParamError("topic", t.empty() ? "an empty topic name" : why);
    topic_ = "rt/" + t;
    domain_ = static_cast<uint32_t>(p.integer("domain"));
    // One name per moving joint of the robot, in chain order; by default
    // the URDF's own joint names, which a JointState publisher for the
    // same URDF uses.
    std::vector<std::string> names = p.list("names"), urdf;
    const std::vector<std::string> channels = sf::joint_channels(robot);
    for (const sf_joint* j : sf::joints(robot))
      if (sf::channelled(robot, *j)) urdf.push_back(j->name);
    if (names.empty()) names = urdf;
    if (names.size() != channels.size()) {
      std::string list;
      for (const auto& c : channels) list += (list.empty() ? "" : ", ") + c;
      throw sf::ParamError("names", "expected " + std::to_string(channels.size()) + " names (" + list + "), found " +
                                        std::to_string(names.size()));
    }
    for (size_t k = 0; k < names.size(); ++k) {
      if (names[k] == "-") continue;
      if (names[k].empty()) throw sf::ParamError("names", "an empty joint name (use '-' to keep the encoder channel)");
      joint_names_.push_back(names[k]);
      inputs_.push_back(channels[k]);
      outputs_.push_back(channels[k]);  // shadows the encoder's channel
    }
    if (joint_names_.empty()) throw sf::ParamError("names", "every joint is '-': nothing to replace");
    reliable_ = p.str("reliability") == "reliable";
    max_age_ns_ = static_cast<int64_t>(p.num("max_age_ms") * 1e6);
    wait_ms_ = p.num("wait_ms");
    epoch_ = p.str("stamp") == "epoch";
  }

  void start() override {
    to_epoch_ns_ = epoch_ ? sf::rec::measure_epoch_offset_ns() : 0;
    t_.assign(kHistory, 0);
    v_.assign(kHistory * joint_names_.size(), 0.0);
    out_.assign(joint_names_.size(), nullptr);
    at_val_.assign(joint_names_.size(), 0.0);
    add_val_.assign(joint_names_.size(), 0.0);
    head_ = count_ = 0;
    refused_ = 0;
    pp_ = std::make_unique<sf::dds::Participant>(domain_);
    const dds_entity_t tp = sf::dds::check(
        dds_create_topic(pp_->get(), &sensor_msgs_msg_dds__JointState__desc, topic_.c_str(), nullptr, nullptr),
        "dds_create_topic(" + topic_ + ")");
    dds_qos_t* q = sf::ros2::ros2_qos(reliable_, 1000, 0);
    rd_ = dds_create_reader(pp_->get(), tp, q, nullptr);
    dds_delete_qos(q);
    sf::dds::check(rd_, "dds_create_reader(" + topic_ + ")");
    const int64_t until = sf::mono_ns() + static_cast<int64_t>(wait_ms_ * 1e6);
    while (wait_ms_ > 0 && count_ == 0) {
      take();
      if (count_ > 0) break;
      if (sf::mono_ns() >= until)
        throw std::runtime_error("no sensor_msgs/JointState on " + topic_ + " within " + std::to_string(wait_ms_) +
                                 " ms (domain " + std::to_string(domain_) + "; wait_ms: 0 starts without one)");
      sf::sleep_until_ns(sf::mono_ns() + 5'000'000);
    }
  }

  int process(sf_block& b) override {
    take();
    uint32_t* flags = sf::flag_column(b, binding_.flag_col);
    const size_t nj = joint_names_.size();
    // (Scratch sized by the robot's joints in the constructor: an arm has
    // as many as its URDF says, not the paper's three.)
    double** out = out_.data();
    double* val = at_val_.data();
    for (size_t j = 0; j < nj; ++j) out[j] = sf::column(b, out_col(j));
    for (uint32_t i = 0; i < b.n; ++i) {
      const int64_t t = b.t_ns[i];
      const int64_t dist = at(t, val);
      for (size_t j = 0; j < nj; ++j) out[j][i] = val[j];
      if (dist > max_age_ns_) flags[i] |= SF_FLAG_RANGE;
    }
    return SF_OK;
  }

  void stop() override {
    if (refused_)
      std::fprintf(stderr,
                   "ros2_joints: %llu JointState samples on %s refused (a joint's name or position missing, a position "
                   "not finite, or a stamp not after the one before)\n",
                   static_cast<unsigned long long>(refused_), topic_.c_str());
    pp_.reset();
  }

 private:
  // Sample k from the oldest kept.
  size_t slot(size_t k) const { return (head_ + kHistory - count_ + k) % kHistory; }

  // The angles at t: interpolated, or the nearest end sample's; returns the
  // distance in ns from t to the samples used (0 inside their range;
  // INT64_MAX when there is none, the angles then NaN).
  int64_t at(int64_t t, double* val) const {
    const size_t nj = joint_names_.size();
    if (count_ == 0) {
      for (size_t j = 0; j < nj; ++j) val[j] = std::nan("");
      return INT64_MAX;
    }
    const auto copy = [&](size_t s) {
      for (size_t j = 0; j < nj; ++j) val[j] = v_[s * nj + j];
    };
    const size_t first = slot(0), last = slot(count_ - 1);
    if (t <= t_[first]) return copy(first), t_[first] - t;
    if (t >= t_[last]) return copy(last), t - t_[last];
    // Binary search over the ring for the first sample later than t.
    size_t lo = 0, hi = count_ - 1;  // t_[slot(lo)] < t <= t_[slot(hi)]
    while (hi - lo > 1) {
      const size_t mid = (lo + hi) / 2;
      (t_[slot(mid)] < t ? lo : hi) = mid;
    }
    const size_t a = slot(lo), c = slot(hi);
    const double w = static_cast<double>(t - t_[a]) / static_cast<double>(t_[c] - t_[a]);
    for (size_t j = 0; j < nj; ++j) val[j] = v_[a * nj + j] + w * (v_[c * nj + j] - v_[a * nj + j]);
    return std::min(t - t_[a], t_[c] - t);
  }

  // Every JointState that has arrived, into the ring (oldest dropped).
  void take() {
    constexpr int kBatch = 64;
    void* buf[kBatch] = {};
    dds_sample_info_t info[kBatch];
    for (;;) {
      const dds_return_t n = dds_take(rd_, buf, info, kBatch, kBatch);
      if (n <= 0) return;
      for (dds_return_t k = 0; k < n; ++k)
        if (info[k].valid_data) add(*static_cast<const sensor_msgs_msg_dds__JointState_*>(buf[k]));
      dds_return_loan(rd_, buf, n);
      if (n < kBatch) return;
    }
  }

  void add(const sensor_msgs_msg_dds__JointState_& m) {
    const size_t nj = joint_names_.size();
    double* val = add_val_.data();
    for (size_t j = 0; j < nj; ++j) {
      bool found = false;
      for (uint32_t k = 0; k < m.name._length && k < m.position._length && m.name._buffer && m.position._buffer; ++k)
        if (m.name._buffer[k] && joint_names_[j] == m.name._buffer[k]) {
          val[j] = m.position._buffer[k];
          found = std::isfinite(val[j]);
          break;
        }
      if (!found) {
        ++refused_;
        return;
      }
    }
    const int64_t t = int64_t{m.header.stamp.sec} * 1'000'000'000 + m.header.stamp.nanosec - to_epoch_ns_;
    if (count_ > 0 && t <= t_[slot(count_ - 1)]) {
      ++refused_;
      return;
    }
    t_[head_] = t;
    for (size_t j = 0; j < nj; ++j) v_[head_ * nj + j] = val[j];
    head_ = (head_ + 1) % kHistory;
    count_ = std::min(count_ + 1, kHistory);
  }

  std::string topic_;
  uint32_t domain_ = 0;
  std::vector<std::string> joint_names_;
  bool reliable_ = true, epoch_ = true;
  int64_t max_age_ns_ = 0, to_epoch_ns_ = 0;
  double wait_ms_ = 0;
  std::unique_ptr<sf::dds::Participant> pp_;  // rd_ lives under it
  dds_entity_t rd_ = 0;
  std::vector<int64_t> t_;
  std::vector<double> v_;
  std::vector<double*> out_;              // process(): each joint's output column
  std::vector<double> at_val_, add_val_;  // at()'s and add()'s angles, one per joint
  size_t head_ = 0, count_ = 0;
  uint64_t refused_ = 0;
};

}  // namespace

STRAINFLOW_PLUGIN(Ros2Joints, SF_KIND_STAGE, "ros2_joints", "1.0", "stage",
                  "replaces the encoder joint angles with a ROS 2 sensor_msgs/JointState topic's, matched by time",
                  kParams)
