// SPDX-License-Identifier: Apache-2.0
// The two wire formats of the `serial` driver (docs/serial-boards.md), as a
// firmware author writes them and the driver, the tests' board emulator
// and the fuzz target read them:
//
// text: one scan per line, as Serial.println prints: numbers separated by
//   a comma or a semicolon (spaces around it allowed) or by spaces and
//   tabs; "\r\n" or "\n". A line whose first field is not a number is a
//   header naming the columns ([A-Za-z_][A-Za-z0-9_.]* each).
//
// binary: one scan per frame, COBS-encoded (Cheshire and Baker, 1999) and
//   ended by one zero byte. The decoded frame, little-endian:
//     0  u8   version, 1
//     1  u8   sample type: 1 int24, 2 int32, 3 float32
//     2  u16  channel count N
//     4  u32  scan counter, +1 a scan (wraps at 2^32)
//     8  u32  device clock, microseconds (wraps at 2^32, about 71.6 min)
//     12      N samples of the sample type's size (3 or 4 bytes)
//     12+N*s  u32 CRC-32C (Castagnoli, reflected, init and xorout
//             0xFFFFFFFF; check value 0xE3069283) of bytes 0 .. 11+N*s
#pragma once

#include <array>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace sf::serial {

// ---- CRC-32C ----------------------------------------------------------

inline constexpr std::array<uint32_t, 256> kCrc32cTable = [] {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[i] = c;
  }
  return t;
}();

inline uint32_t crc32c(const uint8_t* p, size_t n) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = kCrc32cTable[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

// ---- COBS --------------------------------------------------------------

// The most bytes COBS makes of n: one code byte per 254 bytes, and one.
constexpr size_t cobs_max_encoded(size_t n) { return n + n / 254 + 1; }

// Encodes n bytes into out (room for cobs_max_encoded(n)); returns the
// encoded size. The output has no zero byte: the caller appends the
// frame's delimiter.
inline size_t cobs_encode(const uint8_t* in, size_t n, uint8_t* out) {
  size_t code_at = 0, o = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < n; ++i) {
    if (in[i] != 0) {
      out[o++] = in[i];
      ++code;
    }
    if (in[i] == 0 || code == 0xFF) {  // a zero, or a full run of 254: its code byte, and the next run's
      out[code_at] = code;
      code = 1;
      code_at = o;
      if (in[i] == 0 || i + 1 < n) ++o;  // (a full run at the very end needs no next code)
    }
  }
  if (code_at < o) out[code_at] = code;
  return o;
}

// Decodes one frame (its bytes between delimiters, none of them zero) into
// out, which has room for `cap` bytes; returns the decoded size, or -1 for
// a frame that is not COBS (a zero byte, a code past the end) or longer
// than `cap`.
inline long cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  size_t i = 0, o = 0;
  while (i < n) {
    const uint8_t code = in[i++];
    if (code == 0 || i + code - 1 > n) return -1;
    for (uint8_t k = 1; k < code; ++k) {
      if (in[i] == 0 || o >= cap) return -1;
      out[o++] = in[i++];
    }
    // A code below 0xFF stands for a zero after its run, except at the end.
    if (code != 0xFF && i < n) {
      if (o >= cap) return -1;
      out[o++] = 0;
    }
  }
  return static_cast<long>(o);
}

// ---- binary frames -----------------------------------------------------

enum class SampleType : uint8_t { kInt24 = 1, kInt32 = 2, kFloat32 = 3 };

inline size_t sample_bytes(SampleType t) { return t == SampleType::kInt24 ? 3 : 4; }

constexpr uint8_t kFrameVersion = 1;
constexpr size_t kFrameHeaderBytes = 12, kFrameCrcBytes = 4;
// The largest channel count a frame may carry (the decoded frame stays
// under 17 KiB: the driver's buffers are sized by it).
constexpr uint32_t kMaxFrameChannels = 4096;
constexpr size_t kMaxFrameBytes = kFrameHeaderBytes + 4 * kMaxFrameChannels + kFrameCrcBytes;

struct Frame {
  SampleType type = SampleType::kInt32;
  uint32_t channels = 0;
  uint32_t counter = 0;
  uint32_t device_us = 0;
};

enum class FrameStatus { kOk, kBadCrc, kMalformed };

inline uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}
inline void put_u32(uint8_t* p, uint32_t v) {
  for (int k = 0; k < 4; ++k) p[k] = static_cast<uint8_t>(v >> (8 * k));
}

// Checks a decoded frame and reads its samples into `samples` (room for
// kMaxFrameChannels). kMalformed: a size, version or type no frame has;
// kBadCrc: a well-shaped frame whose CRC does not match (damaged bytes).
inline FrameStatus parse_frame(const uint8_t* p, size_t n, Frame& f, double* samples) {
  if (n < kFrameHeaderBytes + kFrameCrcBytes || p[0] != kFrameVersion) return FrameStatus::kMalformed;
  if (p[1] < 1 || p[1] > 3) return FrameStatus::kMalformed;
  f.type = static_cast<SampleType>(p[1]);
  f.channels = static_cast<uint32_t>(p[2]) | static_cast<uint32_t>(p[3]) << 8;
  const size_t s = sample_bytes(f.type);
  if (f.channels > kMaxFrameChannels || n != kFrameHeaderBytes + f.channels * s + kFrameCrcBytes)
    return FrameStatus::kMalformed;
  if (crc32c(p, n - kFrameCrcBytes) != get_u32(p + n - kFrameCrcBytes)) return FrameStatus::kBadCrc;
  f.counter = get_u32(p + 4);
  f.device_us = get_u32(p + 8);
  const uint8_t* d = p + kFrameHeaderBytes;
  for (uint32_t c = 0; c < f.channels; ++c, d += s) {
    if (f.type == SampleType::kInt24) {
      // Sign-extended from bit 23.
      const int32_t v = static_cast<int32_t>(static_cast<uint32_t>(d[0]) | static_cast<uint32_t>(d[1]) << 8 |
                                             static_cast<uint32_t>(d[2]) << 16);
      samples[c] = static_cast<double>((v ^ 0x800000) - 0x800000);
    } else if (f.type == SampleType::kInt32) {
      samples[c] = static_cast<double>(static_cast<int32_t>(get_u32(d)));
    } else {
      const uint32_t bits = get_u32(d);
      float x;
      std::memcpy(&x, &bits, 4);
      samples[c] = static_cast<double>(x);
    }
  }
  return FrameStatus::kOk;
}

// Builds a frame's decoded bytes (what a firmware does, for the tests'
// board and the docs' example). Integer types take the samples' integer
// values, clamped to the type's range.
inline std::vector<uint8_t> build_frame(SampleType type, uint32_t counter, uint32_t device_us, const double* samples,
                                        uint32_t channels) {
  const size_t s = sample_bytes(type);
  std::vector<uint8_t> f(kFrameHeaderBytes + channels * s + kFrameCrcBytes);
  f[0] = kFrameVersion;
  f[1] = static_cast<uint8_t>(type);
  f[2] = static_cast<uint8_t>(channels);
  f[3] = static_cast<uint8_t>(channels >> 8);
  put_u32(&f[4], counter);
  put_u32(&f[8], device_us);
  uint8_t* d = &f[kFrameHeaderBytes];
  for (uint32_t c = 0; c < channels; ++c, d += s) {
    if (type == SampleType::kFloat32) {
      const float x = static_cast<float>(samples[c]);
      uint32_t bits;
      std::memcpy(&bits, &x, 4);
      put_u32(d, bits);
      continue;
    }
    const double lo = type == SampleType::kInt24 ? -8388608.0 : -2147483648.0;
    const double hi = type == SampleType::kInt24 ? 8388607.0 : 2147483647.0;
    const double v = samples[c] < lo ? lo : (samples[c] > hi ? hi : samples[c]);
    const auto u = static_cast<uint32_t>(static_cast<int32_t>(v));
    d[0] = static_cast<uint8_t>(u);
    d[1] = static_cast<uint8_t>(u >> 8);
    d[2] = static_cast<uint8_t>(u >> 16);
    if (s == 4) d[3] = static_cast<uint8_t>(u >> 24);
  }
  put_u32(&f[f.size() - kFrameCrcBytes], crc32c(f.data(), f.size() - kFrameCrcBytes));
  return f;
}

// ---- text lines --------------------------------------------------------

enum class LineKind { kNumbers, kHeader, kBad };

// The longest line the driver keeps; a longer one is a bad line.
constexpr size_t kMaxLineBytes = 8192;

inline bool is_blank(char c) { return c == ' ' || c == '\t'; }
inline bool is_name_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
inline bool is_name_char(char c) { return is_name_start(c) || (c >= '0' && c <= '9') || c == '.'; }

// Splits one line (without its "\n"; a trailing "\r" is ignored) into its
// fields. kNumbers: `values` has every field's number (at most `max`: a
// longer line is kBad); kHeader: `names` has every field's name; kBad:
// neither (an empty field, a number followed by text, a byte no line
// has). An empty line is kBad.
inline LineKind parse_line(const char* b, const char* e, double* values, size_t max, size_t& n,
                           std::vector<std::string>* names) {
  n = 0;
  if (e > b && e[-1] == '\r') --e;
  const char* p = b;
  while (p < e && is_blank(*p)) ++p;
  if (p == e) return LineKind::kBad;
  // A header's first field is a name; "nan" and "inf" are numbers, "info" a name.
  bool header = is_name_start(*p);
  if (header) {
    double v;
    const auto r = std::from_chars(p, e, v);
    header = r.ec != std::errc() || (r.ptr < e && is_name_char(*r.ptr));
  }
  if (header && names) names->clear();
  for (;;) {
    if (header) {
      const char* s = p;
      if (p == e || !is_name_start(*p)) return LineKind::kBad;
      while (p < e && is_name_char(*p)) ++p;
      if (names) names->emplace_back(s, p);
      ++n;
    } else {
      if (n == max) return LineKind::kBad;
      if (p < e && *p == '+') ++p;
      double v;
      const auto r = std::from_chars(p, e, v);
      if (r.ec != std::errc() || r.ptr == p) return LineKind::kBad;
      values[n++] = v;
      p = r.ptr;
    }
    // A separator: blanks, or one comma or semicolon with blanks around it.
    const char* q = p;
    while (p < e && is_blank(*p)) ++p;
    if (p == e) return header ? LineKind::kHeader : LineKind::kNumbers;
    if (*p == ',' || *p == ';') {
      ++p;
      while (p < e && is_blank(*p)) ++p;
      if (p == e) return LineKind::kBad;  // a trailing separator: an empty field
    } else if (p == q) {
      return LineKind::kBad;  // text glued to a field ("12abc")
    }
  }
}

}  // namespace sf::serial
