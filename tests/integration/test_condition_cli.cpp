// SPDX-License-Identifier: Apache-2.0
// The condition stage end to end through the CLI: the sim's bridge output
// back to strain, a logger's names and units through the channel map,
// mistakes in the map reported at their line, decimation beside a raw
// recorder. (The stage alone: plugins/condition/tests.)
#include <gtest/gtest.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "tests/support/test_support.hpp"

namespace {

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
  std::ofstream(g)
      << "robot: " << sf::test::kRobot
      << "\nnodes:\n  acquire: {plugin: sim, rate_hz: max, output: bridge, gage_factor: 2.1, bridge_offset: 0.0015,"
         " payload: 3, shoulder: 0.3}\n"
         "  filter: {plugin: condition, input: acquire, source: bridge, bridge: quarter, gage_factor: 2.1,"
         " calibration: "
      << cal
      << "}\n"
         "  shape: {plugin: lagrange, input: filter}\n  rbme: {plugin: chain, input: shape}\n"
         "  transform: {plugin: global, input: rbme}\n"
         "  csv: {plugin: csv, input: transform, path: "
      << csv << ", extra: [true_l2_v, true_l3_v]}\n";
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

using sf::test::read_table;
using sf::test::Table;

int run_cli(const std::vector<std::string>& args, const std::string& log) {
  return sf::test::wait_exit(sf::test::spawn(STRAINFLOW_CLI, args, log));
}

// The estimation tail every graph below ends in.
const char* kEstimate =
    "  shape: {plugin: lagrange, input: filter}\n  rbme: {plugin: chain, input: shape}\n"
    "  transform: {plugin: global, input: rbme}\n";

// A logger's file: the sim's scans with the strains renamed AI0..AI35 in
// microstrain, the encoders ENC_SH and ENC_EL in degrees and time in ms.
// Through condition's channel map it must give the estimate the SI file
// gives straight to lagrange.
TEST_F(ConditionStage, ChannelMapReadsALoggersOwnNamesAndUnits) {
  const std::string si = (dir_ / "si.csv").string(), logger = (dir_ / "logger.csv").string();
  const std::string g0 = (dir_ / "g0.yaml").string();
  std::ofstream(g0) << "robot: " << sf::test::kRobot
                    << "\nnodes:\n  acquire: {plugin: sim, rate_hz: max, output: strain, motion: sine, amplitude: 0.4,"
                       " frequency: 50, payload: 4, shoulder: 0.4, elbow: -0.6}\n"
                       "  raw: {plugin: csv, input: acquire, format: scan, path: "
                    << si << "}\n";
  const std::string log = (dir_ / "run.log").string();
  ASSERT_EQ(run_cli({"run", g0, "--scans", "300", "--quiet"}, log), 0) << sf::test::read_file(log);
  const Table t = read_table(si);
  std::map<std::string, std::pair<std::string, double>> rename;  // SI name -> logger name, multiplier
  std::string map = "    channel_map:\n";
  int ai = 0;
  for (const auto& h : t.head) {
    if (h.rfind("l2_", 0) == 0 || h.rfind("l3_", 0) == 0) {
      const std::string name = "AI" + std::to_string(ai++);
      rename[h] = {name, 1e6};
      map += "      " + name + ": {role: " + h + ", unit: ue}\n";
    }
  }
  ASSERT_EQ(ai, 36);
  rename["shoulder"] = {"ENC_SH", 180 / M_PI};
  rename["elbow"] = {"ENC_EL", 180 / M_PI};
  rename["t"] = {"TIME", 1e3};
  map +=
      "      ENC_SH: {role: shoulder, unit: deg}\n      ENC_EL: {role: elbow, unit: deg}\n"
      "      TIME: {role: t, unit: ms}\n";
  {
    std::ofstream out(logger);
    std::vector<double> mult;
    for (size_t c = 0; c < t.head.size(); ++c) {
      const auto it = rename.find(t.head[c]);
      out << (c ? "," : "") << (it == rename.end() ? t.head[c] : it->second.first);
      mult.push_back(it == rename.end() ? 1.0 : it->second.second);
    }
    out << "\n";
    char buf[64];
    for (const auto& r : t.rows) {
      for (size_t c = 0; c < r.size(); ++c) {
        std::snprintf(buf, sizeof buf, "%.17g", r[c] * mult[c]);
        out << (c ? "," : "") << buf;
      }
      out << "\n";
    }
  }
  const std::string e_si = (dir_ / "e_si.csv").string(), e_map = (dir_ / "e_map.csv").string();
  const std::string g1 = (dir_ / "g1.yaml").string(), g2 = (dir_ / "g2.yaml").string();
  std::ofstream(g1) << "robot: " << sf::test::kRobot << "\nnodes:\n  filter: {plugin: replay, path: " << si << "}\n"
                    << kEstimate << "  csv: {plugin: csv, input: transform, path: " << e_si << "}\n";
  std::ofstream(g2) << "robot: " << sf::test::kRobot << "\nnodes:\n  acquire: {plugin: replay, path: " << logger
                    << "}\n  filter:\n    plugin: condition\n    input: acquire\n"
                    << map << kEstimate << "  csv: {plugin: csv, input: transform, path: " << e_map
                    << ", extra: [shoulder]}\n";
  ASSERT_EQ(run_cli({"run", g1, "--quiet"}, log), 0) << sf::test::read_file(log);
  ASSERT_EQ(run_cli({"run", g2, "--quiet"}, log), 0) << sf::test::read_file(log);
  const Table a = read_table(e_si), b = read_table(e_map);
  ASSERT_EQ(a.rows.size(), 300u);
  ASSERT_EQ(b.rows.size(), 300u);
  double worst = 0, scale = 0;
  for (size_t r = 0; r < a.rows.size(); ++r) {
    for (const char* c : {"x", "y", "z", "dx", "dy", "dz", "l2_v", "l3_v"}) {
      worst = std::max(worst, std::abs(a.rows[r][a.col(c)] - b.rows[r][b.col(c)]));
      scale = std::max(scale, std::abs(a.rows[r][a.col(c)]));
    }
    EXPECT_NEAR(b.rows[r][b.col("t")], t.rows[r][t.col("t")], 1e-12);
    EXPECT_NEAR(b.rows[r][b.col("shoulder")], t.rows[r][t.col("shoulder")], 1e-12);
  }
  EXPECT_GT(scale, 1e-3);
  EXPECT_LT(worst, 1e-12 * scale) << "units and names through the map must change nothing but rounding";
}

TEST_F(ConditionStage, ChannelMapMistakesNameTheirLineAndKey) {
  auto graph = [&](const std::string& entry) {
    const std::string g = (dir_ / "g.yaml").string();
    std::ofstream(g) << "robot: " << sf::test::kRobot
                     << "\nnodes:\n  acquire: {plugin: sim}\n  filter:\n    plugin: condition\n    input: acquire\n"
                        "    channel_map:\n      AI0: {role: l2_s1_g1, unit: ue}\n"
                     << entry << "\n  out: {plugin: null, input: filter}\n";
    return g;
  };
  const std::string log = (dir_ / "run.log").string();
  struct Case {
    std::string entry, expect;
  } cases[] = {
      {"      AI1: {role: l2_s1_g2, unit: deg}",
       ":9:35: nodes.filter.channel_map.AI1.unit: plugin 'condition': 'deg' is an angle unit, but 'l2_s1_g2' is a "
       "strain"},
      {"      AI1: {role: l2_s1_g9}",
       ":9:19: nodes.filter.channel_map.AI1.role: plugin 'condition': 'l2_s1_g9' is not a channel of the robot"},
      {"      AI1: {role: l2_s1_g1}",
       ":9:12: nodes.filter.channel_map.AI1: plugin 'condition': 'AI1' and 'AI0' both have role 'l2_s1_g1'"},
      {"      AI1: {role: l2_s1_g2, unit: furlong}",
       ":9:35: nodes.filter.channel_map.AI1.unit: plugin 'condition': unknown unit 'furlong'"},
      {"      AI1: {role: l2_s1_g2, gain: 2}",
       ":9:35: nodes.filter.channel_map.AI1.gain: plugin 'condition': unknown field 'gain'"},
      {"      AI1: [l2_s1_g2]", ":9:12: nodes.filter.channel_map.AI1: expected a single value"},
  };
  for (const auto& c : cases) {
    const std::string g = graph(c.entry);
    EXPECT_EQ(run_cli({"validate", g}, log), 2) << c.entry;
    const std::string out = sf::test::read_file(log);
    EXPECT_NE(out.find(g + c.expect), std::string::npos) << c.entry << "\n" << out;
  }
}

// 1 kHz board, 40 Hz low-pass, 1 in 10 kept: 100 scans/s on sequence
// numbers 0, 10, 20, ...; the raw recorder beside it keeps every scan.
TEST_F(ConditionStage, DecimatesAfterTheAntiAliasFilter) {
  const std::string dec = (dir_ / "dec.csv").string(), raw = (dir_ / "raw.csv").string();
  const std::string g = (dir_ / "g.yaml").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot
                   << "\nblock_size: 64\nnodes:\n  acquire: {plugin: sim, rate_hz: max, motion: sine, frequency: 2}\n"
                      "  raw: {plugin: csv, input: acquire, format: scan, path: "
                   << raw
                   << "}\n"
                      "  filter: {plugin: condition, input: acquire, source: bridge, sample_rate_hz: 1000,"
                      " lowpass_hz: 40, decimate: 10}\n"
                   << kEstimate << "  csv: {plugin: csv, input: transform, path: " << dec << "}\n";
  const std::string log = (dir_ / "run.log").string();
  ASSERT_EQ(run_cli({"run", g, "--scans", "5000", "--quiet", "--stats-json", (dir_ / "s.json").string()}, log), 0)
      << sf::test::read_file(log);
  const Table d = read_table(dec), r = read_table(raw);
  EXPECT_EQ(r.rows.size(), 5000u);
  ASSERT_EQ(d.rows.size(), 500u);
  for (size_t k = 0; k < d.rows.size(); ++k) ASSERT_EQ(d.rows[k][0], 10.0 * static_cast<double>(k));
  const std::string stats = sf::test::read_file(dir_ / "s.json");
  EXPECT_EQ(stats.find("\"drop_seen\": 1"), std::string::npos) << stats;
  // Without a low-pass below the new Nyquist frequency it is refused.
  std::ofstream(g)
      << "robot: " << sf::test::kRobot
      << "\nnodes:\n  acquire: {plugin: sim}\n"
         "  filter: {plugin: condition, input: acquire, sample_rate_hz: 1000, lowpass_hz: 100, decimate: 10}\n"
         "  out: {plugin: null, input: filter}\n";
  EXPECT_EQ(run_cli({"validate", g}, log), 2);
  EXPECT_NE(sf::test::read_file(log).find("decimate: plugin 'condition': keeping 1 in 10 of 1000 Hz leaves 100 Hz; "
                                          "set lowpass_hz below its Nyquist frequency, 50 Hz"),
            std::string::npos)
      << sf::test::read_file(log);
}

}  // namespace
