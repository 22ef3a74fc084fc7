// SPDX-License-Identifier: Apache-2.0
// The condition stage alone: bridge formulas against hand-computed values,
// the Butterworth filter's -3 dB at cutoff and the notch's attenuation
// measured by filtering sines; and the plugin in the plugin harness:
// quality flags, parameter mistakes refused at their key.
#include <gtest/gtest.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/testing/harness.hpp>

#include <unistd.h>
#include <algorithm>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../conditioning.hpp"
#include "tests/support/test_support.hpp"

using namespace sf::cond;

namespace {

TEST(Bridge, QuarterHalfFullAgainstHandValues) {
  // Quarter: -4(-0.0005) / (2 (1 - 0.001)) = 0.002 / 1.998
  EXPECT_NEAR(bridge_strain(Bridge::kQuarter, -0.0005, 2.0, 0), 0.002 / 1.998, 1e-15);
  // with 1 ohm of lead on 100 ohm gages: times 1.01
  EXPECT_NEAR(bridge_strain(Bridge::kQuarter, -0.0005, 2.0, 0.01), 0.002 / 1.998 * 1.01, 1e-15);
  // Half (bending): -2(-0.001)/2 = 0.001; full (bending): -(-0.002)/2 = 0.001
  EXPECT_NEAR(bridge_strain(Bridge::kHalf, -0.001, 2.0, 0), 0.001, 1e-15);
  EXPECT_NEAR(bridge_strain(Bridge::kHalf, -0.001, 2.0, 0.02), 0.00102, 1e-15);
  EXPECT_NEAR(bridge_strain(Bridge::kFull, -0.002, 2.0, 0), 0.001, 1e-15);
  EXPECT_NEAR(bridge_strain(Bridge::kFull, 0.0011, 2.1, 0.5), -0.0011 / 2.1, 1e-15);  // no lead term in a full bridge
}

// Steady-state amplitude of a filtered sine, measured on the output.
double measured_gain(std::vector<Biquad> chain, double f, double fs) {
  const int n = static_cast<int>(fs * 4);  // 4 s: transients die out in the first half
  double peak = 0;
  for (int i = 0; i < n; ++i) {
    double x = std::sin(2 * M_PI * f * i / fs);
    for (auto& s : chain) x = s.step(x);
    if (i > n / 2) peak = std::max(peak, std::abs(x));
  }
  return peak;
}

TEST(Butterworth, MinusThreeDecibelsAtCutoff) {
  const double fs = 2000, fc = 50;
  for (int order : {2, 4, 6}) {
    const auto chain = butterworth_lowpass(order, fc, fs);
    EXPECT_NEAR(20 * std::log10(measured_gain(chain, fc, fs)), -3.0103, 0.02) << "order " << order;
    EXPECT_NEAR(measured_gain(chain, 2, fs), 1.0, 1e-3) << "order " << order;  // passband
    // Stopband: the analog prototype falls 20 N dB a decade; the bilinear
    // transform only steepens it.
    EXPECT_LT(20 * std::log10(measured_gain(chain, 10 * fc, fs)), -20.0 * order + 1) << "order " << order;
  }
}

TEST(Notch, AttenuatesMainsAndPassesTheRest) {
  const double fs = 1000;
  const std::vector<Biquad> n50 = {rbj_notch(50, fs, 30)};
  EXPECT_LT(20 * std::log10(measured_gain(n50, 50, fs)), -40.0);
  EXPECT_GT(20 * std::log10(measured_gain(n50, 40, fs)), -0.5);
  EXPECT_GT(20 * std::log10(measured_gain(n50, 5, fs)), -0.01);
  const std::vector<Biquad> n60 = {rbj_notch(60, fs, 30)};
  EXPECT_LT(20 * std::log10(measured_gain(n60, 60, fs)), -40.0);
}

TEST(Butterworth, FourChannelsInterleavedEqualOneAtATime) {
  // The stage filters four columns at once; each must come out as if
  // filtered alone.
  const Biquad q = butterworth_lowpass(2, 30, 1000)[0];
  std::vector<std::vector<double>> cols(4, std::vector<double>(500));
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i < 500; ++i) cols[c][i] = std::sin(0.01 * (c + 1) * i) + 0.1 * c;
  auto alone = cols;
  for (auto& col : alone) {
    Biquad s = q;
    for (auto& x : col) x = s.step(x);
  }
  double state[8] = {};
  double* ptr[4] = {cols[0].data(), cols[1].data(), cols[2].data(), cols[3].data()};
  biquad_lanes<4>(q, ptr, state, 250);  // in two calls: the state carries over
  for (auto& p : ptr) p += 250;
  biquad_lanes<4>(q, ptr, state, 250);
  for (int c = 0; c < 4; ++c) EXPECT_EQ(cols[c], alone[c]) << c;
}

TEST(Conditioning, FilterDesignIsRefusedOutsideNyquist) {
  EXPECT_THROW(butterworth_lowpass(4, 600, 1000), std::invalid_argument);
  EXPECT_THROW(butterworth_lowpass(3, 100, 1000), std::invalid_argument);
}

// The message a harness gives for these parameters (empty if accepted).
std::string refusal(const std::string& params) {
  try {
    sf::testing::Harness h(sf::test::kRobot);
    h.source(sf::channels::robot_scan(h.robot()));
    h.add("condition", params);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(ConditionPlugin, MistakesAreRefusedNamingTheirKey) {
  EXPECT_NE(refusal("{channel_map: {AI1: {role: l2_s1_g2, unit: deg}}}")
                .find("channel_map.AI1.unit: 'deg' is an angle unit, but 'l2_s1_g2' is a strain"),
            std::string::npos);
  EXPECT_NE(refusal("{sample_rate_hz: 1000, lowpass_hz: 100, decimate: 10}")
                .find("decimate: keeping 1 in 10 of 1000 Hz leaves 100 Hz; set lowpass_hz below its Nyquist "
                      "frequency, 50 Hz"),
            std::string::npos);
  EXPECT_NE(refusal("{lowpass_hz: 10}").find("sample_rate_hz: the filters need the board's scan rate"),
            std::string::npos);
  EXPECT_NE(refusal("{bridge: diagonal}").find("condition.bridge: expected one of quarter|half|full"),
            std::string::npos)
      << refusal("{bridge: diagonal}");
  EXPECT_EQ(refusal("{source: strain, lowpass_hz: 10, sample_rate_hz: 1000}"), "");
}

// A calibration file's offsets and gains are finite numbers, or refused
// naming the file and line.
TEST(ConditionPlugin, CalibrationValuesMustBeFinite) {
  const std::string cal =
      (std::filesystem::temp_directory_path() / ("sf_cal_" + std::to_string(::getpid()) + ".csv")).string();
  for (const char* row : {"l2_s1_g1,nan,1", "l2_s1_g1,0,inf", "l2_s1_g1,1e999,1", "l2_s1_g1,0.001,x"}) {
    std::ofstream(cal) << "channel,offset,gain\nl2_s1_g2,0.001,1\n" << row << "\n";
    const std::string m = refusal("{calibration: " + cal + "}");
    EXPECT_NE(m.find(cal + ":3: "), std::string::npos) << row << ": " << m;
    EXPECT_NE(m.find("is not a finite number"), std::string::npos) << row << ": " << m;
  }
  std::ofstream(cal) << "channel,offset,gain\nl2_s1_g2,0.001,1.01\n";
  EXPECT_EQ(refusal("{calibration: " + cal + "}"), "");
  std::filesystem::remove(cal);
}

// NaN, a board at its limit, an open gage: each flags its scan, and the
// flag reaches what a sink after the estimator sees.
TEST(ConditionPlugin, QualityFlagsTravelToTheSink) {
  sf::testing::Harness h(sf::test::kRobot, 8);
  const auto names = sf::channels::robot_scan(h.robot());
  h.source(names);
  h.add("condition", "{source: strain, saturation: 0.5, range: 0.05}");
  h.add("lagrange");
  h.add("chain");
  h.add("global");
  h.start();
  // Rows: 0 clean, 1 NaN on l2_s2_g3, 2 l3_s1_g1 at the board's limit
  // (here 0.5), 3 l2_rp_e45 open (0.2 = 20% strain), 4 clean.
  h.set_scans(5);
  for (const auto& c : names)
    for (uint32_t row = 0; row < 5; ++row) h.input(c)[row] = c == "t" ? row * 0.001 : 1e-5;
  h.input("l2_s2_g3")[1] = std::nan("");
  h.input("l3_s1_g1")[2] = -0.5;
  h.input("l2_rp_e45")[3] = 0.2;
  ASSERT_EQ(h.push(), SF_OK) << h.error();
  EXPECT_EQ(h.flags(0), 0u);
  EXPECT_EQ(h.flags(1), SF_FLAG_NAN);
  EXPECT_EQ(h.flags(2), SF_FLAG_SATURATED | SF_FLAG_RANGE);  // -0.5 is also beyond range
  EXPECT_EQ(h.flags(3), SF_FLAG_RANGE);
  EXPECT_EQ(h.flags(4), 0u);
  h.stop();
}

}  // namespace
