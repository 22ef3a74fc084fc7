// Conditioning: bridge formulas against hand-computed values, the
// Butterworth filter's -3 dB at cutoff and the notch's attenuation measured
// by filtering sines, and the stage end to end on the sim's bridge output.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../../plugins/condition/conditioning.hpp"
#include "test_support.hpp"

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

// sim (quarter-bridge ratios with a 1.5 mV/V offset) -> condition (bridge,
// offsets from a calibration file) -> lagrange: the tip deflection matches
// the sim's closed-form truth, so conversion and nulling are exact.
class ConditionStage : public sf::test::TempDirTest {};

TEST_F(ConditionStage, BridgeRatiosBackToStrainEndToEnd) {
  const std::string cal = (dir_ / "cal.csv").string();
  {
    std::ofstream c(cal);
    c << "channel,offset,gain\n";
    for (int l = 2; l <= 3; ++l) {
      for (int s = 1; s <= 3; ++s)
        for (int g = 1; g <= 4; ++g) c << "l" << l << "_s" << s << "_g" << g << ",0.0015,1\n";
      for (const char* r : {"rp", "rn"})
        for (const char* e : {"e0", "e45", "e90"}) c << "l" << l << "_" << r << "_" << e << ",0.0015,1\n";
    }
  }
  const std::string csv = (dir_ / "est.csv").string(), g = (dir_ / "g.yaml").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot
                   << "\nnodes:\n  acquire: {plugin: sim, rate_hz: max, output: bridge, gage_factor: 2.1, bridge_offset: 0.0015,"
                      " payload: 3, shoulder: 0.3}\n"
                      "  filter: {plugin: condition, input: acquire, source: bridge, bridge: quarter, gage_factor: 2.1,"
                      " calibration: " << cal << "}\n"
                      "  shape: {plugin: lagrange, input: filter}\n  rbme: {plugin: chain, input: shape}\n"
                      "  transform: {plugin: global, input: rbme}\n"
                      "  csv: {plugin: csv, input: transform, path: " << csv << ", extra: [true_l2_v, true_l3_v]}\n";
  const std::string log = (dir_ / "run.log").string();
  ASSERT_EQ(sf::test::wait_exit(sf::test::spawn(STRAINFLOW_CLI, {"run", g, "--scans", "200", "--quiet"}, log)), 0)
      << sf::test::read_file(log);
  std::stringstream ss(sf::test::read_file(csv));
  std::string line;
  std::getline(ss, line);
  int rows = 0;
  while (std::getline(ss, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) v.push_back(std::stod(x));
    // columns: seq t x y z dx dy dz rx ry rz l2_u l2_v(12) ... l3_v(18) ... flags(23) true_l2_v true_l3_v
    EXPECT_NEAR(v[12], v[24], 1e-9 * std::abs(v[24])) << line;
    EXPECT_NEAR(v[18], v[25], 1e-9 * std::abs(v[25])) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 200);
}

}  // namespace
