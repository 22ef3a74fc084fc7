// SPDX-License-Identifier: Apache-2.0
// The plugin harness: a plugin alone on one block, its parameters checked
// as in a graph, the block stamped by the harness's own clock.
#include <gtest/gtest.h>
#include <strainflow/testing/harness.hpp>

#include <cstring>
#include <string>
#include <vector>

#include <strainflow/channels.hpp>

#include "tests/support/test_support.hpp"

namespace {

using sf::testing::Harness;

TEST(Harness, PushesABlockThroughAStage) {
  Harness h(sf::test::kRobot, 16, {STRAINFLOW_TEST_PLUGIN_DIR});
  h.source({"x"});
  h.add("tgood", "{gain: 3}");
  h.start();
  h.set_scans(4);
  for (int i = 0; i < 4; ++i) h.input("x")[i] = 0.5 * i;
  ASSERT_EQ(h.push(), SF_OK) << h.error();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(h.column("y")[i], 1.5 * i);
  EXPECT_EQ(h.outputs(0), std::vector<std::string>{"y"});
}

TEST(Harness, ClockStampsEveryScan) {
  Harness h(sf::test::kRobot, 8, {STRAINFLOW_TEST_PLUGIN_DIR});
  h.source({"x"});
  h.add("tgood");
  h.set_clock(1'000'000'000, 250'000);  // 4 kHz from t = 1 s
  h.set_scans(3);
  h.set_scans(5);  // the run goes on: sequence numbers continue
  const sf_block& b = h.block();
  ASSERT_EQ(b.n, 5u);
  for (uint32_t i = 0; i < 5; ++i) {
    EXPECT_EQ(b.seq[i], 3u + i);
    EXPECT_EQ(b.t_ns[i], 1'000'000'000 + static_cast<int64_t>(3 + i) * 250'000);
  }
}

TEST(Harness, ParametersAreCheckedAsInAGraph) {
  Harness h(sf::test::kRobot, 8, {STRAINFLOW_TEST_PLUGIN_DIR});
  h.source({"x"});
  try {
    h.add("tgood", "{gain: 11}");
    FAIL() << "gain 11 accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("tgood.gain: expected a number in [-10, 10], found 11"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(h.add("tgood", "{gian: 1}"), std::exception);
  EXPECT_THROW(h.add("tgood", "[1, 2]"), std::exception);
  EXPECT_THROW(h.add("no_such_plugin"), std::exception);
}

TEST(Harness, ReadsADriverAndFeedsWhatFollows) {
  Harness h(sf::test::kRobot, 32, {STRAINFLOW_TEST_PLUGIN_DIR});
  h.add("tcounter", "{count: 20}");
  h.add("tgood", "{gain: 2}");
  h.start();
  ASSERT_EQ(h.read(32, 1'000'000), SF_END);
  ASSERT_EQ(h.block().n, 20u);
  ASSERT_EQ(h.push(), SF_OK);
  for (uint32_t i = 0; i < 20; ++i) {
    EXPECT_EQ(h.column("x")[i], static_cast<double>(i));  // tcounter: x is the sequence number
    EXPECT_EQ(h.column("y")[i], 2.0 * i);
  }
  h.stop();
}

TEST(Harness, RefusesWhatAGraphWould) {
  Harness h(sf::test::kRobot, 8, {STRAINFLOW_TEST_PLUGIN_DIR});
  h.source({"z"});
  try {
    h.add("tgood");
    FAIL() << "a stage without its input channel was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("plugin 'tgood' needs channel 'x'"), std::string::npos) << e.what();
  }
  Harness d(sf::test::kRobot, 8, {STRAINFLOW_TEST_PLUGIN_DIR});
  d.source({"x"});
  EXPECT_THROW(d.add("tcounter"), std::exception);  // a driver comes first
  d.add("tgood");
  d.block();
  EXPECT_THROW(d.add("tgood", "{out: w}"), std::exception);  // the block is in use
  EXPECT_THROW(d.set_scans(9), std::exception);              // more than a block holds
}

}  // namespace

// The chain's exact variant runs a block whose tip rotations are all small
// by Exp's and Log's series alone, and any other with both forms and a
// choice per scan: the same bits either way. One scan twisted past the
// series' bound sends the block down the other path; every other scan must
// come out as it did through the series.
TEST(Harness, ChainKernelKeepsThePerScanBits) {
  namespace ch = sf::channels;
  Harness h(sf::test::kRobot, 64, {STRAINFLOW_TEST_PLUGIN_DIR});
  std::vector<std::string> in = {"yaw", "shoulder", "elbow"};
  for (const auto& t : ch::all_tips(h.robot())) in.push_back(t);
  h.source(in);
  h.add("chain", "{variant: exact}");
  h.start();
  auto fill = [&](double twist) {
    h.set_scans(64);
    uint64_t x = 12345;
    auto u = [&] {  // a small LCG: values in [-1, 1)
      x = x * 6364136223846793005ULL + 1442695040888963407ULL;
      return static_cast<double>(x >> 11) / 4503599627370496.0 - 1.0;
    };
    for (uint32_t i = 0; i < 64; ++i) {
      h.input("yaw")[i] = 0.2 - 0.005 * i;
      h.input("shoulder")[i] = 0.3 + 0.01 * i;
      h.input("elbow")[i] = -0.6 + 0.007 * i;
      for (const auto& t : ch::all_tips(h.robot())) h.input(t)[i] = 3e-3 * u();
    }
    h.input("l2_tx")[7] = twist;
  };
  std::vector<std::string> outs = ch::eecp_outputs();
  for (const auto& c : ch::joint_positions(h.robot())) outs.push_back(c);
  fill(3e-3);
  ASSERT_EQ(h.push(), SF_OK) << h.error();
  std::vector<std::vector<double>> kernel;
  for (const auto& o : outs) kernel.emplace_back(h.column(o), h.column(o) + 64);
  fill(0.1);  // 100 mrad: past the series' 31.6
  ASSERT_EQ(h.push(), SF_OK) << h.error();
  for (size_t k = 0; k < outs.size(); ++k)
    for (uint32_t i = 0; i < 64; ++i) {
      if (i == 7) continue;
      ASSERT_EQ(std::memcmp(&kernel[k][i], &h.column(outs[k])[i], sizeof(double)), 0) << outs[k] << " " << i;
    }
  bool moved = false;  // the twisted scan itself did
  for (size_t k = 0; k < outs.size(); ++k) moved = moved || kernel[k][7] != h.column(outs[k])[7];
  EXPECT_TRUE(moved);
}

// global places the base in a world frame: at (1, 2, 3), turned by roll
// pi/2 then yaw pi/2 (R = Rz Rx, a URDF origin). By hand: Rx(pi/2) takes
// y to z and Rz(pi/2) x to y, so R (1, 0, 0) = (0, 1, 0), R (0, 1, 0) =
// (0, 0, 1), R (0, 0, 1) = (1, 0, 0). Positions move by t as well; the
// deflection and the rotation vector only turn.
TEST(Harness, GlobalPlacesTheBaseInTheWorld) {
  namespace ch = sf::channels;
  Harness h(sf::test::kRobot, 16, {STRAINFLOW_TEST_PLUGIN_DIR});
  std::vector<std::string> in = ch::eecp_outputs();
  for (const auto& c : ch::joint_positions(h.robot())) in.push_back(c);
  h.source(in);
  h.add("global", "{x: 1, y: 2, z: 3, roll: 1.5707963267948966, yaw: 1.5707963267948966}");
  h.start();
  h.set_scans(2);
  for (const auto& c : in) h.input(c)[0] = h.input(c)[1] = 0;
  h.input("x")[0] = 1;      // the EECP at (1, 0, 0)
  h.input("dy")[0] = 1e-3;  // deflected along y
  h.input("rz")[0] = 2e-3;  // turned about z
  h.input("p_elbow_y")[1] = 0.5;
  ASSERT_EQ(h.push(), SF_OK) << h.error();
  const auto at = [&](const std::string& c, uint32_t i) { return h.column(c)[i]; };
  EXPECT_NEAR(at("x", 0), 1, 1e-15);
  EXPECT_NEAR(at("y", 0), 3, 1e-15);  // 2 + 1
  EXPECT_NEAR(at("z", 0), 3, 1e-15);
  EXPECT_NEAR(at("dx", 0), 0, 1e-18);
  EXPECT_NEAR(at("dz", 0), 1e-3, 1e-18);  // y turns into z; no translation
  EXPECT_NEAR(at("rx", 0), 2e-3, 1e-18);  // z turns into x
  EXPECT_NEAR(at("ry", 0), 0, 1e-18);
  EXPECT_NEAR(at("p_elbow_x", 1), 1, 1e-15);
  EXPECT_NEAR(at("p_elbow_y", 1), 2, 1e-15);
  EXPECT_NEAR(at("p_elbow_z", 1), 3.5, 1e-15);  // (0, 0.5, 0) turned to (0, 0, 0.5), then moved
  // At the world's origin it is a copy, bit for bit.
  Harness c(sf::test::kRobot, 16, {STRAINFLOW_TEST_PLUGIN_DIR});
  c.source(in);
  c.add("global");
  c.start();
  c.set_scans(1);
  for (const auto& n : in) c.input(n)[0] = 0.1234567 * static_cast<double>(n.size());
  ASSERT_EQ(c.push(), SF_OK) << c.error();
  for (const auto& n : in) EXPECT_EQ(c.column(n)[0], 0.1234567 * static_cast<double>(n.size())) << n;
}
