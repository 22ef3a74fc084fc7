// SPDX-License-Identifier: Apache-2.0
// The UDP scan packet: any datagram is a well-formed packet whose samples
// lie inside it, or malformed. (The first byte picks the board's channel
// count, the rest is the datagram.)
#include <cstdint>
#include <cstring>
#include <vector>

#include "formats/udp/udp_packet.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint32_t channels = 1 + data[0] % 64;
  sf::udp::Header h;
  if (!sf::udp::parse_packet(data + 1, size - 1, channels, h)) return 0;
  // As the driver does: every sample of the packet, read from the datagram.
  std::vector<double> samples(static_cast<size_t>(h.scans) * h.channels);
  std::memcpy(samples.data(), data + 1 + sf::udp::kHeaderBytes, samples.size() * 8);
  if (h.first_seq + h.scans < h.first_seq) __builtin_trap();  // a range that wraps passed as well-formed
  return 0;
}
