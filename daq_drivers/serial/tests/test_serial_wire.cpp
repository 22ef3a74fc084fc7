// SPDX-License-Identifier: Apache-2.0
// The serial wire formats against their published definitions: CRC-32C's
// check value (the CRC catalogue's), COBS's worked examples (Cheshire and
// Baker's encoding, the examples as the COBS article lists them), the
// text lines a firmware prints; and the board clock's fit on a clock of
// known drift.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "formats/serial/serial_clock.hpp"
#include "formats/serial/serial_wire.hpp"

namespace {

using Bytes = std::vector<uint8_t>;

Bytes run(uint8_t from, uint8_t to) {
  Bytes b;
  for (int v = from; v <= to; ++v) b.push_back(static_cast<uint8_t>(v));
  return b;
}
Bytes cat(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(SerialWire, Crc32cHasItsCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(sf::serial::crc32c(reinterpret_cast<const uint8_t*>(s.data()), s.size()), 0xE3069283u);
  EXPECT_EQ(sf::serial::crc32c(nullptr, 0), 0u);
}

TEST(SerialWire, CobsEncodesThePublishedExamples) {
  const std::vector<std::pair<Bytes, Bytes>> cases = {
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x00, 0x11, 0x00}, {0x01, 0x02, 0x11, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
      {run(0x01, 0xFE), cat({0xFF}, run(0x01, 0xFE))},
      {cat({0x00}, run(0x01, 0xFE)), cat({0x01, 0xFF}, run(0x01, 0xFE))},
      {run(0x01, 0xFF), cat(cat({0xFF}, run(0x01, 0xFE)), {0x02, 0xFF})},
      {cat(run(0x02, 0xFF), {0x00}), cat(cat({0xFF}, run(0x02, 0xFF)), {0x01, 0x01})},
      {cat(run(0x03, 0xFF), {0x00, 0x01}), cat(cat({0xFE}, run(0x03, 0xFF)), {0x02, 0x01})},
  };
  for (const auto& [in, want] : cases) {
    Bytes out(sf::serial::cobs_max_encoded(in.size()));
    out.resize(sf::serial::cobs_encode(in.data(), in.size(), out.data()));
    EXPECT_EQ(out, want) << "input of " << in.size() << " bytes";
    Bytes back(in.size() + 8);
    const long n = sf::serial::cobs_decode(out.data(), out.size(), back.data(), back.size());
    ASSERT_EQ(n, static_cast<long>(in.size()));
    back.resize(static_cast<size_t>(n));
    EXPECT_EQ(back, in);
  }
  // Not COBS: a code that runs past the end, a zero inside, too long for the room.
  const Bytes past = {0x05, 0x11, 0x22}, zero = {0x03, 0x00, 0x22};
  Bytes room(2);
  EXPECT_EQ(sf::serial::cobs_decode(past.data(), past.size(), room.data(), 8), -1);
  EXPECT_EQ(sf::serial::cobs_decode(zero.data(), zero.size(), room.data(), 8), -1);
  const Bytes four = {0x05, 0x11, 0x22, 0x33, 0x44};
  EXPECT_EQ(sf::serial::cobs_decode(four.data(), four.size(), room.data(), room.size()), -1);
}

TEST(SerialWire, FramesCarryEachSampleTypeAndRefuseDamage) {
  const double v[3] = {-8388608, 8388607, -1};
  double got[sf::serial::kMaxFrameChannels];
  for (auto t : {sf::serial::SampleType::kInt24, sf::serial::SampleType::kInt32, sf::serial::SampleType::kFloat32}) {
    Bytes f = sf::serial::build_frame(t, 0xFFFFFFFFu, 123456u, v, 3);
    ASSERT_EQ(f.size(), 12 + 3 * sf::serial::sample_bytes(t) + 4);
    sf::serial::Frame h;
    ASSERT_EQ(sf::serial::parse_frame(f.data(), f.size(), h, got), sf::serial::FrameStatus::kOk);
    EXPECT_EQ(h.counter, 0xFFFFFFFFu);
    EXPECT_EQ(h.device_us, 123456u);
    EXPECT_EQ(h.channels, 3u);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(got[c], v[c]);
    // The little-endian layout by hand: version, type, count, counter.
    EXPECT_EQ(f[0], 1);
    EXPECT_EQ(f[2], 3);
    EXPECT_EQ(f[4], 0xFF);
    for (size_t byte = 0; byte < f.size(); ++byte) {
      Bytes d = f;
      d[byte] ^= 0x01;
      EXPECT_NE(sf::serial::parse_frame(d.data(), d.size(), h, got), sf::serial::FrameStatus::kOk) << byte;
    }
    f.pop_back();
    EXPECT_EQ(sf::serial::parse_frame(f.data(), f.size(), h, got), sf::serial::FrameStatus::kMalformed);
  }
}

TEST(SerialWire, TextLinesAsFirmwarePrintsThem) {
  double v[8];
  size_t n = 0;
  std::vector<std::string> names;
  auto kind = [&](const std::string& s) {
    return sf::serial::parse_line(s.data(), s.data() + s.size(), v, 8, n, &names);
  };
  using K = sf::serial::LineKind;
  EXPECT_EQ(kind("1,2,3"), K::kNumbers);
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(kind("-1.5e-6 2\t+3\r"), K::kNumbers);
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(v[0], -1.5e-6);
  EXPECT_EQ(v[2], 3);
  EXPECT_EQ(kind("  7 , 8 ;9  "), K::kNumbers);
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(kind("nan,1"), K::kNumbers);
  EXPECT_EQ(kind("upper_s1_g1,info,x.y"), K::kHeader);
  EXPECT_EQ(names, (std::vector<std::string>{"upper_s1_g1", "info", "x.y"}));
  for (const char* bad : {"", "\r", "1,,2", "1,2,", "12abc", "1.5.5", "a,1", "\x81\xfe", "1,2,3,4,5,6,7,8,9", "0x10"})
    EXPECT_EQ(kind(bad), K::kBad) << "'" << bad << "'";
}

TEST(SerialWire, TheBoardClockFindsItsDriftUnderJitteryArrivals) {
  // A board whose clock runs 500 ppm fast, sampling at 1 kHz, its frames
  // arriving 40 us after they were taken at the least and up to 3 ms
  // later (USB polls, scheduling), in bursts as a host reads them.
  std::mt19937 rng(7);
  std::exponential_distribution<double> late(1 / 400e3);
  sf::serial::BoardClock clock;
  const double fast = 500e-6;
  const int64_t host0 = 5'000'000'000;
  int64_t last = INT64_MIN, worst = 0;
  for (int64_t k = 0; k < 20000; ++k) {
    const int64_t taken = host0 + k * 1'000'000;
    const auto device_us = static_cast<uint32_t>(4294000000u + static_cast<uint64_t>(k * 1000 * (1 + fast)));
    const int64_t rx = taken + 40'000 + static_cast<int64_t>(std::min(late(rng), 3e6));
    const int64_t t = clock.stamp(device_us, rx);
    EXPECT_GT(t, last);
    last = t;
    if (k > 3000) worst = std::max<int64_t>(worst, std::llabs(t - (taken + 40'000)));
  }
  EXPECT_NEAR(clock.drift_ppm(), 500, 2);
  EXPECT_LT(worst, 50'000) << "ns off the earliest possible arrival";  // the device clock wrapped at k ~ 967
}

}  // namespace
