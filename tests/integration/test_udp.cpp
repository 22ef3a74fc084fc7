// SPDX-License-Identifier: Apache-2.0
// The udp driver against `strainflow udp-send` on loopback, with loss,
// duplication, reordering and garbage injected: the driver's counts equal
// what the sender injected, every delivered scan is right and in order,
// and the sinks count the lost scans as the board's gaps. Also run under
// AddressSanitizer with the rest of the suite.
#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/support/test_support.hpp"

namespace {

const std::string kCli = STRAINFLOW_CLI;

class UdpTest : public sf::test::TempDirTest {};

unsigned long long number_after(const std::string& text, const std::string& key) {
  const size_t at = text.find(key);
  if (at == std::string::npos) return ~0ull;
  return std::strtoull(text.c_str() + at + key.size(), nullptr, 10);
}
// The count written just before `word`, as in "66 duplicated".
unsigned long long number_before(const std::string& text, const std::string& word) {
  const size_t at = text.find(" " + word);
  if (at == std::string::npos) return ~0ull;
  size_t b = at;
  while (b > 0 && std::isdigit(static_cast<unsigned char>(text[b - 1]))) --b;
  return std::strtoull(text.c_str() + b, nullptr, 10);
}

TEST_F(UdpTest, FaultsAreCountedExactlyAndDataArrivesInOrder) {
  const int port = 20000 + ::getpid() % 20000;
  const std::string csv = (dir_ / "udp.csv").string(), g = (dir_ / "udp.yaml").string(),
                    stats = (dir_ / "stats.json").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot
                   << "\nblock_size: 64\nnodes:\n  acquire: {plugin: udp, port: " << port
                   << "}\n  csv: {plugin: csv, input: acquire, format: scan, path: " << csv << "}\n";
  const std::string drv_log = (dir_ / "driver.log").string(), send_log = (dir_ / "send.log").string();
  const pid_t drv = sf::test::spawn(kCli, {"run", g, "--quiet", "--duration", "4", "--stats-json", stats}, drv_log);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ASSERT_EQ(sf::test::wait_exit(sf::test::spawn(
                kCli,
                {"udp-send", "--port", std::to_string(port), "--packets", "3000", "--rate", "3000", "--loss", "0.03",
                 "--dup", "0.03", "--reorder", "0.05", "--garbage", "0.03", "--seed", "11", "--first-seq", "1000"},
                send_log)),
            0);
  EXPECT_EQ(sf::test::wait_exit(drv), 0) << sf::test::read_file(drv_log);
  const std::string sent = sf::test::read_file(send_log), got = sf::test::read_file(drv_log);
  // sender: "lost L (S scans), duplicated D, reordered R, garbage G"
  const unsigned long long s_lost_scans = number_before(sent, "scans)"), s_dup = number_after(sent, "duplicated "),
                           s_re = number_after(sent, "reordered "), s_junk = number_after(sent, "garbage ");
  ASSERT_GT(s_lost_scans, 0u) << sent;
  ASSERT_GT(s_dup, 0u);
  ASSERT_GT(s_re, 0u);
  ASSERT_GT(s_junk, 0u);
  // driver: "... N scans lost in gaps, D duplicated, R reordered, 0 too late, M malformed, ..."
  EXPECT_EQ(number_before(got, "scans lost in gaps"), s_lost_scans) << got;
  EXPECT_EQ(number_before(got, "duplicated"), s_dup) << got;
  EXPECT_EQ(number_before(got, "reordered"), s_re) << got;
  EXPECT_EQ(number_before(got, "malformed"), s_junk) << got;
  EXPECT_EQ(number_before(got, "too late"), 0u) << got;
  // Every scan that was sent and not lost, once, in order, with its values.
  std::stringstream ss(sf::test::read_file(csv));
  std::string line;
  std::getline(ss, line);
  long long rows = 0, last = -1, bad = 0;
  while (std::getline(ss, line)) {
    std::stringstream ls(line);
    std::string v;
    std::getline(ls, v, ',');
    const long long seq = std::stoll(v);
    if (seq <= last) ++bad;
    last = seq;
    for (int k = 0; std::getline(ls, v, ','); ++k)
      if (std::stod(v) != static_cast<double>(seq) + k / 1000.0) ++bad;
    ++rows;
  }
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(rows, 3000 * 10 - static_cast<long long>(s_lost_scans));
  // The sink saw the same loss as the board's gaps.
  const std::string j = sf::test::read_file(stats);
  EXPECT_EQ(number_after(j.substr(j.find("\"name\": \"csv\"")), "\"gap_scans\": "), s_lost_scans) << j;
}

}  // namespace
