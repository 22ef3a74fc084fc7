// SPDX-License-Identifier: Apache-2.0
// What the dds sink, the dds driver and `strainflow echo` share: topics,
// QoS from parameters, and error handling. Every dds_* return is checked;
// a failure becomes an exception whose message has dds_strretcode's text
// (only at start-up; the hot path turns it into a status code).
#pragma once

#include <dds/dds.h>
#include <strainflow/abi.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "strainflow_types.h"

namespace sf::dds {

enum class Topic { kState, kTips, kRaw, kStats };

Topic parse_topic(const std::string& name);  // state | tips | raw | stats
const char* topic_name(Topic t);             // the DDS topic name
const dds_topic_descriptor_t* descriptor(Topic t);

struct QosSpec {
  std::string profile = "reliable";  // sensor: best effort, keep last; reliable: reliable, keep all
  std::string reliability = "default", durability = "volatile";
  long long depth = 0;         // history depth (0: the profile's)
  double deadline_ms = 0;      // 0: none
  double max_block_ms = 1000;  // reliable writers: longest a write may wait for readers
  std::string user_data;       // writers: what discovery tells others of this writer ("" for none)
};
dds_qos_t* make_qos(const QosSpec& q);  // caller dds_delete_qos()es it

[[noreturn]] void fail(const std::string& what, dds_return_t rc);
inline dds_entity_t check(dds_entity_t e, const std::string& what) {
  if (e < 0) fail(what, e);
  return e;
}
inline void check_rc(dds_return_t rc, const std::string& what) {
  if (rc < 0) fail(what, rc);
}
const char* policy_name(uint32_t id);

// Cyclone accepts domain ids 0..230; a partition name is a short printable
// string (a very long one crashes libddsc 0.10). "" if fine, else why not.
inline constexpr uint32_t kMaxDomain = 230;
inline constexpr size_t kMaxPartition = 256;
std::string bad_partition(const std::string& partition);

// A received block of raw scans into its sequence numbers, times and
// samples (scan-major), if it is consistent: `channels` channels as this
// reader expects, and every sequence as long as its counts say. Returns ""
// or why it is refused (a hostile or mismatched publisher).
std::string take_scan_block(const strainflow_ScanBlock& s, size_t channels, std::vector<uint64_t>& seq,
                            std::vector<int64_t>& t, std::vector<double>& samples);

// Every participant of this process on `domain` holds one of these while
// it lives. With `pack`, the first creates the domain explicitly with
// Cyclone's WriteBatch (a domain-wide setting, so only if nothing in this
// process uses the domain yet); deleting a domain deletes every participant
// in it, so the last hold released deletes it, never the first (several
// pipelines in one process: --robots, the Python module).
class DomainHold {
 public:
  DomainHold(uint32_t domain, bool pack);
  ~DomainHold();
  DomainHold(const DomainHold&) = delete;
  DomainHold& operator=(const DomainHold&) = delete;

 private:
  uint32_t domain_;
  bool held_ = false;
};

// A participant on `domain`, holding the domain while it lives; deleting it
// deletes every entity created under it.
class Participant {
 public:
  explicit Participant(uint32_t domain, bool pack = false);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  dds_entity_t get() const { return pp_; }

 private:
  DomainHold hold_;  // first in, last out: outlives the participant
  dds_entity_t pp_ = 0;
};

// A participant with a publisher or subscriber in one partition. Deleting
// the participant deletes everything under it.
class Endpoint {
 public:
  // pack: writes queue in the writer until dds_write_flush (Cyclone's
  // WriteBatch, set on the domain this creates; it is a domain-wide setting,
  // so it holds only if this is the first user of the domain in the process;
  // the domain lives until the last endpoint using it is deleted).
  Endpoint(uint32_t domain, const std::string& partition, Topic topic, const QosSpec& qos, bool writer,
           bool pack = false);
  ~Endpoint();
  Endpoint(const Endpoint&) = delete;
  Endpoint& operator=(const Endpoint&) = delete;
  dds_entity_t entity() const { return rw_; }
  dds_entity_t participant() const { return part_->get(); }
  // A new incompatible-QoS event since the last call: the policy's name, else nullptr.
  const char* incompatible_qos();
  // Waits until at least n matching endpoints exist or timeout_ms passes.
  bool wait_matched(uint32_t n, double timeout_ms);
  // Writers: another writer, discovered since the last call, of this
  // topic in this partition whose user data equals this one's (the same
  // robot id): a line naming it, else "". Never blocks.
  std::string twin_writer();

 private:
  bool writer_ = false;
  Topic topic_ = Topic::kState;
  std::string partition_, user_data_;
  std::unique_ptr<Participant> part_;  // rw_ and publications_ live under it
  dds_entity_t rw_ = 0, publications_ = 0;
};

}  // namespace sf::dds
