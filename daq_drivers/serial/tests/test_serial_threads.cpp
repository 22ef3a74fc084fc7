// SPDX-License-Identifier: Apache-2.0
// The serial driver's counters are written by the thread that reads the
// port and read by any other (the summary, --stats-json, the view): here
// the driver reads the emulated board in the plugin harness while a
// second thread reads its counters all along, as ThreadSanitizer checks
// (label tsan). The counts the reader sees never run backwards, and at
// the end equal what was delivered.
#include <gtest/gtest.h>
#include <signal.h>
#include <strainflow/testing/harness.hpp>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include "tests/support/test_support.hpp"

namespace {

namespace fs = std::filesystem;

std::map<std::string, double> read_counters(const sf::testing::Harness& h) {
  const char* names[64];
  double values[64];
  const uint32_t n = h.descriptor(0).counters(h.instance(0), names, values, 64);
  std::map<std::string, double> out;
  for (uint32_t k = 0; k < n && k < 64; ++k) out[names[k]] = values[k];
  return out;
}

TEST(SerialThreads, CountersAreReadWhileTheDriverCountsThem) {
  const fs::path dir = fs::temp_directory_path() / ("sf_serial_threads_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string link = (dir / "board.tty").string();
  const pid_t board = sf::test::spawn(SERIAL_BOARD,
                                      {"--link", link, "--format", "binary", "--channels", "4", "--rate", "5000",
                                       "--scans", "5000", "--crc-errors", "20"},
                                      (dir / "board.log").string());
  for (int i = 0; i < 400 && !fs::is_symlink(link); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const std::string planar = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/planar_two_link.yaml";
  sf::testing::Harness h(planar, 64);
  h.add("serial", "{device: " + link + ", format: binary, channels: [a, b, c, d]}");
  h.start();
  std::atomic<bool> done{false};
  double seen_max = 0;
  bool backwards = false;
  std::thread reader([&] {
    while (!done.load(std::memory_order_acquire)) {
      const double scans = read_counters(h)["scans"];
      backwards |= scans < seen_max;
      seen_max = std::max(seen_max, scans);
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  uint64_t delivered = 0;
  for (int quiet = 0; quiet < 10 && delivered < 5000 - 20;) {
    ASSERT_GE(h.read(64, 20'000'000), 0) << h.error();
    delivered += h.block().n;
    quiet = h.block().n ? 0 : quiet + 1;
  }
  done.store(true, std::memory_order_release);
  reader.join();
  h.stop();
  ::kill(board, SIGTERM);
  sf::test::wait_exit(board);
  fs::remove_all(dir);
  const auto c = read_counters(h);
  EXPECT_FALSE(backwards);
  EXPECT_EQ(delivered, 5000u - 20u);
  EXPECT_EQ(c.at("scans"), static_cast<double>(delivered));
  EXPECT_EQ(c.at("frames_bad_crc"), 20);
  EXPECT_GT(seen_max, 0);
}

}  // namespace
