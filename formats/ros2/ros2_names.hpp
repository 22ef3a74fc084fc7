// SPDX-License-Identifier: Apache-2.0
// What the ros2 sink and the ros2_joints stage share: ROS 2 names, QoS and
// time stamps, and the diagnostics of one node.
#pragma once

#include <dds/dds.h>
#include <strainflow/abi.h>

#include <array>
#include <cstdio>
#include <string>

#include "ros2_types.h"

namespace sf::ros2 {

// A ROS 2 namespace as rcl accepts it (without the leading '/'): tokens of
// letters, digits and '_' separated by single '/', no token starting with
// a digit, no trailing '/'. "" is the root. "" if fine, else why not.
inline std::string namespace_error(const std::string& ns) {
  if (ns.size() > 200) return "a namespace of more than 200 characters";
  bool token_start = true;
  for (size_t i = 0; i < ns.size(); ++i) {
    const char c = ns[i];
    if (c == '/') {
      if (token_start) return "an empty token in the namespace (a leading, trailing or doubled '/')";
      token_start = true;
      continue;
    }
    const bool digit = c >= '0' && c <= '9';
    if (!(digit || c == '_' || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')))
      return std::string("the character '") + c + "' in the namespace (letters, digits, '_' and '/' only)";
    if (token_start && digit) return "a namespace token starting with a digit";
    token_start = false;
  }
  if (!ns.empty() && token_start) return "a trailing '/' in the namespace";
  return "";
}

// ROS 2's QoS as rmw sets it: reliability, volatile, keep last `depth`,
// plain CDR (XCDR1). The caller dds_delete_qos()es it.
inline dds_qos_t* ros2_qos(bool reliable, int32_t depth, double max_block_ms) {
  dds_qos_t* q = dds_create_qos();
  if (reliable)
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(static_cast<int64_t>(max_block_ms)));
  else
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  const dds_data_representation_id_t rep = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &rep);
  return q;
}

// One node's diagnostic_msgs/DiagnosticStatus. The strings live here; the
// status returned points into them until the next fill().
class NodeDiagnostic {
 public:
  static constexpr int kValues = 11;
  void fill(const sf_node_stats& s, const std::string& ns) {
    name_ = "strainflow/";
    name_ += s.name ? s.name : "?";
    hardware_id_ = ns;
    const bool lost = s.dropped_scans || s.gap_scans || s.drop_seen;
    level_ = lost ? 1 : 0;  // OK, WARN
    message_ = lost ? "scans dropped or lost" : "ok";
    const char* keys[kValues] = {"plugin",         "kind",           "scans_in",      "scans_out",
                                 "dropped_scans",  "gap_scans",      "queue_hwm",     "busy_fraction",
                                 "latency_p50_us", "latency_p99_us", "latency_max_us"};
    set(0, s.plugin ? s.plugin : "");
    set(1, s.kind ? s.kind : "");
    num(2, "%llu", s.scans_in);
    num(3, "%llu", s.scans_out);
    num(4, "%llu", s.dropped_scans);
    num(5, "%llu", s.gap_scans);
    num(6, "%llu", s.queue_hwm);
    std::snprintf(values_[7].data(), values_[7].size(), "%.4f", s.busy_fraction);
    std::snprintf(values_[8].data(), values_[8].size(), "%.3f", static_cast<double>(s.lat_p50_ns) * 1e-3);
    std::snprintf(values_[9].data(), values_[9].size(), "%.3f", static_cast<double>(s.lat_p99_ns) * 1e-3);
    std::snprintf(values_[10].data(), values_[10].size(), "%.3f", static_cast<double>(s.lat_max_ns) * 1e-3);
    for (int k = 0; k < kValues; ++k) kv_[k] = {const_cast<char*>(keys[k]), values_[k].data()};
  }
  diagnostic_msgs_msg_dds__DiagnosticStatus_ status() {
    diagnostic_msgs_msg_dds__DiagnosticStatus_ st{};
    st.level = level_;
    st.name = name_.data();
    st.message = const_cast<char*>(message_);
    st.hardware_id = hardware_id_.data();
    st.values = {kValues, kValues, kv_.data(), false};
    return st;
  }

 private:
  void set(int k, const char* v) { std::snprintf(values_[k].data(), values_[k].size(), "%s", v); }
  void num(int k, const char* fmt, uint64_t v) {
    std::snprintf(values_[k].data(), values_[k].size(), fmt, static_cast<unsigned long long>(v));
  }
  std::string name_, hardware_id_;
  const char* message_ = "";
  uint8_t level_ = 0;
  std::array<std::array<char, 32>, kValues> values_{};
  std::array<diagnostic_msgs_msg_dds__KeyValue_, kValues> kv_{};
};

}  // namespace sf::ros2
