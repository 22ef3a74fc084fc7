// SPDX-License-Identifier: Apache-2.0
#include "dds_common.hpp"

#include <cstdio>
#include <cstring>

#include <chrono>
#include <cstdlib>
#include <map>
#include <mutex>
#include <thread>

namespace sf::dds {

Topic parse_topic(const std::string& n) {
  if (n == "state") return Topic::kState;
  if (n == "tips") return Topic::kTips;
  if (n == "raw") return Topic::kRaw;
  if (n == "stats") return Topic::kStats;
  throw std::invalid_argument("unknown topic '" + n + "' (state, tips, raw or stats)");
}

const char* topic_name(Topic t) {
  switch (t) {
    case Topic::kState:
      return "strainflow_end_effector_state";
    case Topic::kTips:
      return "strainflow_link_tips";
    case Topic::kRaw:
      return "strainflow_scan_blocks";
    case Topic::kStats:
      return "strainflow_pipeline_stats";
  }
  return "";
}

const dds_topic_descriptor_t* descriptor(Topic t) {
  switch (t) {
    case Topic::kState:
      return &strainflow_EndEffectorState_desc;
    case Topic::kTips:
      return &strainflow_LinkTips_desc;
    case Topic::kRaw:
      return &strainflow_ScanBlock_desc;
    case Topic::kStats:
      return &strainflow_NodeStats_desc;
  }
  return nullptr;
}

void fail(const std::string& what, dds_return_t rc) { throw std::runtime_error(what + ": " + dds_strretcode(rc)); }

dds_qos_t* make_qos(const QosSpec& q) {
  dds_qos_t* qos = dds_create_qos();
  const bool sensor = q.profile == "sensor";
  std::string rel = q.reliability == "default" ? (sensor ? "best_effort" : "reliable") : q.reliability;
  if (rel == "reliable")
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(static_cast<int64_t>(q.max_block_ms)));
  else
    dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  if (q.depth > 0)
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, static_cast<int32_t>(q.depth));
  else if (sensor)
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 16);
  else
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  dds_qset_durability(qos,
                      q.durability == "transient_local" ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  if (q.deadline_ms > 0) dds_qset_deadline(qos, DDS_USECS(static_cast<int64_t>(q.deadline_ms * 1000)));
  if (!q.user_data.empty()) dds_qset_userdata(qos, q.user_data.data(), q.user_data.size());
  return qos;
}

const char* policy_name(uint32_t id) {
  switch (static_cast<dds_qos_policy_id_t>(id)) {
    case DDS_DURABILITY_QOS_POLICY_ID:
      return "DURABILITY";
    case DDS_PRESENTATION_QOS_POLICY_ID:
      return "PRESENTATION";
    case DDS_DEADLINE_QOS_POLICY_ID:
      return "DEADLINE";
    case DDS_LATENCYBUDGET_QOS_POLICY_ID:
      return "LATENCY_BUDGET";
    case DDS_OWNERSHIP_QOS_POLICY_ID:
      return "OWNERSHIP";
    case DDS_LIVELINESS_QOS_POLICY_ID:
      return "LIVELINESS";
    case DDS_PARTITION_QOS_POLICY_ID:
      return "PARTITION";
    case DDS_RELIABILITY_QOS_POLICY_ID:
      return "RELIABILITY";
    case DDS_DESTINATIONORDER_QOS_POLICY_ID:
      return "DESTINATION_ORDER";
    case DDS_HISTORY_QOS_POLICY_ID:
      return "HISTORY";
    case DDS_RESOURCELIMITS_QOS_POLICY_ID:
      return "RESOURCE_LIMITS";
    case DDS_DATA_REPRESENTATION_QOS_POLICY_ID:
      return "DATA_REPRESENTATION";
    case DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID:
      // What an old subscriber of state or tips meets (their types became
      // sequences): say so, not only the policy's name.
      return "TYPE_CONSISTENCY_ENFORCEMENT (the two sides' types differ: one was built from another "
             "strainflow_types.idl or ros2_types.idl; rebuild it against this strainflow's)";
    default:
      return "UNKNOWN_POLICY";
  }
}

std::string take_scan_block(const strainflow_ScanBlock& s, size_t channels, std::vector<uint64_t>& seq,
                            std::vector<int64_t>& t, std::vector<double>& samples) {
  const uint64_t n = s.count;
  if (s.channel_count != channels)
    return "a ScanBlock of robot " + std::to_string(s.robot_id) + " has " + std::to_string(s.channel_count) +
           " channels, this driver expects " + std::to_string(channels) +
           " (the publisher's channels and extra must match this node's)";
  if (s.seq._length != n || s.t_acq_ns._length != n || s.samples._length != n * channels ||
      (n && (!s.seq._buffer || !s.t_acq_ns._buffer || (channels && !s.samples._buffer))))
    return "a ScanBlock of robot " + std::to_string(s.robot_id) + " says " + std::to_string(n) + " scans but carries " +
           std::to_string(s.seq._length) + " sequence numbers, " + std::to_string(s.t_acq_ns._length) + " times and " +
           std::to_string(s.samples._length) + " samples";
  seq.assign(s.seq._buffer, s.seq._buffer + n);
  t.assign(s.t_acq_ns._buffer, s.t_acq_ns._buffer + n);
  samples.assign(s.samples._buffer, s.samples._buffer + s.samples._length);
  return "";
}

std::string bad_partition(const std::string& partition) {
  if (partition.size() > kMaxPartition)
    return "a partition name of " + std::to_string(partition.size()) + " characters, more than " +
           std::to_string(kMaxPartition);
  for (const char c : partition)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return "a partition name with a control character";
  return "";
}

Endpoint::Endpoint(uint32_t domain, const std::string& partition, Topic topic, const QosSpec& q, bool writer, bool pack)
    : writer_(writer), topic_(topic), partition_(partition), user_data_(q.user_data) {
  if (domain > kMaxDomain)
    throw std::invalid_argument("DDS domain " + std::to_string(domain) + ": expected 0.." + std::to_string(kMaxDomain));
  if (const std::string why = bad_partition(partition); !why.empty()) throw std::invalid_argument(why);
  part_ = std::make_unique<Participant>(domain, pack);
  const dds_entity_t pp = part_->get();
  {
    const dds_entity_t tp = check(dds_create_topic(pp, descriptor(topic), topic_name(topic), nullptr, nullptr),
                                  std::string("dds_create_topic(") + topic_name(topic) + ")");
    dds_qos_t* pq = dds_create_qos();
    if (!partition.empty()) dds_qset_partition1(pq, partition.c_str());
    const dds_entity_t group = writer ? dds_create_publisher(pp, pq, nullptr) : dds_create_subscriber(pp, pq, nullptr);
    dds_delete_qos(pq);
    check(group, writer ? "dds_create_publisher" : "dds_create_subscriber");
    dds_qos_t* qos = make_qos(q);
    rw_ = writer ? dds_create_writer(group, tp, qos, nullptr) : dds_create_reader(group, tp, qos, nullptr);
    dds_delete_qos(qos);
    check(rw_, std::string(writer ? "dds_create_writer(" : "dds_create_reader(") + topic_name(topic) + ")");
    check_rc(dds_set_status_mask(rw_, writer ? (DDS_OFFERED_INCOMPATIBLE_QOS_STATUS | DDS_PUBLICATION_MATCHED_STATUS)
                                             : (DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS |
                                                DDS_SUBSCRIPTION_MATCHED_STATUS | DDS_DATA_AVAILABLE_STATUS)),
             "dds_set_status_mask");
    // Writers that say who they are watch discovery for a twin.
    if (writer && !user_data_.empty())
      publications_ = check(dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                            "dds_create_reader(DCPSPublication)");
  }  // a throw above deletes part_, and with it everything created under it
}

Endpoint::~Endpoint() = default;

Participant::Participant(uint32_t domain, bool pack) : hold_(domain, pack) {
  pp_ = check(dds_create_participant(domain, nullptr, nullptr),
              "dds_create_participant(domain " + std::to_string(domain) + ")");
}

Participant::~Participant() { dds_delete(pp_); }

// Domains this process created explicitly (for write batching), with how
// many endpoints use each: deleting a domain entity deletes every
// participant in it, so the last endpoint out deletes it, never the first
// (several pipelines in one process: --robots, the Python module).
namespace {
struct Domains {
  std::mutex mu;
  std::map<uint32_t, std::pair<dds_entity_t, int>> held;  // the domain entity, its endpoints
};
Domains& domains() {
  static Domains d;
  return d;
}
}  // namespace

DomainHold::DomainHold(uint32_t domain, bool pack) : domain_(domain) {
  Domains& ds = domains();
  std::lock_guard<std::mutex> lock(ds.mu);
  auto it = ds.held.find(domain);
  if (it == ds.held.end() && pack) {
    // The user's configuration (CYCLONEDDS_URI), then write batching.
    const char* uri = std::getenv("CYCLONEDDS_URI");
    const std::string cfg =
        std::string(uri && *uri ? std::string(uri) + "," : "") + "<Internal><WriteBatch>true</WriteBatch></Internal>";
    const dds_entity_t d = dds_create_domain(domain, cfg.c_str());
    if (d <= 0) return;  // the domain exists already in this process (implicitly): its settings hold
    it = ds.held.emplace(domain, std::make_pair(d, 0)).first;
  }
  if (it == ds.held.end()) return;
  ++it->second.second;
  held_ = true;
}

DomainHold::~DomainHold() {
  if (!held_) return;
  Domains& ds = domains();
  std::lock_guard<std::mutex> lock(ds.mu);
  auto it = ds.held.find(domain_);
  if (it == ds.held.end() || --it->second.second > 0) return;
  dds_delete(it->second.first);
  ds.held.erase(it);
}

std::string Endpoint::twin_writer() {
  if (publications_ <= 0) return "";
  dds_guid_t mine{};
  if (dds_get_guid(rw_, &mine) != DDS_RETCODE_OK) return "";
  void* buf[16] = {};
  dds_sample_info_t info[16];
  const dds_return_t n = dds_take(publications_, buf, info, 16, 16);
  std::string found;
  for (dds_return_t k = 0; k < n; ++k) {
    if (!info[k].valid_data || !found.empty()) continue;
    const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(buf[k]);
    if (std::memcmp(&e->key, &mine, sizeof mine) == 0 || !e->topic_name ||
        std::strcmp(e->topic_name, topic_name(topic_)) != 0)
      continue;
    void* ud = nullptr;
    size_t sz = 0;
    const bool same = e->qos && dds_qget_userdata(e->qos, &ud, &sz) && sz == user_data_.size() &&
                      std::memcmp(ud, user_data_.data(), sz) == 0;
    dds_free(ud);
    uint32_t np = 0;
    char** ps = nullptr;
    bool in_partition = partition_.empty();
    if (e->qos && dds_qget_partition(e->qos, &np, &ps)) {
      in_partition = np == 0 ? partition_.empty() : false;
      for (uint32_t i = 0; i < np; ++i) {
        in_partition = in_partition || partition_ == ps[i];
        dds_free(ps[i]);
      }
      dds_free(ps);
    }
    if (same && in_partition) {
      char guid[40];
      std::snprintf(guid, sizeof guid, "%02x%02x%02x%02x%02x%02x%02x%02x", e->participant_key.v[0],
                    e->participant_key.v[1], e->participant_key.v[2], e->participant_key.v[3], e->participant_key.v[4],
                    e->participant_key.v[5], e->participant_key.v[6], e->participant_key.v[7]);
      found = std::string("another writer (participant ") + guid + "...) publishes " + user_data_ + " on " +
              topic_name(topic_) + (partition_.empty() ? "" : " in partition " + partition_) +
              ": its samples and these mix (give each its own robot_id, partition or domain)";
    }
  }
  if (n > 0) dds_return_loan(publications_, buf, n);
  return found;
}

const char* Endpoint::incompatible_qos() {
  // Another partition is not a fault: partitions are how a fleet's
  // endpoints choose whom they talk to.
  if (writer_) {
    dds_offered_incompatible_qos_status_t st;
    if (dds_get_offered_incompatible_qos_status(rw_, &st) == DDS_RETCODE_OK && st.total_count_change > 0 &&
        st.last_policy_id != DDS_PARTITION_QOS_POLICY_ID)
      return policy_name(st.last_policy_id);
  } else {
    dds_requested_incompatible_qos_status_t st;
    if (dds_get_requested_incompatible_qos_status(rw_, &st) == DDS_RETCODE_OK && st.total_count_change > 0 &&
        st.last_policy_id != DDS_PARTITION_QOS_POLICY_ID)
      return policy_name(st.last_policy_id);
  }
  return nullptr;
}

bool Endpoint::wait_matched(uint32_t n, double timeout_ms) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double, std::milli>(timeout_ms);
  for (;;) {
    uint32_t count = 0;
    if (writer_) {
      dds_publication_matched_status_t st;
      if (dds_get_publication_matched_status(rw_, &st) == DDS_RETCODE_OK) count = st.current_count;
    } else {
      dds_subscription_matched_status_t st;
      if (dds_get_subscription_matched_status(rw_, &st) == DDS_RETCODE_OK) count = st.current_count;
    }
    if (count >= n) return true;
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace sf::dds
