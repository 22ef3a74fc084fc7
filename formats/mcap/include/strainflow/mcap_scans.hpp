// SPDX-License-Identifier: Apache-2.0
// strainflow's scans in MCAP: what the mcap sink writes, convert and replay
// read.
//   /scans   one pipeline block per message, in CDR (ROS 2's wire form,
//            message encoding "cdr") with the ros2msg schema
//            strainflow_msgs/msg/ScanBlock (kScanMsg: seq, t_ns, flags,
//            channels, samples): binary, so every double reads back to
//            the bit. Files written before (JSON, {"n", "seq": [...],
//            "t_ns": [...], "flags": [...], "values": {channel: [...]}})
//            still read.
//   /eecp, /tips, /stats  JSON (the mcap sink, when those channels are there)
// The recording's header travels as the metadata record "strainflow"
// (channels, units, calibration, the clock offset) and the attachments
// robot.yaml and graph.yaml. log_time is the acquisition time (the first
// scan's, on the Unix epoch), publish_time the host's when written.
#pragma once

#include <strainflow/mcap.hpp>
#include <strainflow/recording.hpp>

#include <memory>
#include <string>
#include <vector>

namespace sf::mcap {

inline constexpr const char* kScansTopic = "/scans";
inline constexpr const char* kHeaderMetadata = "strainflow";

inline constexpr const char* kScanSchemaName = "strainflow_msgs/msg/ScanBlock";
extern const char* const kScanMsg;  // its ros2msg text

// The /scans message of a block in CDR (into `out`), and back ("" or why
// it is refused: every length checked, the channels exactly the header's).
void encode_block_cdr(const rec::BlockData& b, const std::vector<std::string>& channels, std::string& out);
std::string decode_block_cdr(const std::string& data, const std::vector<std::string>& channels, rec::BlockData& out);
// A /scans message of the JSON layout files were written in before CDR.
std::string decode_block(const std::string& json, const std::vector<std::string>& channels, rec::BlockData& out);

// Writes a recording's header and then its blocks as /scans; other
// channels may be added with writer().
class ScanWriter {
 public:
  // mono_to_epoch_ns: added to each scan's t_ns for log_time (0 keeps it).
  ScanWriter(const std::string& path, const rec::Header& h, WriterOptions opts, int64_t mono_to_epoch_ns);
  void write(const rec::BlockData& b);  // throws naming the file
  Writer& writer() { return w_; }
  void close() { w_.close(); }

 private:
  rec::Header h_;
  Writer w_;
  std::string buf_;  // a message's bytes, reused
  uint16_t scans_ = 0;
  uint32_t sequence_ = 0;
  int64_t offset_ns_ = 0;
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
