// SPDX-License-Identifier: Apache-2.0
// Soak: the real pipeline at 10 kHz for STRAINFLOW_SOAK_SECONDS (20 in CI,
// 600 for the full soak: STRAINFLOW_SOAK_SECONDS=600 ctest -L soak), its
// resident memory sampled every second. After the first quarter (pools
// allocated, caches warm) it must stay flat, and no scan may be dropped or
// lost.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/test_support.hpp"

namespace {

long rss_kb(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

using SoakTest = sf::test::TempDirTest;

TEST_F(SoakTest, TenKilohertzHoldsMemoryFlatAndLosesNothing) {
  const char* env = std::getenv("STRAINFLOW_SOAK_SECONDS");
  const int seconds = env ? std::max(8, std::atoi(env)) : 20;
  const std::string g = (dir_ / "soak.yaml").string(), stats = (dir_ / "stats.json").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot
                   << "\nnodes:\n  acquire: {plugin: sim, rate_hz: 10000, motion: sine, payload: 5}\n"
                      "  filter: {plugin: condition, input: acquire}\n  shape: {plugin: lagrange, input: filter}\n"
                      "  rbme: {plugin: chain, input: shape}\n  transform: {plugin: global, input: rbme}\n"
                      "  out: {plugin: null, input: transform}\n";
  const std::string log = (dir_ / "run.log").string();
  const pid_t pid = sf::test::spawn(
      STRAINFLOW_CLI, {"run", g, "--quiet", "--duration", std::to_string(seconds), "--stats-json", stats}, log);
  std::vector<long> rss;
  for (int s = 0; s < seconds; ++s) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const long kb = rss_kb(pid);
    if (kb > 0) rss.push_back(kb);
  }
  ASSERT_EQ(sf::test::wait_exit(pid), 0) << sf::test::read_file(log);
  ASSERT_GE(rss.size(), 4u);
  const long settled = rss[rss.size() / 4], last = rss.back(), peak = *std::max_element(rss.begin(), rss.end());
  std::printf("soak %d s: RSS %ld kB after a quarter, %ld kB at the end, %ld kB peak\n", seconds, settled, last, peak);
  EXPECT_LE(last - settled, 2048) << "resident memory grew by more than 2 MB after warming up";
  const std::string s = sf::test::read_file(stats);
  // Every node's count of dropped scans, board gaps and drops seen is zero.
  for (const std::string key : {"\"dropped_scans\": ", "\"gap_scans\": ", "\"drop_seen\": "}) {
    int nodes = 0;
    for (size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + 1), ++nodes)
      EXPECT_EQ(std::strtoull(s.c_str() + at + key.size(), nullptr, 10), 0u) << key << "\n" << s;
    EXPECT_EQ(nodes, 6) << key;
  }
  // 10 kHz for the whole run: the sink saw (nearly) every scan the clock made.
  const size_t at = s.rfind("\"scans_in\": ");
  ASSERT_NE(at, std::string::npos) << s;
  const double scans = std::strtod(s.c_str() + at + 12, nullptr);
  EXPECT_GT(scans, 0.95 * 10000 * seconds) << s;
}

}  // namespace
