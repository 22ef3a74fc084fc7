// SPDX-License-Identifier: Apache-2.0
// strainflow's scans in MCAP: what the mcap sink writes, convert and replay
// read.
// The file is a ROS 2 bag (profile ros2, every message CDR with a ros2msg
// schema, the metadata record rosbag2):
//   /<ns>/scans  one pipeline block per message, strainflow_msgs/msg/
//            ScanBlock (kScanMsg: seq, t_ns, flags, channels, samples):
//            binary, so every double reads back to the bit. Files written
//            before (JSON /scans, {"n", "seq": [...], "t_ns": [...],
//            "flags": [...], "values": {channel: [...]}}, or CDR /scans
//            with no namespace) still read: the scans are the channel of
//            that schema, or the JSON /scans.
//   the arm's topics (formats/ros2/ros2_bag.hpp), when the run has them.
// The recording's header travels as the metadata record "strainflow"
// (channels, units, calibration, the clock offset) and the attachments
// robot.yaml and graph.yaml. log_time is the acquisition time (the first
// scan's, on the Unix epoch), publish_time the host's when written.
#pragma once

#include <strainflow/mcap.hpp>
#include <strainflow/recording.hpp>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace sf::mcap {

inline constexpr const char* kScansTopic = "/scans";  // the JSON layout's, and CDR's before namespaces
inline constexpr const char* kHeaderMetadata = "strainflow";

inline constexpr const char* kScanSchemaName = "strainflow_msgs/msg/ScanBlock";
extern const char* const kScanMsg;  // its ros2msg text

// The /scans message of a block in CDR (into `out`), and back ("" or why
// it is refused: every length checked, the channels exactly the header's).
void encode_block_cdr(const rec::BlockData& b, const std::vector<std::string>& channels, std::string& out);
std::string decode_block_cdr(const std::string& data, const std::vector<std::string>& channels, rec::BlockData& out);
// A /scans message of the JSON layout files were written in before CDR.
std::string decode_block(const std::string& json, const std::vector<std::string>& channels, rec::BlockData& out);

// ROS 2's QoS profile as rosbag2 keeps it per topic (offered_qos_profiles,
// a YAML list of one): keep last `depth`, reliable or best effort,
// volatile, no deadline, lifespan or liveliness limits.
std::string qos_profiles_yaml(bool reliable, int depth);

// What makes the file a ROS 2 bag (profile ros2, the metadata rosbag2).
struct BagOptions {
  std::string ns = "strainflow";  // the topics' ROS 2 namespace: /<ns>/scans
  std::string file_name;          // the file's name as the bag's metadata lists it ("": the path's last part)
};

// Writes a recording's header and then its blocks as /<ns>/scans; other
// topics are added with add_topic(). log_time is the scans' acquisition
// time on the Unix epoch when the header knows the clock's offset
// (h.mono_to_epoch_ns), else the acquisition clock's own.
class ScanWriter {
 public:
  ScanWriter(const std::string& path, const rec::Header& h, WriterOptions opts, BagOptions bag = {});
  void write(const rec::BlockData& b);  // throws naming the file
  // A ROS 2 topic of messages in CDR: `type` (pkg/msg/Name), its ros2msg
  // text (a schema once per type), the QoS it was offered with.
  uint16_t add_topic(const std::string& topic, const std::string& type, const std::string& msg_text,
                     const std::string& qos_yaml);
  Writer& writer() { return w_; }
  // The metadata rosbag2 (every topic, its type, QoS and count), then the
  // summary and the footer.
  void close();

 private:
  struct Topic {
    std::string name, type, qos;
    uint16_t channel = 0;
  };
  rec::Header h_;
  Writer w_;
  BagOptions bag_;
  std::string buf_;  // a message's bytes, reused
  uint16_t scans_ = 0;
  uint32_t sequence_ = 0;
  std::vector<Topic> topics_;
  std::map<std::string, uint16_t> schemas_;  // type -> schema id
};

// The /scans of an MCAP file, as a recording reads.
class ScanReader : public rec::BlockSource {
 public:
  // throws: not MCAP, no strainflow header. With `salvage`, a damaged
  // stretch of a finished file is skipped (damage(), lost_scans()).
  explicit ScanReader(const std::string& path, bool salvage = false);
  const rec::Header& header() const override { return h_; }
  rec::ReadStatus next(rec::BlockData& out) override;
  std::string truncation() const override { return r_.truncation(); }
  const std::vector<std::string>& damage() const override { return damage_; }
  uint64_t lost_scans() const override { return lost_; }
  uint64_t offset() const override { return r_.offset(); }
  uint64_t size() const override { return r_.size(); }
  const Reader& mcap() const { return r_; }

 private:
  bool read_header();  // until the metadata record; false if the file has none before its first /scans
  bool is_scans(const Channel& c);
  int scans_channel_ = -1;
  std::string path_;
  Reader r_;
  rec::Header h_;
  Message pending_;
  bool has_pending_ = false;
  rec::ReadStatus pending_status_ = rec::ReadStatus::kBlock;
  // Salvage: the reader's damage, each with the sequence numbers it lost.
  void account_damage(const rec::BlockData* next_block);
  std::vector<std::string> damage_;
  uint64_t lost_ = 0, last_seq_ = 0;
  bool any_block_ = false;
};

// A recording of either kind, by its content: .sfrec (with `salvage`) or MCAP.
std::unique_ptr<rec::BlockSource> open_recording(const std::string& path, bool salvage);
bool is_recording(const std::string& path);

}  // namespace sf::mcap
