// SPDX-License-Identifier: Apache-2.0
#include <unistd.h>
#include <zlib.h>
#include <strainflow/channel_roles.hpp>
#include <strainflow/recording.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <ctime>

namespace sf::rec {

static_assert(sizeof(double) == 8, "IEEE doubles");

namespace {

bool little_endian() {
  const uint32_t x = 1;
  unsigned char c;
  std::memcpy(&c, &x, 1);
  return c == 1;
}

int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void put_bytes(std::vector<unsigned char>& b, const void* p, size_t n) {
  const size_t at = b.size();
  b.resize(at + n);
  if (n) std::memcpy(b.data() + at, p, n);
}
template <class T>
void put(std::vector<unsigned char>& b, const T& v) {
  put_bytes(b, &v, sizeof v);
}
void put_str(std::vector<unsigned char>& b, const std::string& s) {
  put(b, static_cast<uint32_t>(s.size()));
  put_bytes(b, s.data(), s.size());
}

// A block's bytes without its trailing CRC (64-bit: n and c are a file's
// words, and 2^32 x 2^32 must not wrap).
uint64_t block_bytes(uint32_t n, uint32_t c) {
  return 16 + static_cast<uint64_t>(n) * (8 + 8 + 4) + (n % 2 ? 4 : 0) + static_cast<uint64_t>(n) * c * 8;
}

}  // namespace

std::string join_list(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
  return s;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  if (s.empty()) return out;
  size_t p = 0;
  for (;;) {
    const size_t c = s.find(',', p);
    out.push_back(s.substr(p, c == std::string::npos ? std::string::npos : c - p));
    if (c == std::string::npos) return out;
    p = c + 1;
  }
}

void header_from_binding(const sf_binding& b, const std::string& calibration, Header& h, std::vector<int32_t>& cols,
                         const sf_robot* robot) {
  h = Header{};
  cols.clear();
  for (uint32_t k = 0; k < b.n_visible; ++k) {
    h.channels.push_back(b.visible_names[k]);
    h.units.push_back(channels::unit_of(b.visible_names[k], robot));
    cols.push_back(b.visible_cols[k]);
  }
  h.calibration = calibration;
  h.robot = b.robot_yaml ? b.robot_yaml : "";
  h.graph = b.graph_yaml ? b.graph_yaml : "";
}

void from_block(const sf_block& b, const sf_binding& binding, const std::vector<int32_t>& cols, BlockData& d) {
  const size_t c = cols.size();
  d.n = b.n;
  d.channels = static_cast<uint32_t>(c);
  d.seq.assign(b.seq, b.seq + b.n);
  d.t_ns.assign(b.t_ns, b.t_ns + b.n);
  d.flags.assign(b.n, 0);
  for (uint32_t f = 0; f < binding.n_visible_flags; ++f) {
    const uint32_t* fl = b.flags + static_cast<size_t>(binding.visible_flag_cols[f]) * b.capacity;
    for (uint32_t i = 0; i < b.n; ++i) d.flags[i] |= fl[i];
  }
  d.samples.resize(static_cast<size_t>(b.n) * c);
  for (size_t k = 0; k < c; ++k) {
    const double* x = b.data + static_cast<size_t>(cols[k]) * b.capacity;
    for (uint32_t i = 0; i < b.n; ++i) d.samples[i * c + k] = x[i];
  }
}

std::string epoch_offset_text(int64_t ns) { return std::to_string(ns); }

bool parse_epoch_offset(const std::string& text, int64_t& ns) {
  int64_t v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end) return false;
  ns = v;
  return true;
}

int64_t measure_epoch_offset_ns() {
  timespec rt, mt;
  clock_gettime(CLOCK_REALTIME, &rt);
  clock_gettime(CLOCK_MONOTONIC, &mt);
  return (int64_t{rt.tv_sec} - mt.tv_sec) * 1'000'000'000 + (rt.tv_nsec - mt.tv_nsec);
}

uint64_t epoch_now_ns() {
  timespec rt;
  clock_gettime(CLOCK_REALTIME, &rt);
  return static_cast<uint64_t>(rt.tv_sec) * 1'000'000'000 + static_cast<uint64_t>(rt.tv_nsec);
}

uint32_t crc32(const void* data, size_t n, uint32_t crc) {
  // zlib's CRC-32 (IEEE 802.3, reflected, as MCAP and the recordings use).
  return static_cast<uint32_t>(::crc32_z(crc, static_cast<const Bytef*>(data), n));
}

Writer::Writer(const std::string& path, const Header& h, double sync_s) : path_(path), sync_s_(sync_s) {
  if (!little_endian()) throw std::runtime_error(path + ": recordings are little-endian; this host is not");
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw std::runtime_error("cannot create '" + path + "': " + std::strerror(errno));
  std::vector<unsigned char> b;
  put_bytes(b, kMagic, 8);
  std::vector<std::pair<std::string, std::string>> fields = {{"channels", join_list(h.channels)},
                                                             {"units", join_list(h.units)},
                                                             {"calibration", h.calibration},
                                                             {"robot", h.robot},
                                                             {"graph", h.graph}};
  // Readers before it ignore a key they do not know.
  if (h.mono_to_epoch_ns != 0) fields.emplace_back("mono_to_epoch_ns", epoch_offset_text(h.mono_to_epoch_ns));
  put(b, static_cast<uint32_t>(fields.size()));
  for (const auto& [k, v] : fields) {
    put_str(b, k);
    put_str(b, v);
  }
  put(b, crc32(b.data(), b.size()));
  std::string e =
      std::fwrite(b.data(), 1, b.size(), f_) != b.size() ? "writing '" + path + "': " + std::strerror(errno) : sync();
  if (!e.empty()) {  // no destructor runs after a throwing constructor: close here
    std::fclose(f_);
    f_ = nullptr;
    throw std::runtime_error(e);
  }
}

Writer::~Writer() {
  if (f_) {
    sync();
    std::fclose(f_);
  }
}

std::string Writer::write(const BlockData& d) {
  buf_.clear();
  put(buf_, kBlockMagic);
  put(buf_, d.n);
  put(buf_, d.channels);
  put(buf_, crc32(buf_.data(), 12));  // the block header's own CRC
  put_bytes(buf_, d.seq.data(), 8 * static_cast<size_t>(d.n));
  put_bytes(buf_, d.t_ns.data(), 8 * static_cast<size_t>(d.n));
  put_bytes(buf_, d.flags.data(), 4 * static_cast<size_t>(d.n));
  if (d.n % 2) put(buf_, static_cast<uint32_t>(0));
  put_bytes(buf_, d.samples.data(), 8 * static_cast<size_t>(d.n) * d.channels);
  put(buf_, crc32(buf_.data(), buf_.size()));
  if (std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size())
    return "writing '" + path_ + "': " + std::strerror(errno);
  ++blocks_;
  if (static_cast<double>(mono_ns() - last_sync_ns_) * 1e-9 >= sync_s_) return sync();
  return "";
}

std::string Writer::sync() {
  if (std::fflush(f_) != 0 || fdatasync(fileno(f_)) != 0) return "syncing '" + path_ + "': " + std::strerror(errno);
  last_sync_ns_ = mono_ns();
  return "";
}

bool Reader::is_recording(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char m[8] = {};
  const size_t got = std::fread(m, 1, 8, f);
  std::fclose(f);
  // "SFREC\0\0" and a version; or a file cut inside those bytes.
  return got > 0 && std::memcmp(m, kMagic, std::min<size_t>(got, 7)) == 0 && (got < 8 || m[7] == 1 || m[7] == 2);
}

Reader::Reader(const std::string& path, bool salvage) : path_(path), salvage_(salvage) {
  if (!little_endian()) throw std::runtime_error(path + ": recordings are little-endian; this host is not");
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  // A constructor that throws runs no destructor: close the file here, or
  // every refused recording leaks a descriptor (found by fuzz_recording:
  // "too many open files").
  try {
    read_header();
  } catch (...) {
    std::fclose(f_);
    f_ = nullptr;
    throw;
  }
}

void Reader::read_header() {
  const std::string& path = path_;
  std::fseek(f_, 0, SEEK_END);
  size_ = static_cast<uint64_t>(std::ftell(f_));
  std::fseek(f_, 0, SEEK_SET);
  // The header is small: read it whole (up to the robot and graph texts).
  std::vector<unsigned char> all;
  auto need = [&](size_t n) {
    const size_t have = all.size();
    all.resize(have + n);
    if (std::fread(all.data() + have, 1, n, f_) != n)
      throw std::runtime_error(path + ": not a complete strainflow recording header (file is " + std::to_string(size_) +
                               " bytes)");
    return all.data() + have;
  };
  auto u32 = [&] {
    uint32_t v;
    std::memcpy(&v, need(4), 4);
    return v;
  };
  const unsigned char* magic = need(8);
  if (std::memcmp(magic, kMagic, 8) == 0)
    version_ = 2;
  else if (std::memcmp(magic, kMagicV1, 8) == 0)
    version_ = 1;
  else
    throw std::runtime_error(path + ": not a strainflow recording (bad magic)");
  const uint32_t fields = u32();
  if (fields > 64) throw std::runtime_error(path + ": corrupt header (" + std::to_string(fields) + " fields)");
  for (uint32_t i = 0; i < fields; ++i) {
    const uint32_t kl = u32();
    if (kl > 64) throw std::runtime_error(path + ": corrupt header (key of " + std::to_string(kl) + " bytes)");
    const std::string key(reinterpret_cast<const char*>(need(kl)), kl);
    const uint32_t vl = u32();
    if (vl > size_) throw std::runtime_error(path + ": corrupt header (value of " + std::to_string(vl) + " bytes)");
    const std::string val(reinterpret_cast<const char*>(need(vl)), vl);
    if (key == "channels") header_.channels = split_list(val);
    if (key == "units") header_.units = split_list(val);
    if (key == "calibration") header_.calibration = val;
    if (key == "robot") header_.robot = val;
    if (key == "graph") header_.graph = val;
    if (key == "mono_to_epoch_ns" && !parse_epoch_offset(val, header_.mono_to_epoch_ns))
      throw std::runtime_error(path + ": corrupt header (mono_to_epoch_ns '" + val.substr(0, 40) +
                               "' is not a whole number of ns)");
  }
  const uint32_t want = crc32(all.data(), all.size());
  if (u32() != want) throw std::runtime_error(path + ": header CRC mismatch (corrupt header)");
  offset_ = all.size();
}

Reader::~Reader() {
  if (f_) std::fclose(f_);
}

// Reads the block at `at` into buf_ and checks it: kCut if the file ends
// inside it, kDamaged (and why) if its magic, header CRC (version 2),
// channel count or CRC fail.
Reader::Check Reader::check_block(uint64_t at, std::string& why) {
  if (size_ - at < 16) {
    why = "a partial block header";
    return Check::kCut;
  }
  buf_.resize(16);
  if (std::fseek(f_, static_cast<long>(at), SEEK_SET) != 0 || std::fread(buf_.data(), 1, 16, f_) != 16) {
    why = "a partial block header";
    return Check::kCut;
  }
  uint32_t magic, n, c, hcrc;
  std::memcpy(&magic, buf_.data(), 4);
  std::memcpy(&n, buf_.data() + 4, 4);
  std::memcpy(&c, buf_.data() + 8, 4);
  std::memcpy(&hcrc, buf_.data() + 12, 4);
  if (magic != kBlockMagic) {
    why = "bad block magic";
    return Check::kDamaged;
  }
  if (version_ >= 2 && hcrc != crc32(buf_.data(), 12)) {
    why = "block header CRC mismatch";
    return Check::kDamaged;
  }
  if (c != header_.channels.size()) {
    why = "it has " + std::to_string(c) + " channels, the header lists " + std::to_string(header_.channels.size());
    return Check::kDamaged;
  }
  const uint64_t total = block_bytes(n, c) + 4;
  if (size_ - at < total) {
    why = "a partial block of " + std::to_string(n) + " scans";
    return Check::kCut;
  }
  buf_.resize(total);
  if (std::fread(buf_.data() + 16, 1, total - 16, f_) != total - 16) {
    why = "a partial block";
    return Check::kCut;
  }
  uint32_t crc;
  std::memcpy(&crc, buf_.data() + total - 4, 4);
  if (crc != crc32(buf_.data(), total - 4)) {
    why = "CRC mismatch";
    return Check::kDamaged;
  }
  return Check::kGood;
}

// The offset of the next block after `from` whose magic, header CRC and
// CRC all hold; size_ if none. (Version 2: a header CRC makes a false
// match on sample bytes practically impossible.)
uint64_t Reader::resync(uint64_t from) {
  // The magic is searched in chunks held in memory: seeking and reading
  // four bytes at every offset would read each byte thousands of times.
  std::vector<unsigned char> chunk(1 << 20);
  std::string why;
  for (uint64_t base = from; base + 16 <= size_;) {
    const size_t want = static_cast<size_t>(std::min<uint64_t>(chunk.size(), size_ - base));
    if (std::fseek(f_, static_cast<long>(base), SEEK_SET) != 0) break;
    const size_t got = std::fread(chunk.data(), 1, want, f_);
    if (got < 4) break;
    for (size_t i = 0; i + 4 <= got; ++i) {
      uint32_t magic;
      std::memcpy(&magic, chunk.data() + i, 4);
      if (magic == kBlockMagic && check_block(base + i, why) == Check::kGood) return base + i;
    }
    base += got - 3;  // a magic may straddle two chunks
  }
  return size_;
}

void Reader::decode(BlockData& out) {
  uint32_t n, c;
  std::memcpy(&n, buf_.data() + 4, 4);
  std::memcpy(&c, buf_.data() + 8, 4);
  const unsigned char* p = buf_.data() + 16;
  out.n = n;
  out.channels = c;
  out.seq.resize(n);
  out.t_ns.resize(n);
  out.flags.resize(n);
  out.samples.resize(static_cast<size_t>(n) * c);
  std::memcpy(out.seq.data(), p, 8 * static_cast<size_t>(n));
  p += 8 * static_cast<size_t>(n);
  std::memcpy(out.t_ns.data(), p, 8 * static_cast<size_t>(n));
  p += 8 * static_cast<size_t>(n);
  std::memcpy(out.flags.data(), p, 4 * static_cast<size_t>(n));
  p += 4 * static_cast<size_t>(n) + (n % 2 ? 4 : 0);
  std::memcpy(out.samples.data(), p, 8 * static_cast<size_t>(n) * c);
}

Reader::Status Reader::next(BlockData& out) {
  for (;;) {
    if (offset_ == size_) {
      if (pending_damage_at_) {  // damage up to the end of the file
        damage_.push_back(path_ + ": bytes " + std::to_string(pending_damage_at_) + ".." + std::to_string(size_) +
                          " damaged, to the end of the file: sequence numbers after " +
                          (have_last_seq_ ? std::to_string(last_seq_) : std::string("the start")) + " lost");
        pending_damage_at_ = 0;
      }
      return Status::kEnd;
    }
    std::string why;
    Check c = check_block(offset_, why);
    // Version 1 has no block header CRC: a damaged scan count reads as a
    // block running past the end. A whole block after it makes it damage.
    if (c == Check::kCut && version_ < 2 && resync(offset_ + 1) < size_) {
      c = Check::kDamaged;
      why += ", yet whole blocks follow: a damaged scan count";
    }
    if (c == Check::kCut ||
        (c == Check::kDamaged && version_ < 2 && why == "CRC mismatch" && offset_ + buf_.size() == size_)) {
      // (Version 1 could not tell a damaged last block from a cut.)
      truncation_ = path_ + ": truncated at byte " + std::to_string(offset_) + " after " + std::to_string(blocks_) +
                    " whole blocks: " + why + " (" + std::to_string(size_ - offset_) + " bytes ignored)";
      return Status::kTruncated;
    }
    if (c == Check::kDamaged) {
      const std::string after =
          have_last_seq_ ? "after sequence number " + std::to_string(last_seq_) : "from the first scan";
      if (!salvage_)
        throw DamageError(path_ + ": corrupt block " + std::to_string(blocks_) + " at byte " + std::to_string(offset_) +
                          " (" + why + "): " + std::to_string(size_ - offset_) +
                          " bytes follow, so this is damage, not a cut; the scans " + after +
                          " are affected (--salvage skips the damage and reads on)");
      if (!pending_damage_at_) pending_damage_at_ = offset_;
      offset_ = resync(offset_ + 1);
      continue;
    }
    decode(out);
    if (pending_damage_at_) {  // the first good block after a damaged stretch
      const uint64_t first = out.n ? out.seq[0] : 0;
      const uint64_t from = have_last_seq_ ? last_seq_ + 1 : 0;
      const uint64_t lost = first > from ? first - from : 0;
      damage_.push_back(path_ + ": bytes " + std::to_string(pending_damage_at_) + ".." + std::to_string(offset_) +
                        " damaged and skipped: sequence numbers " + std::to_string(from) + ".." +
                        std::to_string(first ? first - 1 : 0) + " lost (" + std::to_string(lost) + " scans)");
      lost_scans_ += lost;
      pending_damage_at_ = 0;
    }
    offset_ += buf_.size();
    ++blocks_;
    if (out.n) {
      have_last_seq_ = true;
      last_seq_ = out.seq[out.n - 1];
    }
    return Status::kBlock;
  }
}

}  // namespace sf::rec
