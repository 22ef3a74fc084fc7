// SPDX-License-Identifier: Apache-2.0
// The sim board as a physical system, checked against numbers it does not
// compute itself: Bredt's torsion against the paper's lever-arm formula
// (their ratio is (h - t) / h exactly), the swept sine's cycle count and
// instantaneous frequency from the chirp's closed form, the precomputed
// period against live generation, and quarter bridges read in volts through
// lead wires back to the strain the truth channels imply.
#include <gtest/gtest.h>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/test_support.hpp"

namespace {

using sf::test::read_table;
using sf::test::Table;

class SimBoard : public sf::test::TempDirTest {
 protected:
  // sim (given params) -> condition -> lagrange -> chain exact -> global ->
  // csv with the truth channels; returns the Estimate CSV.
  Table estimate(const std::string& sim, const std::string& filter, const std::string& robot, int scans) {
    const std::string csv = (dir_ / "est.csv").string(), g = (dir_ / "g.yaml").string();
    std::ofstream(g)
        << "robot: " << robot << "\nnodes:\n  acquire: {plugin: sim, " << sim
        << "}\n  filter: {plugin: condition, input: acquire" << filter
        << "}\n  shape: {plugin: lagrange, input: filter}\n"
           "  rbme: {plugin: chain, input: shape, variant: exact}\n  transform: {plugin: global, input: rbme}\n"
           "  csv: {plugin: csv, input: transform, path: "
        << csv
        << ", extra: [true_dx, true_dy, true_dz, true_l2_v, true_l3_v, true_l2_w, true_l3_w, true_l2_tx, "
           "true_l3_tx]}\n";
    run(g, scans);
    return read_table(csv);
  }
  // The sim's raw scans as a Scan CSV.
  Table scans(const std::string& sim, int n) {
    const std::string csv = (dir_ / "raw.csv").string(), g = (dir_ / "raw.yaml").string();
    std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n  acquire: {plugin: sim, " << sim
                     << "}\n  raw: {plugin: csv, input: acquire, format: scan, path: " << csv << "}\n";
    run(g, n);
    return read_table(csv);
  }
  void run(const std::string& g, int n) {
    const std::string log = (dir_ / "run.log").string();
    ASSERT_EQ(
        sf::test::wait_exit(sf::test::spawn(STRAINFLOW_CLI, {"run", g, "--scans", std::to_string(n), "--quiet"}, log)),
        0)
        << sf::test::read_file(log);
  }
  // The default robot with torsion_depth (0.0508 = h on both links) set.
  std::string robot_with_torsion_depth(const std::string& depth) {
    std::string text = sf::test::read_file(sf::test::kRobot);
    const std::string from = "torsion_depth: 0.0508";
    int n = 0;
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + 1), ++n)
      text.replace(at, from.size(), "torsion_depth: " + depth);
    EXPECT_EQ(n, 2);
    const std::string path = (dir_ / "robot.yaml").string();
    std::ofstream(path) << text;
    sf::test::put_robot_urdf(dir_);
    return path;
  }
};

// The default robot's links are 2 in (50.8 mm) square tubes with a 1/8 in
// (3.175 mm) wall.
constexpr double kH = 0.0508, kT = 0.003175;

TEST_F(SimBoard, OffAxisPayloadTwistsAndBendsTheLinksOutOfPlane) {
  const std::string pose = "rate_hz: max, shoulder: 0.6, elbow: -1.5, yaw: 0.3, payload: 20, payload_offset: -0.3";
  // The paper's twist, 2 x gt / torsion_depth, with torsion_depth = h reads
  // Bredt's twist of a square tube low by exactly (h - t) / h: the shear
  // strain is T / (2 A_m t G) and the twist rate T p_m / (4 A_m^2 t G), so
  // twist = 2 gamma x / (h - t) with A_m = (h - t)^2, p_m = 4 (h - t).
  {
    const Table e = estimate(pose, "", sf::test::kRobot, 20);
    ASSERT_EQ(e.rows.size(), 20u);
    for (size_t r = 0; r < e.rows.size(); ++r)
      for (const char* l : {"l2", "l3"}) {
        const std::string L = l;
        ASSERT_GT(std::abs(e.at(r, "true_" + L + "_tx")), 1e-4) << "the payload should twist " << L;
        EXPECT_NEAR(e.at(r, L + "_tx") / e.at(r, "true_" + L + "_tx"), (kH - kT) / kH, 1e-9) << L;
        // Out-of-plane bending under the couple's constant moment: exact.
        ASSERT_GT(std::abs(e.at(r, "true_" + L + "_w")), 1e-5);
        EXPECT_NEAR(e.at(r, L + "_w"), e.at(r, "true_" + L + "_w"), 1e-9 * std::abs(e.at(r, "true_" + L + "_w")));
      }
  }
  // With the tube's mean side as the lever arm the estimate is exact, and
  // so is the EECP deflection in G, out of the plane included.
  {
    const Table e = estimate(pose, "", robot_with_torsion_depth(std::to_string(kH - kT)), 20);
    for (size_t r = 0; r < e.rows.size(); ++r) {
      double err = 0, mag = 0;
      for (const char* k : {"dx", "dy", "dz"}) {
        err += std::pow(e.at(r, k) - e.at(r, std::string("true_") + k), 2);
        mag += std::pow(e.at(r, std::string("true_") + k), 2);
      }
      ASSERT_GT(std::abs(e.at(r, "true_dz")), 1e-3) << "the twist should move the EECP out of the plane";
      EXPECT_LT(std::sqrt(err), 1e-9 * std::sqrt(mag));
      EXPECT_NEAR(e.at(r, "l2_tx"), e.at(r, "true_l2_tx"), 1e-9 * std::abs(e.at(r, "true_l2_tx")));
    }
  }
}

TEST_F(SimBoard, SweepRisesLinearlyFromStartToEndFrequency) {
  // 1 Hz to 5 Hz over 4 s, sampled at 1 kHz of signal time: the phase is
  // 2 pi (f0 t + (f1 - f0) t^2 / (2 T)), so a sweep holds (f0 + f1) T / 2 =
  // 12 cycles and the instantaneous frequency at t is f0 + (f1 - f0) t / T.
  const Table s = scans(
      "rate_hz: max, signal_rate_hz: 1000, motion: sweep, frequency: 1, sweep_to: 5, sweep_time: 4,"
      " amplitude: 0.2, shoulder: 0.1",
      4000);
  ASSERT_EQ(s.rows.size(), 4000u);
  std::vector<double> up;  // upward zero crossings of shoulder - centre, interpolated
  for (size_t r = 1; r < s.rows.size(); ++r) {
    const double a = s.at(r - 1, "shoulder") - 0.1, b = s.at(r, "shoulder") - 0.1;
    if (a < 0 && b >= 0) up.push_back(s.at(r - 1, "t") + (s.at(r, "t") - s.at(r - 1, "t")) * (-a / (b - a)));
  }
  // The phase starts at 0 going up (t = 0 is not counted) and reaches
  // 24 pi at t = 4 s, just past the run's end at 3.999 s.
  EXPECT_EQ(up.size(), 11u);
  // Between crossings k and k+1 the phase grows by 2 pi: the crossing
  // times solve f0 t + (f1 - f0) t^2 / (2 T) = k, independently of the sim.
  for (size_t k = 0; k < up.size(); ++k) {
    const double a = 4.0 / (2 * 4), n = static_cast<double>(k + 1);  // a t^2 + t - n = 0
    const double expect = (-1 + std::sqrt(1 + 4 * a * n)) / (2 * a);
    EXPECT_NEAR(up[k], expect, 2e-4) << "crossing " << k + 1;
  }
}

TEST_F(SimBoard, PrecomputedPeriodMatchesLiveGenerationAndSaysSo) {
  // 25 Hz swing at 10 kHz: a period of 400 scans, a table of 11 periods
  // (4400 scans); 10000 scans cycle it twice and then some.
  const std::string sim = "rate_hz: max, motion: sine, frequency: 25, amplitude: 0.3, payload: 5, ring: 0";
  const Table table = scans(sim, 10000);
  EXPECT_NE(sf::test::read_file(dir_ / "run.log")
                .find("sim: rate_hz max: cycling a precomputed table of 4400 scans (11 periods of 400 scans, signal at "
                      "10000 Hz)"),
            std::string::npos)
      << sf::test::read_file(dir_ / "run.log");
  const Table live = scans(sim + ", precompute: false", 10000);
  ASSERT_EQ(table.rows.size(), 10000u);
  ASSERT_EQ(live.rows.size(), 10000u);
  ASSERT_EQ(table.head, live.head);
  double worst = 0;
  for (size_t r = 0; r < table.rows.size(); ++r)
    for (size_t c = 1; c < table.head.size(); ++c) {
      const double a = table.rows[r][c], b = live.rows[r][c];
      worst = std::max(worst, std::abs(a - b) / std::max(1e-3, std::abs(b)));
    }
  EXPECT_LT(worst, 1e-9) << "a cycled table must equal computing every scan";
  EXPECT_DOUBLE_EQ(table.at(9999, "t"), 0.9999);
  // With noise the table holds at least 65536 scans and its noise repeats
  // with it: here every 65600 scans (164 periods of 400).
  const Table noisy = scans("rate_hz: max, noise: 1e-6, motion: sine, frequency: 25", 70000);
  const size_t g = noisy.col("l2_s1_g1");
  EXPECT_EQ(noisy.rows[3][g], noisy.rows[3 + 65600][g]);  // 65600 = 164 periods of 400
  EXPECT_NE(noisy.rows[3][g], noisy.rows[3 + 400][g]);    // one period on: fresh noise
}

TEST_F(SimBoard, VoltsThroughLeadWiresBackToStrain) {
  // Quarter bridges at 5 V through 1.5 ohm leads on 120 ohm gages with a
  // 0.4 mV/V unstrained output: NI's formula undoes it, nulled from the
  // first 50 scans (the sim's offset is the same on every bridge).
  const std::string sim =
      "rate_hz: max, output: volts, excitation: 5, gage_resistance: 120, lead_resistance: 1.5,"
      " bridge_offset: 0.0004, gage_factor: 2.05, payload: 8, shoulder: 0.2, elbow: -0.9";
  const Table raw = scans(sim, 5);
  // Unstrained reading: 5 V x 0.4 mV/V = 2 mV plus the strain's part.
  EXPECT_NEAR(raw.at(0, "l2_s1_g1"), 0.002, 5e-4);
  EXPECT_NE(raw.at(0, "l2_s1_g1"), 0.002);
  const std::string cal = (dir_ / "cal.csv").string();
  {
    std::ofstream c(cal);
    for (const auto& h : raw.head)
      if (h.rfind("l2_", 0) == 0 || h.rfind("l3_", 0) == 0) c << h << ",0.0004,1\n";
  }
  const Table e =
      estimate(sim,
               ", source: volts, excitation: 5, gage_resistance: 120, lead_resistance: 1.5, gage_factor: 2.05,"
               " calibration: " +
                   cal,
               sf::test::kRobot, 20);
  for (size_t r = 0; r < e.rows.size(); ++r)
    for (const char* l : {"l2_v", "l3_v"})
      EXPECT_NEAR(e.at(r, l), e.at(r, std::string("true_") + l), 1e-9 * std::abs(e.at(r, std::string("true_") + l)));
}

// The board's hardware errors are inputs like any other: each bad one is
// refused before a run (exit 2), naming its key.
TEST_F(SimBoard, HardwareErrorsOutOfRangeAreRefusedNamingTheKey) {
  struct Case {
    const char *param, *key, *why;
  };
  const Case cases[] = {
      {"gage_gain: {l2_s1_g1: 3}", "acquire.gage_gain.l2_s1_g1", "gage_gain is a factor between 0.5 and 2"},
      {"gage_factor_error: {l3_rn_e90: 0.4}", "acquire.gage_factor_error.l3_rn_e90",
       "gage_factor_error is a factor between 0.5 and 2"},
      {"gage_factor_error: {l2_s1_g1: 1.01x}", "acquire.gage_factor_error.l2_s1_g1",
       "expected a number, found '1.01x'"},
      {"gage_gain: {shoulder: 1.01}", "acquire.gage_gain.shoulder", "'shoulder' is not a strain channel"},
      {"gage_offset: {l2_s9_g1: 1e-6}", "acquire.gage_offset.l2_s9_g1", "'l2_s9_g1' is not a strain channel"},
      {"shunt_strain: 0.5", "acquire.shunt_strain", "[-0.01, 0.01]"},
      {"shunt_strain: lots", "acquire.shunt_strain", "lots"},
  };
  for (const auto& [param, key, why] : cases) {
    const std::string g = (dir_ / "bad.yaml").string(), log = (dir_ / "bad.log").string();
    std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n  acquire: {plugin: sim, " << param
                     << "}\n  sink: {plugin: null, input: acquire}\n";
    EXPECT_EQ(sf::test::wait_exit(sf::test::spawn(STRAINFLOW_CLI, {"validate", g}, log)), 2) << param;
    const std::string text = sf::test::read_file(log);
    EXPECT_NE(text.find(key), std::string::npos) << param << ": " << text;
    EXPECT_NE(text.find(why), std::string::npos) << param << ": " << text;
  }
}

}  // namespace
