#include <strainflow/recording.hpp>
#include <unistd.h>

#include <cerrno>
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

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t p = 0;
  while (p <= s.size() && !s.empty()) {
    const size_t c = s.find(',', p);
    out.push_back(s.substr(p, c == std::string::npos ? std::string::npos : c - p));
    if (c == std::string::npos) break;
    p = c + 1;
  }
  return out;
}

size_t block_bytes(uint32_t n, uint32_t c) {
  return 16 + static_cast<size_t>(n) * (8 + 8 + 4) + (n % 2 ? 4 : 0) + static_cast<size_t>(n) * c * 8;
}

}  // namespace

uint32_t crc32(const void* data, size_t n, uint32_t crc) {
  static uint32_t table[256];
  static bool init = [] {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      table[i] = c;
    }
    return true;
  }();
  (void)init;
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

std::string unit_of(const std::string& ch) {
  if (ch == "t") return "s";
  if (ch == "yaw" || ch == "shoulder" || ch == "elbow") return "rad";
  if (ch.rfind("act_", 0) == 0) return "m";
  if (ch.rfind("true_", 0) == 0) return "m";
  if ((ch.rfind("l2_", 0) == 0 || ch.rfind("l3_", 0) == 0) &&
      (ch.find("_g") != std::string::npos || ch.find("_e") != std::string::npos))
    return "m/m";
  return "";
}

Writer::Writer(const std::string& path, const Header& h, double sync_s) : path_(path), sync_s_(sync_s) {
  if (!little_endian()) throw std::runtime_error(path + ": recordings are little-endian; this host is not");
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw std::runtime_error("cannot create '" + path + "': " + std::strerror(errno));
  std::vector<unsigned char> b;
  put_bytes(b, kMagic, 8);
  put(b, static_cast<uint32_t>(5));
  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
           {"channels", join(h.channels)}, {"units", join(h.units)}, {"calibration", h.calibration},
           {"robot", h.robot}, {"graph", h.graph}}) {
    put_str(b, k);
    put_str(b, v);
  }
  put(b, crc32(b.data(), b.size()));
  if (std::fwrite(b.data(), 1, b.size(), f_) != b.size()) throw std::runtime_error("writing '" + path + "': " + std::strerror(errno));
  const std::string e = sync();
  if (!e.empty()) throw std::runtime_error(e);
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
  put(buf_, static_cast<uint32_t>(0));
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
  const bool yes = std::fread(m, 1, 8, f) == 8 && std::memcmp(m, kMagic, 8) == 0;
  std::fclose(f);
  return yes;
}

Reader::Reader(const std::string& path) : path_(path) {
  if (!little_endian()) throw std::runtime_error(path + ": recordings are little-endian; this host is not");
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  std::fseek(f_, 0, SEEK_END);
  size_ = static_cast<uint64_t>(std::ftell(f_));
  std::fseek(f_, 0, SEEK_SET);
  // The header is small: read it whole (up to the robot and graph texts).
  std::vector<unsigned char> all;
  auto need = [&](size_t n) {
    const size_t have = all.size();
    all.resize(have + n);
    if (std::fread(all.data() + have, 1, n, f_) != n)
      throw std::runtime_error(path + ": not a complete strainflow recording header (file is " + std::to_string(size_) + " bytes)");
    return all.data() + have;
  };
  auto u32 = [&] {
    uint32_t v;
    std::memcpy(&v, need(4), 4);
    return v;
  };
  if (std::memcmp(need(8), kMagic, 8) != 0) throw std::runtime_error(path + ": not a strainflow recording (bad magic)");
  const uint32_t fields = u32();
  if (fields > 64) throw std::runtime_error(path + ": corrupt header (" + std::to_string(fields) + " fields)");
  for (uint32_t i = 0; i < fields; ++i) {
    const uint32_t kl = u32();
    if (kl > 64) throw std::runtime_error(path + ": corrupt header (key of " + std::to_string(kl) + " bytes)");
    const std::string key(reinterpret_cast<const char*>(need(kl)), kl);
    const uint32_t vl = u32();
    if (vl > size_) throw std::runtime_error(path + ": corrupt header (value of " + std::to_string(vl) + " bytes)");
    const std::string val(reinterpret_cast<const char*>(need(vl)), vl);
    if (key == "channels") header_.channels = split(val);
    if (key == "units") header_.units = split(val);
    if (key == "calibration") header_.calibration = val;
    if (key == "robot") header_.robot = val;
    if (key == "graph") header_.graph = val;
  }
  const uint32_t want = crc32(all.data(), all.size());
  if (u32() != want) throw std::runtime_error(path + ": header CRC mismatch (corrupt header)");
  offset_ = all.size();
}

Reader::~Reader() {
  if (f_) std::fclose(f_);
}

Reader::Status Reader::next(BlockData& out) {
  if (offset_ == size_) return Status::kEnd;
  auto truncated = [&](const std::string& why) {
    truncation_ = path_ + ": truncated at byte " + std::to_string(offset_) + " after " + std::to_string(blocks_) +
                  " whole blocks: " + why + " (" + std::to_string(size_ - offset_) + " bytes ignored)";
    return Status::kTruncated;
  };
  if (size_ - offset_ < 16) return truncated("a partial block header");
  buf_.resize(16);
  if (std::fread(buf_.data(), 1, 16, f_) != 16) return truncated("a partial block header");
  uint32_t magic, n, c;
  std::memcpy(&magic, buf_.data(), 4);
  std::memcpy(&n, buf_.data() + 4, 4);
  std::memcpy(&c, buf_.data() + 8, 4);
  if (magic != kBlockMagic) {
    throw std::runtime_error(path_ + ": corrupt block " + std::to_string(blocks_) + " at byte " + std::to_string(offset_) +
                             " (bad block magic)");
  }
  if (c != header_.channels.size())
    throw std::runtime_error(path_ + ": block " + std::to_string(blocks_) + " at byte " + std::to_string(offset_) + " has " +
                             std::to_string(c) + " channels, the header lists " + std::to_string(header_.channels.size()));
  const size_t body = block_bytes(n, c) - 16;
  if (size_ - offset_ < 16 + body + 4) return truncated("a partial block of " + std::to_string(n) + " scans");
  buf_.resize(16 + body + 4);
  if (std::fread(buf_.data() + 16, 1, body + 4, f_) != body + 4) return truncated("a partial block");
  uint32_t crc;
  std::memcpy(&crc, buf_.data() + 16 + body, 4);
  if (crc != crc32(buf_.data(), 16 + body)) {
    if (offset_ + 16 + body + 4 == size_) return truncated("the last block fails its CRC");
    throw std::runtime_error(path_ + ": corrupt block " + std::to_string(blocks_) + " at byte " + std::to_string(offset_) +
                             " (CRC mismatch)");
  }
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
  offset_ += 16 + body + 4;
  ++blocks_;
  return Status::kBlock;
}

}  // namespace sf::rec
