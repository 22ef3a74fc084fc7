// The strainflow recording format (.sfrec): raw scans, append-only.
//
//   file   = file header, then blocks
//   header = magic "SFREC\0\0\1" (8 bytes), u32 field count, fields, u32 CRC-32
//            of everything before it; a field = u32 key length, key bytes,
//            u32 value length, value bytes. Keys: channels (comma-separated),
//            units (comma-separated, one per channel), calibration, robot (the
//            robot file's text), graph (the graph that produced it, after --set).
//   block  = u32 magic "SFBK", u32 scans n, u32 channels c, u32 zero,
//            u64 seq[n], i64 t_ns[n], u32 flags[n], u32 zero if n is odd,
//            double samples[n][c] (scan-major), u32 CRC-32 of the block
//            from its magic to its last sample.
// All integers and doubles little-endian (the host's; big-endian hosts are
// refused). A block is written whole or not at all as far as a reader can
// tell: a cut anywhere leaves a tail that fails its length or CRC check,
// and the reader reports it instead of reading it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sf::rec {

inline constexpr char kMagic[8] = {'S', 'F', 'R', 'E', 'C', 0, 0, 1};
inline constexpr uint32_t kBlockMagic = 0x4B424653;  // "SFBK"

uint32_t crc32(const void* data, size_t n, uint32_t crc = 0);

struct Header {
  std::vector<std::string> channels, units;
  std::string calibration, robot, graph;
};

// The SI unit of a channel of docs/model.md section 2, by its name.
std::string unit_of(const std::string& channel);

struct BlockData {
  uint32_t n = 0, channels = 0;
  std::vector<uint64_t> seq;
  std::vector<int64_t> t_ns;
  std::vector<uint32_t> flags;
  std::vector<double> samples;  // n x channels, scan-major
};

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

class Reader {
 public:
  explicit Reader(const std::string& path);  // reads and checks the header; throws
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  const Header& header() const { return header_; }

  enum class Status { kBlock, kEnd, kTruncated };
  // The next block. kTruncated: the file ends inside a block (a crash cut
  // it); truncation() says where. A CRC mismatch in a complete block that
  // is not the file's tail throws (corruption, not a cut).
  Status next(BlockData& out);
  std::string truncation() const { return truncation_; }
  uint64_t blocks_read() const { return blocks_; }
  uint64_t offset() const { return offset_; }
  uint64_t size() const { return size_; }

  static bool is_recording(const std::string& path);

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  Header header_;
  uint64_t offset_ = 0, size_ = 0, blocks_ = 0;
  std::string truncation_;
  std::vector<unsigned char> buf_;
};

}  // namespace sf::rec
