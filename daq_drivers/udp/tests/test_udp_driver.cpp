// SPDX-License-Identifier: Apache-2.0
// The udp driver alone in the plugin harness, fed packets built here by
// hand: ranges that overlap, and sequence numbers at the top of 64 bits.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <strainflow/testing/harness.hpp>

#include <cstring>
#include <vector>

#include "formats/udp/udp_packet.hpp"
#include "tests/support/test_support.hpp"

namespace {

// A port of this process own, so that two test runs on one host never meet.
const uint16_t kPort = static_cast<uint16_t>(40000 + ::getpid() % 20000);

// Sends one packet of `scans` scans of channel x = sequence number.
void send_packet(int fd, uint64_t first, uint32_t scans) {
  sf::udp::Header h;
  h.channels = 1;
  h.first_seq = first;
  h.scans = scans;
  h.period_ns = 1000;
  std::vector<unsigned char> buf(sf::udp::packet_bytes(scans, 1));
  std::memcpy(buf.data(), &h, sizeof h);
  for (uint32_t s = 0; s < scans; ++s) {
    const double v = static_cast<double>(first + s);
    std::memcpy(buf.data() + sf::udp::kHeaderBytes + 8 * s, &v, 8);
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(kPort);
  inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  ASSERT_EQ(::sendto(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
            static_cast<ssize_t>(buf.size()));
}

// Everything the driver delivers until it has been quiet for a while.
std::vector<uint64_t> receive(sf::testing::Harness& h) {
  std::vector<uint64_t> seqs;
  for (int quiet = 0; quiet < 5;) {
    EXPECT_GE(h.read(64, 20'000'000), 0) << h.error();
    quiet = h.block().n ? 0 : quiet + 1;
    for (uint32_t i = 0; i < h.block().n; ++i) seqs.push_back(h.block().seq[i]);
  }
  return seqs;
}

std::vector<uint64_t> range(uint64_t from, uint64_t to) {
  std::vector<uint64_t> v;
  for (uint64_t s = from; s < to; ++s) v.push_back(s);
  return v;
}

TEST(UdpDriver, OverlappingRangesDeliverEveryScanOnceAndLoseNothing) {
  sf::testing::Harness h(sf::test::kRobot, 64);
  h.add("udp", "{port: " + std::to_string(kPort) + ", channels: [x], reorder_window: 0}");
  h.start();
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  // 0-9, then 5-14 (overlapping 5-9), then 15-19, then 12-21 (overlapping).
  send_packet(fd, 0, 10);
  send_packet(fd, 5, 10);
  send_packet(fd, 15, 5);
  send_packet(fd, 12, 10);
  ::close(fd);
  // Before: the second packet ran the lost count below zero, and scans 5-9
  // came out twice.
  EXPECT_EQ(receive(h), range(0, 22));
  h.stop();
}

TEST(UdpDriver, RangesReachingPastTwoToTheSixtyFourAreRefused) {
  sf::testing::Harness h(sf::test::kRobot, 64);
  h.add("udp", "{port: " + std::to_string(kPort) + ", channels: [x], reorder_window: 0}");
  h.start();
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  // 10 scans from 2^64 - 11: the last is 2^64 - 2, and the next expected
  // sequence number, 2^64 - 1, still fits.
  const uint64_t top = UINT64_MAX - 10;
  send_packet(fd, top, 10);
  send_packet(fd, UINT64_MAX - 3, 10);  // would wrap past 2^64: refused as malformed
  ::close(fd);
  EXPECT_EQ(receive(h), range(top, top + 10));
  h.stop();
}

TEST(UdpDriver, AReadAppendsUpToMaxScansAfterThoseTheBlockHas) {
  // The engine fills a block in several reads: read()'s max counts from
  // block.n. Before, with 8 scans in the block, a read of 2 more returned
  // at once with none, and the engine called it again and again until the
  // block's latency ran out: a core spent spinning at any rate.
  sf::testing::Harness h(sf::test::kRobot, 64);
  h.add("udp", "{port: " + std::to_string(kPort) + ", channels: [x], reorder_window: 0}");
  h.start();
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  send_packet(fd, 0, 10);
  ::close(fd);
  ASSERT_EQ(h.read(8, 200'000'000), SF_OK) << h.error();
  ASSERT_EQ(h.block().n, 8u);
  char buf[256] = "";
  sf_error_sink err{buf, sizeof buf};
  ASSERT_EQ(h.descriptor(0).read(h.instance(0), &h.block(), 2, 200'000'000, &err), SF_OK) << buf;
  EXPECT_EQ(h.block().n, 10u);
  EXPECT_EQ(h.block().seq[9], 9u);
  h.stop();
}

}  // namespace
