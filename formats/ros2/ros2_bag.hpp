// SPDX-License-Identifier: Apache-2.0
// The arm's ROS 2 topics in an MCAP bag, beside its scans (ScanWriter of
// <strainflow/mcap_scans.hpp>): the messages of ros2_arm.hpp, serialised
// by Cyclone DDS's own CDR writer from the same IDL types the ros2 sink
// puts on the wire (XCDR1, little-endian, behind the 4-byte encapsulation
// header), each type's schema its ros2msg text with its dependencies as
// rosbag2 writes them. What the mcap sink and convert write:
//   /<ns>/ee_pose, /<ns>/ee_deflection, /<ns>/joint_states, /tf,
//   /<ns>/arm_markers (one each per kept scan), /diagnostics.
#pragma once

#include <dds/dds.h>
#include <strainflow/mcap_scans.hpp>

struct dds_ostreamLE;

#include <string>
#include <vector>

#include "ros2_arm.hpp"

namespace sf::ros2 {

// The ros2msg text of a ROS 2 type ("geometry_msgs/msg/PoseStamped"): its
// definition, then each type it uses after a line of 80 '=' and "MSG:
// pkg/Name". Throws std::out_of_range for a type it does not know.
std::string ros2msg_text(const std::string& type);

class ArmBag {
 public:
  // `arm`: nullptr for a run without the estimate (diagnostics only).
  ArmBag(mcap::ScanWriter& w, ArmMessages* arm, const std::string& ns, bool diagnostics);
  ~ArmBag();
  ArmBag(const ArmBag&) = delete;
  ArmBag& operator=(const ArmBag&) = delete;

  // One scan's inputs (ArmMessages::inputs() order), stamped at its
  // acquisition time (Unix epoch ns), written at `publish` (ns).
  void scan(const double* v, int64_t stamp_ns, uint64_t publish);
  void diagnostics(const std::vector<sf_node_stats>& nodes, int64_t stamp_ns);

 private:
  struct Topic {
    uint16_t channel = 0;
    uint32_t sequence = 0;
    const dds_topic_descriptor_t* desc = nullptr;
  };
  Topic add(const std::string& name, const std::string& type, const dds_topic_descriptor_t* desc, int depth);
  void put(Topic& t, const void* sample, uint64_t log_time, uint64_t publish);

  mcap::ScanWriter& w_;
  ArmMessages* arm_;
  Topic pose_, defl_, joints_, tf_, markers_, diag_;
  bool has_diag_ = false;
  Diagnostics diagnostics_;
  struct dds_ostreamLE* os_ = nullptr;  // Cyclone's CDR stream, reused
  std::string buf_;
};

// A recording's blocks into an ArmBag: the arm's inputs found among the
// recording's channels by name, one scan per period of the rate. What the
// mcap sink and convert share; it keeps its rate across files.
class ArmRows {
 public:
  // The first of the arm's inputs `channels` lacks, or "".
  static std::string missing(const ArmMessages& arm, const std::vector<std::string>& channels);
  // `channels` has every input (missing() is "").
  ArmRows(const ArmMessages& arm, const std::vector<std::string>& channels, double rate_hz);
  // Stamps: t_ns + mono_to_epoch_ns; written at `publish`.
  void write(ArmBag& bag, const rec::BlockData& b, int64_t mono_to_epoch_ns, uint64_t publish);

 private:
  std::vector<size_t> cols_;
  Rate rate_;
  std::vector<double> v_;
};

}  // namespace sf::ros2
