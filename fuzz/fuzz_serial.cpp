// SPDX-License-Identifier: Apache-2.0
// The serial driver's wire formats on hostile bytes: the first byte picks
// text or binary, the rest is the stream. Text: every line parses to
// numbers (no more than the room), a header or a bad line. Binary: every
// frame between zero bytes decodes within its room or is refused, and a
// frame that passes has exactly its channels' samples; the board clock
// takes the frames' stamps and stays strictly increasing.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "formats/serial/serial_clock.hpp"
#include "formats/serial/serial_wire.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const bool binary = data[0] & 1;
  const uint8_t* p = data + 1;
  const uint8_t* end = data + size;
  static double values[sf::serial::kMaxFrameChannels];
  static uint8_t frame[sf::serial::kMaxFrameBytes];
  std::vector<std::string> names;
  sf::serial::BoardClock clock;
  int64_t last = INT64_MIN, rx = 0;
  while (p < end) {
    const auto* next = static_cast<const uint8_t*>(std::memchr(p, binary ? 0 : '\n', static_cast<size_t>(end - p)));
    const uint8_t* stop = next ? next : end;
    if (binary) {
      const long n = sf::serial::cobs_decode(p, static_cast<size_t>(stop - p), frame, sizeof frame);
      if (n > static_cast<long>(sizeof frame)) __builtin_trap();
      sf::serial::Frame f;
      if (n >= 0 && sf::serial::parse_frame(frame, static_cast<size_t>(n), f, values) == sf::serial::FrameStatus::kOk) {
        if (static_cast<size_t>(n) != 16 + f.channels * sf::serial::sample_bytes(f.type)) __builtin_trap();
        rx += 1000 + (f.counter & 0xFFFF);
        const int64_t t = clock.stamp(f.device_us, rx);
        if (t <= last) __builtin_trap();
        last = t;
      }
    } else {
      size_t n = 0;
      const auto k = sf::serial::parse_line(reinterpret_cast<const char*>(p), reinterpret_cast<const char*>(stop),
                                            values, 64, n, &names);
      if (k == sf::serial::LineKind::kNumbers && (n == 0 || n > 64)) __builtin_trap();
      if (k == sf::serial::LineKind::kHeader && names.size() != n) __builtin_trap();
    }
    p = stop + (next ? 1 : 0);
  }
  return 0;
}
