// SPDX-License-Identifier: Apache-2.0
// threads: auto's balancer on its own: windows of made-up costs, and the
// moves it must (and must not) decide, each worked out by hand from the
// rules in balancer.cpp (5% to propose, 2% to keep, 85% saturated, 20
// windows refused after an undo, doubled each time).
#include <gtest/gtest.h>

#include <vector>

#include "core/src/balancer.hpp"

namespace {

using Move = sf::Balancer::Move;

// A run of a driver and nodes behind it, fed one 50 ms window at a time.
struct Rig {
  static constexpr int64_t kWall = 50'000'000;
  static constexpr uint64_t kScans = 1000;  // sampled scans in a window
  explicit Rig(const std::vector<uint32_t>& decimations) : z(decimations), c(decimations.size()) {
    z.window_due(t);  // the first block starts the first window
  }
  // costs[i]: CPU ns per scan node i sees (costs[0]: the driver's reads);
  // busy[i]: the fraction of the window node i spent in process() (busy[0]:
  // the driver's reads that brought scans). idle: the driver waited once.
  Move window(const std::vector<double>& costs, const std::vector<double>& busy, bool idle = false,
              bool stopping = false) {
    z.read_cpu(static_cast<uint64_t>(costs[0] * kScans), kScans);
    z.read_done(true, static_cast<int64_t>(busy[0] * kWall));
    if (idle) z.read_done(false, 0);
    for (size_t i = 1; i < c.size(); ++i) {
      c[i].cpu_ns += static_cast<uint64_t>(costs[i] * kScans);
      c[i].cpu_scans += kScans;
      c[i].busy_ns += static_cast<uint64_t>(busy[i] * kWall);
    }
    for (int b = 1; b <= 32; ++b) {
      const bool due = z.window_due(t + b * kWall / 32);
      EXPECT_EQ(due, b == 32) << "block " << b;
    }
    t += kWall;
    const Move m = z.decide(t, c, stopping);
    z.moved(m);
    return m;
  }
  sf::Balancer z;
  std::vector<sf::Balancer::Counters> c;
  int64_t t = 1'000'000'000;
};

const std::vector<double> kLopsided{100, 300, 300};  // A: 100 ns/scan, B: 600
const std::vector<double> kBSaturated{0.2, 0.45, 0.45};

TEST(Balancer, PullsBsFirstNodeWhenBIsSaturatedAndTheMovePays) {
  Rig r({1, 1, 1});
  // A 100, B 600: the pull gives max(400, 300) = 400 < 0.95 * 600.
  EXPECT_EQ(r.window(kLopsided, kBSaturated), Move::kPull);
  EXPECT_EQ(r.z.cut(), 2u);
  EXPECT_EQ(r.z.moves(), 1);
  // Two windows of cooldown, then the trial: A 400, B 300, the slower side
  // 400 <= 0.98 * 600, so the move is kept; B (300, 45% busy) is not
  // saturated and nothing moves after.
  for (int w = 0; w < 6; ++w) EXPECT_EQ(r.window(kLopsided, kBSaturated), Move::kNone) << "window " << w;
  EXPECT_EQ(r.z.cut(), 2u);
  EXPECT_EQ(r.z.undone(), 0);
}

TEST(Balancer, NothingMovesUnlessASideIsSaturatedOrWhenStopping) {
  Rig r({1, 1, 1});
  // B 80% busy: under 85%, however lopsided the costs.
  for (int w = 0; w < 5; ++w) EXPECT_EQ(r.window(kLopsided, {0.2, 0.4, 0.4}), Move::kNone);
  EXPECT_EQ(r.window(kLopsided, kBSaturated, false, true), Move::kNone);
  EXPECT_EQ(r.window(kLopsided, kBSaturated), Move::kPull);
}

TEST(Balancer, AMoveThatDidNotPayIsUndoneAndRefusedForLongerEachTime) {
  Rig r({1, 1, 1});
  const std::vector<double> worse{100, 600, 300};            // after the pull: n1 costs twice as much on A
  ASSERT_EQ(r.window(kLopsided, kBSaturated), Move::kPull);  // window 1
  EXPECT_EQ(r.window(worse, kBSaturated), Move::kNone);      // 2, 3: cooldown
  EXPECT_EQ(r.window(worse, kBSaturated), Move::kNone);
  // 4, the trial: A 700 > 0.98 * 600: undone, and the pull from cut 1
  // refused until window 4 + 20.
  EXPECT_EQ(r.window(worse, kBSaturated), Move::kPush);
  EXPECT_EQ(r.z.cut(), 1u);
  EXPECT_EQ(r.z.undone(), 1);
  for (int w = 5; w < 24; ++w) EXPECT_EQ(r.window(kLopsided, kBSaturated), Move::kNone) << "window " << w;
  EXPECT_EQ(r.window(kLopsided, kBSaturated), Move::kPull);  // 24
  EXPECT_EQ(r.window(worse, kBSaturated), Move::kNone);      // 25, 26
  EXPECT_EQ(r.window(worse, kBSaturated), Move::kNone);
  EXPECT_EQ(r.window(worse, kBSaturated), Move::kPush);  // 27: undone again, refused until 27 + 40
  for (int w = 28; w < 67; ++w) EXPECT_EQ(r.window(kLopsided, kBSaturated), Move::kNone) << "window " << w;
  EXPECT_EQ(r.window(kLopsided, kBSaturated), Move::kPull);  // 67
  EXPECT_EQ(r.z.moves(), 5);
  EXPECT_EQ(r.z.undone(), 2);
}

TEST(Balancer, PushesAsLastNodeWhenAIsSaturated) {
  Rig r({1, 1, 1});
  ASSERT_EQ(r.window(kLopsided, kBSaturated), Move::kPull);
  for (int w = 0; w < 3; ++w) ASSERT_EQ(r.window(kLopsided, kBSaturated), Move::kNone);  // cooldown, kept
  // Now A (driver, n1) costs 100 + 900 and is saturated; B (n2) 100. The
  // push gives max(100, 1000) = 1000: not under 0.95 * 1000, so it stays...
  const std::vector<double> a_heavy{100, 900, 100};
  const std::vector<double> a_busy{0.45, 0.45, 0.1};
  EXPECT_EQ(r.window(a_heavy, a_busy), Move::kNone);
  // ...and A is not saturated while its driver waits for data.
  const std::vector<double> a_split{600, 400, 100};  // push n1: max(600, 500) < 950
  EXPECT_EQ(r.window(a_split, a_busy, true), Move::kNone);
  EXPECT_EQ(r.window(a_split, a_busy), Move::kPush);
  EXPECT_EQ(r.z.cut(), 1u);
}

TEST(Balancer, CostsBehindADecimatorCountPerDriverScan) {
  // n2 costs 1000 ns a scan it sees. Behind a 10x decimator that is 100 a
  // driver scan: B is 500, the pull max(500, 100) = 500, not < 475.
  Rig decimated({1, 10, 1});
  EXPECT_EQ(decimated.window({100, 400, 1000}, kBSaturated), Move::kNone);
  // Without the decimator B is 1400 and the pull max(500, 1000) pays.
  Rig plain({1, 1, 1});
  EXPECT_EQ(plain.window({100, 400, 1000}, kBSaturated), Move::kPull);
}

TEST(Balancer, SamplesCpuTimeOnlyWhileASideIsAtLeastHalfBusy) {
  Rig r({1, 1, 1});
  EXPECT_FALSE(r.z.sample_cpu());
  r.window(kLopsided, {0.1, 0.2, 0.2});  // B 40%
  EXPECT_FALSE(r.z.sample_cpu());
  r.window(kLopsided, {0.1, 0.3, 0.3});  // B 60%
  EXPECT_TRUE(r.z.sample_cpu());
}

}  // namespace
