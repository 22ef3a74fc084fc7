// SPDX-License-Identifier: Apache-2.0
// The strainflow UDP scan packet: what a networked ADC sends to the `udp`
// driver (and `strainflow udp-send` emulates). Little-endian.
//
//   offset size  field
//        0    4  magic 0x44554653 ("SFUD")
//        4    2  version (1)
//        6    2  header bytes (40)
//        8    4  board id
//       12    4  channel count c
//       16    8  sequence number of the first scan in the packet
//       24    8  acquisition time of the first scan, ns (the board's clock)
//       32    4  scan count n
//       36    4  scan period, ns (time of scan k = first + k * period)
//       40  8nc  samples, float64, scan-major (scan 0's c channels, then scan 1's ...)
//
// Consecutive packets carry consecutive sequence numbers (first + n); a
// packet whose size is not 40 + 8 n c, or whose magic, version or channel
// count is wrong, is malformed.
#pragma once

#include <cstdint>
#include <cstring>

namespace sf::udp {

inline constexpr uint32_t kMagic = 0x44554653;
inline constexpr uint16_t kVersion = 1;
inline constexpr size_t kHeaderBytes = 40;

struct Header {
  uint32_t magic = kMagic;
  uint16_t version = kVersion;
  uint16_t header_bytes = kHeaderBytes;
  uint32_t board_id = 0;
  uint32_t channels = 0;
  uint64_t first_seq = 0;
  int64_t t_ns = 0;
  uint32_t scans = 0;
  uint32_t period_ns = 0;
};
static_assert(sizeof(Header) == kHeaderBytes, "packed as documented");

inline size_t packet_bytes(uint32_t scans, uint32_t channels) { return kHeaderBytes + 8ull * scans * channels; }

// A datagram of `n` bytes from a board of `channels` channels: its header
// into `h` if it is a well-formed packet (magic, version, header size,
// channel count, at least one scan, exactly the size those say, and a
// sequence range that does not wrap past 2^64); false if malformed.
inline bool parse_packet(const unsigned char* data, size_t n, uint32_t channels, Header& h) {
  if (n < kHeaderBytes) return false;
  std::memcpy(&h, data, sizeof h);
  return h.magic == kMagic && h.version == kVersion && h.header_bytes == kHeaderBytes && h.channels == channels &&
         h.scans != 0 && h.scans <= (65536 - kHeaderBytes) / 8 && n == packet_bytes(h.scans, h.channels) &&
         h.first_seq <= UINT64_MAX - h.scans;
}

}  // namespace sf::udp
