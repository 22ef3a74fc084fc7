// Conditioning: bridge formulas against hand-computed values, the
// Butterworth filter's -3 dB at cutoff and the notch's attenuation measured
// by filtering sines, and the stage end to end: the sim's bridge output,
// a logger's names and units through the channel map, decimation, flags.
#include <gtest/gtest.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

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
                       "  raw: {plugin: csv, input: acquire, format: scan, path: " << si << "}\n";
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
  map += "      ENC_SH: {role: shoulder, unit: deg}\n      ENC_EL: {role: elbow, unit: deg}\n"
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
                    << "}\n  filter:\n    plugin: condition\n    input: acquire\n" << map << kEstimate
                    << "  csv: {plugin: csv, input: transform, path: " << e_map << ", extra: [t, shoulder]}\n";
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
      {"      AI1: {role: l2_s1_g2, unit: deg}", ":9:35: nodes.filter.channel_map.AI1.unit: plugin 'condition': 'deg' is an angle unit, but 'l2_s1_g2' is a strain"},
      {"      AI1: {role: l2_s1_g9}", ":9:19: nodes.filter.channel_map.AI1.role: plugin 'condition': 'l2_s1_g9' is not a channel of the robot"},
      {"      AI1: {role: l2_s1_g1}", ":9:12: nodes.filter.channel_map.AI1: plugin 'condition': 'AI1' and 'AI0' both have role 'l2_s1_g1'"},
      {"      AI1: {role: l2_s1_g2, unit: furlong}", ":9:35: nodes.filter.channel_map.AI1.unit: plugin 'condition': unknown unit 'furlong'"},
      {"      AI1: {role: l2_s1_g2, gain: 2}", ":9:35: nodes.filter.channel_map.AI1.gain: plugin 'condition': unknown field 'gain'"},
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
                      "  raw: {plugin: csv, input: acquire, format: scan, path: " << raw << "}\n"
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
  std::ofstream(g) << "robot: " << sf::test::kRobot
                   << "\nnodes:\n  acquire: {plugin: sim}\n"
                      "  filter: {plugin: condition, input: acquire, sample_rate_hz: 1000, lowpass_hz: 100, decimate: 10}\n"
                      "  out: {plugin: null, input: filter}\n";
  EXPECT_EQ(run_cli({"validate", g}, log), 2);
  EXPECT_NE(sf::test::read_file(log).find("decimate: plugin 'condition': keeping 1 in 10 of 1000 Hz leaves 100 Hz; "
                                          "set lowpass_hz below its Nyquist frequency, 50 Hz"),
            std::string::npos)
      << sf::test::read_file(log);
}

// NaN, a board at its limit, an open gage: each flags its scan, and the
// flag reaches the estimate's sink.
TEST_F(ConditionStage, QualityFlagsTravelToTheSink) {
  const std::string in = (dir_ / "in.csv").string(), est = (dir_ / "est.csv").string();
  sf_robot robot{};
  robot.link2.n_sets = robot.link3.n_sets = 3;
  const auto names = sf::channels::robot_scan(robot);
  {
    std::ofstream f(in);
    for (size_t c = 0; c < names.size(); ++c) f << (c ? "," : "") << names[c];
    f << "\n";
    // Rows: 0 clean, 1 NaN on l2_s2_g3, 2 l3_s1_g1 at the board's limit
    // (10 V/V... here 0.5), 3 l2_rp_e45 open (0.2 = 20% strain), 4 clean.
    for (int row = 0; row < 5; ++row) {
      for (size_t c = 0; c < names.size(); ++c) {
        std::string v = c == 0 ? std::to_string(row * 0.001) : "1e-5";
        if (row == 1 && names[c] == "l2_s2_g3") v = "nan";
        if (row == 2 && names[c] == "l3_s1_g1") v = "-0.5";
        if (row == 3 && names[c] == "l2_rp_e45") v = "0.2";
        f << (c ? "," : "") << v;
      }
      f << "\n";
    }
  }
  const std::string g = (dir_ / "g.yaml").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n  acquire: {plugin: replay, path: " << in
                   << "}\n  filter: {plugin: condition, input: acquire, source: strain, saturation: 0.5, range: 0.05}\n"
                   << kEstimate << "  csv: {plugin: csv, input: transform, path: " << est << "}\n";
  const std::string log = (dir_ / "run.log").string();
  ASSERT_EQ(run_cli({"run", g, "--quiet"}, log), 0) << sf::test::read_file(log);
  const Table t = read_table(est);
  ASSERT_EQ(t.rows.size(), 5u);
  const size_t f = t.col("flags");
  EXPECT_EQ(t.rows[0][f], 0);
  EXPECT_EQ(static_cast<unsigned>(t.rows[1][f]), SF_FLAG_NAN);
  EXPECT_EQ(static_cast<unsigned>(t.rows[2][f]), SF_FLAG_SATURATED | SF_FLAG_RANGE);  // -0.5 is also beyond range
  EXPECT_EQ(static_cast<unsigned>(t.rows[3][f]), SF_FLAG_RANGE);
  EXPECT_EQ(t.rows[4][f], 0);
}

}  // namespace
