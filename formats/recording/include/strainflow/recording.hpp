// SPDX-License-Identifier: Apache-2.0
// The strainflow recording format (.sfrec): raw scans, append-only.
//
//   file   = file header, then blocks
//   header = magic "SFREC\0\0\2" (8 bytes; version 1 files, "SFREC\0\0\1",
//            are still read), u32 field count, fields, u32 CRC-32
//            of everything before it; a field = u32 key length, key bytes,
//            u32 value length, value bytes. Keys: channels (comma-separated),
//            units (comma-separated, one per channel), calibration, robot (the
//            robot file's text), graph (the graph that produced it, after --set).
//   block  = u32 magic "SFBK", u32 scans n, u32 channels c, u32 CRC-32 of
//            those 12 bytes (version 1: zero), u64 seq[n], i64 t_ns[n],
//            u32 flags[n], u32 zero if n is odd, double samples[n][c]
//            (scan-major), u32 CRC-32 of the block from its magic to its
//            last sample.
// All integers and doubles little-endian (the host's; big-endian hosts are
// refused).
//
// What a reader guarantees (version 2):
//  - Every byte of a block, its header fields included, is covered by a
//    checksum; the block header's own CRC means a damaged scan count can
//    never be mistaken for a block running past the end of the file.
//  - A cut (the file ends inside a block, as after a crash or a full disk)
//    is kTruncated: every whole block before it is read, and truncation()
//    says where.
//  - Damage (a block whose header or contents fail their CRC, with or
//    without bytes after it, or a cut inside the file header) is an error
//    naming the block number, the byte offset and the last good sequence
//    number: never read as a cut, never read silently.
//  - With salvage, a damaged stretch is skipped: the reader resynchronises
//    at the next block whose magic, header CRC and CRC all hold, and
//    damage() reports each skipped stretch: its bytes and the sequence
//    numbers lost (between the last good block before and the first after).
#pragma once

#include <strainflow/abi.h>

#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sf::rec {

inline constexpr char kMagic[8] = {'S', 'F', 'R', 'E', 'C', 0, 0, 2};
inline constexpr char kMagicV1[8] = {'S', 'F', 'R', 'E', 'C', 0, 0, 1};
inline constexpr uint32_t kBlockMagic = 0x4B424653;  // "SFBK"

uint32_t crc32(const void* data, size_t n, uint32_t crc = 0);

struct Header {
  std::vector<std::string> channels, units;
  std::string calibration, robot, graph;
  // What to add to a scan's t_ns (CLOCK_MONOTONIC, the acquisition clock)
  // for the Unix epoch, as the writer measured it at start; 0 when not
  // known (a Scan CSV, or a file written before it was kept).
  int64_t mono_to_epoch_ns = 0;
};

// The clock offset as a header keeps it (decimal text) and back: false
// when `text` is not a whole int64.
std::string epoch_offset_text(int64_t ns);
bool parse_epoch_offset(const std::string& text, int64_t& ns);
// CLOCK_MONOTONIC to the Unix epoch, measured now.
int64_t measure_epoch_offset_ns();
// The time now on the Unix epoch, ns (what MCAP's publish_time is).
uint64_t epoch_now_ns();

// A channel's unit: sf::channels::unit_of (<strainflow/channel_roles.hpp>).

// A header's lists as text and back: comma-separated, an empty item kept
// ("a,,b" is three items; "" none).
std::string join_list(const std::vector<std::string>& v);
std::vector<std::string> split_list(const std::string& s);

struct BlockData {
  uint32_t n = 0, channels = 0;
  std::vector<uint64_t> seq;
  std::vector<int64_t> t_ns;
  std::vector<uint32_t> flags;
  std::vector<double> samples;  // n x channels, scan-major
};

// For a sink that records every channel it sees (record, mcap): the
// header (names, units, the graph and robot texts) and the columns.
// `robot`: the sink's, for its joints' units.
void header_from_binding(const sf_binding& b, const std::string& calibration, Header& h, std::vector<int32_t>& cols,
                         const sf_robot* robot = nullptr);
// A pipeline block into `d`: seq, t_ns, the OR of the path's flags, and the
// columns `cols` scan-major.
void from_block(const sf_block& b, const sf_binding& binding, const std::vector<int32_t>& cols, BlockData& d);

class Writer {
 public:
  // Creates (truncates) `path` and writes the header; throws with the path.
  Writer(const std::string& path, const Header& h, double sync_s);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  // Appends one block; fdatasync()s when the last sync is sync_s old.
  // Returns "" or the error (the hot path reports, it does not throw).
  std::string write(const BlockData& b);
  std::string sync();  // flush and fdatasync now
  uint64_t blocks() const { return blocks_; }

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  double sync_s_;
  int64_t last_sync_ns_ = 0;
  uint64_t blocks_ = 0;
  std::vector<unsigned char> buf_;
};

// What replay and convert read scans from: a recording (.sfrec, Reader
// below) or an MCAP file (strainflow/mcap_scans.hpp).
enum class ReadStatus { kBlock, kEnd, kTruncated };
class BlockSource {
 public:
  virtual ~BlockSource() = default;
  virtual const Header& header() const = 0;
  // The next block; kTruncated: the file ends early (a crash cut it),
  // truncation() says where. Damage throws.
  virtual ReadStatus next(BlockData& out) = 0;
  virtual std::string truncation() const = 0;
  virtual const std::vector<std::string>& damage() const = 0;  // salvage reports
  virtual uint64_t lost_scans() const = 0;
  virtual uint64_t offset() const = 0;  // bytes read so far (progress)
  virtual uint64_t size() const = 0;
};

// A damaged block (not a cut): what() names the block, the byte offset and
// the sequence numbers affected.
class DamageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Reader : public BlockSource {
 public:
  // Reads and checks the header; throws. With `salvage`, damaged blocks are
  // skipped (see damage()) instead of throwing DamageError.
  explicit Reader(const std::string& path, bool salvage = false);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  const Header& header() const override { return header_; }

  using Status = ReadStatus;
  // The next block. kTruncated: the file ends inside a block (a crash cut
  // it); truncation() says where. A damaged block throws DamageError, or,
  // with salvage, is skipped and reported in damage().
  Status next(BlockData& out) override;
  std::string truncation() const override { return truncation_; }
  // Salvage: one line per damaged stretch skipped, with the sequence
  // numbers lost; and their count.
  const std::vector<std::string>& damage() const override { return damage_; }
  uint64_t lost_scans() const override { return lost_scans_; }
  uint64_t blocks_read() const { return blocks_; }
  uint64_t offset() const override { return offset_; }
  uint64_t size() const override { return size_; }

  // The file starts as a recording does (also when it is cut inside the
  // magic: the reader then refuses it, rather than it passing for a CSV).
  static bool is_recording(const std::string& path);

 private:
  void read_header();
  enum class Check { kGood, kCut, kDamaged };
  Check check_block(uint64_t at, std::string& why);  // reads the block at `at` into buf_
  uint64_t resync(uint64_t from);                    // the next good block's offset, or size_
  void decode(BlockData& out);

  std::string path_;
  std::FILE* f_ = nullptr;
  Header header_;
  int version_ = 2;
  bool salvage_ = false;
  uint64_t offset_ = 0, size_ = 0, blocks_ = 0;
  bool have_last_seq_ = false;
  uint64_t last_seq_ = 0;           // of the last good block, for damage reports
  uint64_t pending_damage_at_ = 0;  // salvage: where a skipped stretch began (0: none)
  std::string truncation_;
  std::vector<std::string> damage_;
  uint64_t lost_scans_ = 0;
  std::vector<unsigned char> buf_;
};

}  // namespace sf::rec
