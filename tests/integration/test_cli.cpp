// SPDX-License-Identifier: Apache-2.0
// The command line as a user runs it: every shipped graph validates, a
// SIGINT loses nothing, replay_csv turns a Scan CSV into an Estimate CSV.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kCli = STRAINFLOW_CLI;
const fs::path kConfigs = fs::path(STRAINFLOW_SOURCE_DIR) / "pipeline_configs";

// Runs the CLI with args; returns the exit code (128+N for a signal), with
// stdout+stderr in `out`. If signal_after_ms > 0, sends SIGINT then.
int run_cli(const std::vector<std::string>& args, std::string& out, int signal_after_ms = 0, int sig = SIGINT) {
  const fs::path log = fs::temp_directory_path() / ("sf_cli_" + std::to_string(::getpid()) + ".log");
  const pid_t pid = sf::test::spawn(kCli, args, log.string());
  if (signal_after_ms > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(signal_after_ms));
    kill(pid, sig);
  }
  const int rc = sf::test::wait_exit(pid);
  out = sf::test::read_file(log);
  fs::remove(log);
  return rc;
}

using Csv = sf::test::Table;
const auto& read_csv = sf::test::read_table;

using CliTest = sf::test::TempDirTest;

TEST_F(CliTest, EveryShippedGraphValidates) {
  int graphs = 0;
  for (const auto& e : fs::directory_iterator(kConfigs)) {
    if (e.path().extension() != ".yaml") continue;
    std::string out;
    EXPECT_EQ(run_cli({"validate", e.path().string()}, out), 0) << e.path() << "\n" << out;
    ++graphs;
  }
  EXPECT_GE(graphs, 3);
}

// The paper's arm described by its URDF and sidecar runs the demo to the
// same Estimate CSV, byte for byte, as its own YAML form; on an arm without
// a shoulder and an elbow the `sim` (sim_arm under the paper's graphs'
// parameters) is refused before the run, naming why; `validate` describes
// a robot file.
TEST_F(CliTest, PaperArmFromItsUrdfRunsToTheSameEstimates) {
  std::string out;
  std::vector<std::string> csv;
  for (const char* robot : {"unlv_three_link.yaml", "unlv_three_link_urdf.yaml"}) {
    csv.push_back((dir_ / (std::string(robot) + ".csv")).string());
    ASSERT_EQ(run_cli({"run", (kConfigs / "demo.yaml").string(), "--set", std::string("robot=robots/") + robot, "--set",
                       "nodes.acquire.rate_hz=max", "--set", "nodes.csv.path=" + csv.back(), "--scans", "3000"},
                      out),
              0)
        << out;
  }
  const std::string a = sf::test::read_file(csv[0]);
  EXPECT_GT(a.size(), 3000u * 100);
  EXPECT_TRUE(a == sf::test::read_file(csv[1]));
  EXPECT_EQ(run_cli({"run", (kConfigs / "demo.yaml").string(), "--set", "robot=robots/excavator_boom.yaml"}, out), 2);
  EXPECT_NE(out.find("nodes.acquire.motion: "), std::string::npos) << out;
  EXPECT_NE(out.find("sim swings the joints whose channels are shoulder and elbow, and this robot has no shoulder: "
                     "use sim_arm"),
            std::string::npos)
      << out;
  EXPECT_EQ(run_cli({"validate", (kConfigs / "robots" / "excavator_boom.yaml").string()}, out), 0) << out;
  EXPECT_NE(out.find("left out (not on the chain to the EECP): mast"), std::string::npos) << out;
  EXPECT_NE(out.find("channels (47): t swing boom stick bucket act_boom act_stick boom_s1_g1"), std::string::npos)
      << out;
}

// Every subcommand takes --help: its usage on stdout, exit 0. The list of
// subcommands here is written out, not taken from the program.
TEST_F(CliTest, EverySubcommandHasHelp) {
  for (const char* cmd : {"run", "validate", "plugins", "echo", "monitor", "convert", "udp-send", "stress"}) {
    std::string out;
    const std::string so = (dir_ / "stdout.txt").string(), log = (dir_ / "log.txt").string();
    EXPECT_EQ(sf::test::wait_exit(sf::test::spawn(kCli, {cmd, "--help"}, log, so)), 0) << cmd;
    EXPECT_NE(sf::test::read_file(so).find(std::string("usage: strainflow ") + cmd), std::string::npos)
        << cmd << "\n"
        << sf::test::read_file(so);
  }
  std::string out;
  EXPECT_EQ(run_cli({"--help"}, out), 0);
  EXPECT_NE(out.find("strainflow COMMAND --help"), std::string::npos) << out;
}

TEST_F(CliTest, VersionNamesTheAbi) {
  std::string out;
  EXPECT_EQ(run_cli({"--version"}, out), 0);
  EXPECT_NE(out.find("(plugin ABI 2.3)"), std::string::npos) << out;
}

TEST_F(CliTest, UnknownCommandsAndFlagsSuggestTheNearest) {
  std::string out;
  EXPECT_EQ(run_cli({"valdate", "g.yaml"}, out), 2);
  EXPECT_NE(out.find("unknown command 'valdate' (did you mean 'validate'?)"), std::string::npos) << out;
  EXPECT_EQ(run_cli({"run", (kConfigs / "demo.yaml").string(), "--durtion", "1"}, out), 2);
  EXPECT_NE(out.find("unknown option '--durtion' (did you mean '--duration'?)"), std::string::npos) << out;
  EXPECT_EQ(run_cli({"echo", "state", "--domian", "3"}, out), 2);
  EXPECT_NE(out.find("unknown option '--domian' (did you mean '--domain'?)"), std::string::npos) << out;
  EXPECT_EQ(run_cli({"udp-send", "--pakets", "3"}, out), 2);
  EXPECT_NE(out.find("unknown option '--pakets' (did you mean '--packets'?)"), std::string::npos) << out;
}

// Numbers on the command line are finite and in range, or refused (exit 2)
// before anything runs; an overlong DDS partition is refused, not a crash.
TEST_F(CliTest, MeaninglessNumbersAreRefused) {
  const std::string demo = (kConfigs / "demo.yaml").string();
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  } cases[] = {
      {{"run", demo, "--duration", "nan"}, "--duration: expected a finite number, found 'nan'"},
      {{"run", demo, "--duration", "inf"}, "--duration: expected a finite number, found 'inf'"},
      {{"run", demo, "--duration", "-1"}, "--duration: expected seconds > 0"},
      {{"run", demo, "--scans", "-5"}, "--scans: expected a whole number >= 0, found '-5'"},
      {{"run", demo, "--scans", "1e3"}, "--scans: expected a whole number >= 0, found '1e3'"},
      {{"echo", "state", "--domain", "999"}, "--domain: expected a DDS domain id in [0, 230], found '999'"},
      {{"run", demo, "--stats-dds", "rig", "--stats-domain", "999"},
       "--stats-domain: expected a DDS domain id in [0, 230], found '999'"},
      {{"run", demo, "--stats-dds", "rig", "--stats-partition", std::string(300, 'p'), "--duration", "1"},
       "--stats-dds: a partition name of 300 characters"},
      {{"echo", "state", "--timeout", "nan"}, "--timeout: expected a finite number"},
      {{"echo", "state", "--warmup", "-2"}, "--warmup: expected seconds >= 0, found '-2'"},
      {{"echo", "state", "--partition", std::string(66000, 'p')}, "--partition: a partition name of 66000 characters"},
      {{"udp-send", "--port", "70000"}, "--port: expected a whole number in [1, 65535], found '70000'"},
      {{"udp-send", "--loss", "2"}, "--loss: expected a number in [0, 1], found '2'"},
      {{"run", demo, "--view", "70000"}, "--view: port 70000 is above 65535"},
      {{"run", demo, "--view", "-1"}, "--view: expected a whole number >= 0, found '-1'"},
      {{"run", demo, "--view", ":80"}, "--view: expected [ADDR:]PORT, found ':80'"},
      {{"run", demo, "--view", "lab-pc:8765"},
       "nodes.view.bind: plugin 'view': 'lab-pc' is not an IPv4 or IPv6 address"},
      {{"stress", demo, "--p99-us", "-3"}, "--p99-us: expected a number > 0, found '-3'"},
      {{"stress", demo, "--step-s", "nan"}, "--step-s: expected a finite number"},
      {{"stress", demo, "--step-s", "7200"}, "--step-s: expected a number > 0 and at most 3600"},
      {{"stress", (kConfigs / "replay_csv.yaml").string()}, "has none: stress a graph whose driver is paced"},
      {{"run", demo, "--set", "threads=0"}, "threads: expected auto, per-node or a number of worker threads"},
      {{"run", demo, "--set", "nodes.acquire.cpu=[4096]"},
       "nodes.acquire.cpu: CPU 4096 is not one this process may run on"},
  };
  for (const auto& c : cases) {
    std::string out;
    EXPECT_EQ(run_cli(c.args, out), 2) << c.args[0] << " " << c.args.back() << "\n" << out;
    EXPECT_NE(out.find(c.expect), std::string::npos) << out;
  }
}

TEST_F(CliTest, StressFindsAKneeAndReportsItsTable) {
  // demo.yaml ramped from 1 kHz; --max-rate keeps the run short (and a
  // loose --p99-us keeps a loaded test machine from ending it early). Every
  // step a row; rates doubling, each within 5% of what was asked.
  std::string out;
  ASSERT_EQ(run_cli({"stress", (kConfigs / "demo.yaml").string(), "--step-s", "0.5", "--max-rate", "8000", "--json",
                     "--p99-us", "100000", "--set", "nodes.csv.path=" + (dir_ / "stress.csv").string()},
                    out),
            0)
      << out;
  std::vector<double> targets, rates;
  for (size_t at = out.find("\"target_scans_per_s\": "); at != std::string::npos;
       at = out.find("\"target_scans_per_s\": ", at + 1)) {
    targets.push_back(std::stod(out.substr(at + 22)));
    const size_t r = out.find("\"scans_per_s\": ", at + 22);
    rates.push_back(std::stod(out.substr(r + 15)));
  }
  ASSERT_EQ(targets, (std::vector<double>{1000, 2000, 4000, 8000})) << out;
  for (size_t k = 0; k < rates.size(); ++k) EXPECT_NEAR(rates[k], targets[k], 0.05 * targets[k]) << out;
  EXPECT_NE(out.find("\"verdict\": \"sustained 8000 scans/s, the highest rate tried"), std::string::npos) << out;
  // A table on stdout without --json.
  ASSERT_EQ(run_cli({"stress", (kConfigs / "demo.yaml").string(), "--step-s", "0.3", "--max-rate", "2000", "--p99-us",
                     "100000", "--set", "nodes.csv.path=" + (dir_ / "stress2.csv").string()},
                    out),
            0)
      << out;
  EXPECT_NE(out.find("rate_hz=2000"), std::string::npos) << out;
  EXPECT_NE(out.find("p99 us"), std::string::npos) << out;
}

TEST_F(CliTest, ValidateReportsErrorsWithExitCode2) {
  std::string out;
  EXPECT_EQ(run_cli({"validate", (kConfigs / "demo.yaml").string(), "--set", "nodes.acquire.rate_hz=fast"}, out), 2);
  EXPECT_NE(out.find("--set nodes.acquire.rate_hz: nodes.acquire.rate_hz: expected a number"), std::string::npos)
      << out;
  // The kernels' switch (strainflow/simd.hpp): a value it does not know is
  // refused before a node is made, never taken as the default.
  setenv("STRAINFLOW_SIMD", "avx9", 1);
  const int bad = run_cli({"validate", (kConfigs / "demo.yaml").string()}, out);
  unsetenv("STRAINFLOW_SIMD");
  EXPECT_EQ(bad, 2);
  EXPECT_NE(out.find("STRAINFLOW_SIMD (environment): expected 'baseline', 'avx2' or 'native', found 'avx9'"),
            std::string::npos)
      << out;
  for (const char* ok : {"baseline", "avx2", "native"}) {
    setenv("STRAINFLOW_SIMD", ok, 1);
    const int rc = run_cli({"validate", (kConfigs / "demo.yaml").string()}, out);
    unsetenv("STRAINFLOW_SIMD");
    EXPECT_EQ(rc, 0) << ok << ": " << out;
  }
}

TEST_F(CliTest, PluginsListsAndDescribes) {
  std::string out;
  ASSERT_EQ(run_cli({"plugins"}, out), 0) << out;
  for (const char* p : {"sim", "replay", "condition", "lagrange", "chain", "global", "csv", "null"})
    EXPECT_NE(out.find(std::string("\n") + p + " "), std::string::npos) << p << "\n" << out;
  ASSERT_EQ(run_cli({"plugins", "chain"}, out), 0);
  EXPECT_NE(out.find("variant"), std::string::npos);
  EXPECT_NE(out.find("superposition|exact"), std::string::npos);
  EXPECT_EQ(run_cli({"plugins", "chian"}, out), 2);
  EXPECT_NE(out.find("did you mean 'chain'"), std::string::npos) << out;
}

TEST_F(CliTest, SigintDrainsEveryAcquiredScan) {
  const fs::path csv = dir_ / "est.csv", stats = dir_ / "stats.json";
  std::string out;
  const int rc = run_cli({"run", (kConfigs / "demo.yaml").string(), "--set", "nodes.csv.path=" + csv.string(), "--set",
                          "nodes.acquire.rate_hz=5000", "--stats-json", stats.string()},
                         out, 1500);
  EXPECT_EQ(rc, 128 + SIGINT) << out;
  const Csv c = read_csv(csv);
  ASSERT_GT(c.rows.size(), 1000u) << out;
  // Gap-free from 0, and as many rows as the driver produced.
  const size_t seq = c.col("seq");
  for (size_t i = 0; i < c.rows.size(); ++i) ASSERT_EQ(c.rows[i][seq], static_cast<double>(i));
  const std::string j = sf::test::read_file(stats);
  EXPECT_NE(j.find("\"outcome\": \"stopped by SIGINT\""), std::string::npos) << j;
  const std::string key =
      "\"name\": \"acquire\", \"plugin\": \"sim\", \"kind\": \"driver\", \"scans_in\": 0, \"scans_out\": ";
  const size_t at = j.find(key);
  ASSERT_NE(at, std::string::npos) << j;
  EXPECT_EQ(std::stoull(j.substr(at + key.size())), c.rows.size());
}

TEST_F(CliTest, RunWithScansLimitCompletes) {
  const fs::path csv = dir_ / "est.csv";
  std::string out;
  EXPECT_EQ(run_cli({"run", (kConfigs / "demo.yaml").string(), "--set", "nodes.csv.path=" + csv.string(), "--set",
                     "nodes.acquire.rate_hz=max", "--scans", "12345"},
                    out),
            0)
      << out;
  EXPECT_EQ(read_csv(csv).rows.size(), 12345u);
}

TEST_F(CliTest, FailingNodeExitsNonZeroNamingIt) {
  const fs::path g = dir_ / "g.yaml";
  std::ofstream(g) << "robot: " << (kConfigs / "robots/unlv_three_link.yaml").string()
                   << "\nplugin_path: " STRAINFLOW_TEST_PLUGIN_DIR
                      "\nnodes:\n  src: {plugin: tcounter, count: 100000}\n"
                      "  bad: {plugin: tgood, input: src, fail_after: 2}\n  out: {plugin: null, input: bad}\n";
  std::string out;
  EXPECT_EQ(run_cli({"run", g.string(), "--quiet"}, out), 1);
  EXPECT_NE(out.find("node 'bad' (plugin tgood): failing on purpose"), std::string::npos) << out;
}

// Scan CSV -> replay_csv.yaml -> Estimate CSV, against the simulator's own
// closed-form tip deflections.
TEST_F(CliTest, ReplayCsvProducesTheEstimateCsv) {
  const fs::path scans = dir_ / "scans.csv", est = dir_ / "est.csv", rec = dir_ / "rec.yaml";
  std::ofstream(rec)
      << "robot: " << (kConfigs / "robots/unlv_three_link.yaml").string()
      << "\nnodes:\n  acquire: {plugin: sim, rate_hz: max, output: strain, motion: sine, payload: 3, shoulder: 0.4,"
         " elbow: -0.8, yaw: 0.7}\n  raw: {plugin: csv, input: acquire, format: scan, path: "
      << scans.string() << "}\n";
  std::string out;
  ASSERT_EQ(run_cli({"run", rec.string(), "--scans", "2000", "--quiet"}, out), 0) << out;
  for (const char* variant : {"superposition", "exact"}) {
    ASSERT_EQ(run_cli({"run", (kConfigs / "replay_csv.yaml").string(), "--set", "nodes.acquire.path=" + scans.string(),
                       "--set", "nodes.csv.path=" + est.string(), "--set", std::string("nodes.rbme.variant=") + variant,
                       "--set", "nodes.csv.extra=[true_l2_v,true_l3_v,true_l2_u]", "--quiet"},
                      out),
              0)
        << out;
    const Csv c = read_csv(est);
    const std::vector<std::string> want = {"seq",   "t",    "x",    "y",    "z",     "dx",    "dy",    "dz",
                                           "rx",    "ry",   "rz",   "l2_u", "l2_v",  "l2_w",  "l2_tx", "l2_ty",
                                           "l2_tz", "l3_u", "l3_v", "l3_w", "l3_tx", "l3_ty", "l3_tz", "flags"};
    ASSERT_GE(c.head.size(), want.size());
    EXPECT_EQ(std::vector<std::string>(c.head.begin(), c.head.begin() + want.size()), want);
    ASSERT_EQ(c.rows.size(), 2000u);
    double worst = 0;
    for (const auto& r : c.rows) {
      worst = std::max(worst, std::abs(r[c.col("l2_v")] - r[c.col("true_l2_v")]) / std::abs(r[c.col("true_l2_v")]));
      worst = std::max(worst, std::abs(r[c.col("l3_v")] - r[c.col("true_l3_v")]) / std::abs(r[c.col("true_l3_v")]));
      worst = std::max(worst, std::abs(r[c.col("l2_u")] - r[c.col("true_l2_u")]) / std::abs(r[c.col("true_l2_u")]));
      ASSERT_EQ(r[c.col("flags")], 0);
    }
    EXPECT_LT(worst, 1e-9) << variant;
    // The EECP is where the chain puts it: with yaw 0.7 the position has a
    // Z component, -sin(yaw) times the in-plane reach.
    const auto& r0 = c.rows[0];
    const double reach_x = std::hypot(r0[c.col("x")], r0[c.col("z")]);
    EXPECT_NEAR(std::atan2(-r0[c.col("z")], r0[c.col("x")]), 0.7, 1e-12);
    EXPECT_GT(reach_x, 1.0);
  }
}

// pipeline_configs/sim_accuracy.yaml: the estimated EECP deflection against
// the sim's own truth, static poses and payloads, noise off: within 1% of
// the deflection (in fact to rounding). With noise on and the low-pass on,
// the error is measured and printed.
TEST_F(CliTest, SimAccuracyStaticPosesWithinOnePercent) {
  const fs::path est = dir_ / "acc.csv";
  struct Pose {
    const char *shoulder, *elbow, *yaw, *payload, *offset;  // offset: the payload's, out of the arm plane
  };
  for (const Pose& p :
       {Pose{"0", "0", "0", "0", "0"}, Pose{"0.3", "-0.6", "0.4", "10", "0"}, Pose{"-0.2", "1.4", "2.0", "25", "0"},
        Pose{"0.9", "-1.8", "-1.0", "5", "0"}, Pose{"0.3", "-0.6", "0.4", "10", "0.15"}}) {
    std::string out;
    ASSERT_EQ(
        run_cli({"run", (kConfigs / "sim_accuracy.yaml").string(), "--scans", "50", "--quiet", "--set",
                 "nodes.csv.path=" + est.string(), "--set", std::string("nodes.acquire.shoulder=") + p.shoulder,
                 "--set", std::string("nodes.acquire.elbow=") + p.elbow, "--set",
                 std::string("nodes.acquire.yaw=") + p.yaw, "--set", std::string("nodes.acquire.payload=") + p.payload,
                 "--set", std::string("nodes.acquire.payload_offset=") + p.offset},
                out),
        0)
        << out;
    const Csv c = read_csv(est);
    ASSERT_EQ(c.rows.size(), 50u);
    for (const auto& r : c.rows) {
      const double tx = r[c.col("true_dx")], ty = r[c.col("true_dy")], tz = r[c.col("true_dz")];
      const double ex = r[c.col("dx")] - tx, ey = r[c.col("dy")] - ty, ez = r[c.col("dz")] - tz;
      const double err = std::sqrt(ex * ex + ey * ey + ez * ez), mag = std::sqrt(tx * tx + ty * ty + tz * tz);
      ASSERT_GT(mag, 1e-4);
      EXPECT_LT(err, 0.01 * mag) << p.shoulder << " " << p.elbow << " " << p.yaw << " " << p.payload << " " << p.offset;
    }
  }
  // Noise on (2 microstrain rms per gage) and a 10 Hz low-pass at 1 kHz.
  std::string out;
  ASSERT_EQ(run_cli({"run", (kConfigs / "sim_accuracy.yaml").string(), "--scans", "3000", "--quiet", "--set",
                     "nodes.csv.path=" + est.string(), "--set", "nodes.acquire.noise=2e-6", "--set",
                     "nodes.acquire.signal_rate_hz=1000", "--set", "nodes.filter.sample_rate_hz=1000", "--set",
                     "nodes.filter.lowpass_hz=10"},
                    out),
            0)
      << out;
  const Csv c = read_csv(est);
  double sum2 = 0, mag = 0;
  int n = 0;
  for (size_t i = 1000; i < c.rows.size(); ++i) {  // after the filter has settled
    const auto& r = c.rows[i];
    double e2 = 0, m2 = 0;
    for (const char* k : {"dx", "dy", "dz"}) {
      const double t = r[c.col(std::string("true_") + k)];
      e2 += std::pow(r[c.col(k)] - t, 2);
      m2 += t * t;
    }
    sum2 += e2;
    mag += std::sqrt(m2);
    ++n;
  }
  const double rms = std::sqrt(sum2 / n), deflection = mag / n;
  std::printf(
      "sim_accuracy with 2e-6 noise and a 10 Hz low-pass: EECP deflection error rms %.3g m = %.2f%% of %.3g m\n", rms,
      100 * rms / deflection, deflection);
  EXPECT_LT(rms, 0.05 * deflection);
}

// Every shape estimator as a plugin in a running graph, against the sim's
// closed-form truth (static gravity and payload: moment quadratic along
// each link). Five gage sets for poly; lagrange refuses them by name.
TEST_F(CliTest, ShapeEstimatorPluginsAgainstSimTruth) {
  std::string robot5 = sf::test::read_file(kConfigs / "robots/unlv_three_link.yaml");
  for (const std::string& from :
       {std::string("gage_sets: [0.10, 0.40, 0.70]"), std::string("gage_sets: [0.09, 0.36, 0.63]")}) {
    const size_t at = robot5.find(from);
    ASSERT_NE(at, std::string::npos);
    robot5.replace(at, from.size(), "gage_sets: [0.05, 0.2, 0.35, 0.5, 0.65]");
  }
  std::ofstream(dir_ / "robot5.yaml") << robot5;
  const fs::path est = dir_ / "est.csv";
  struct Run {
    std::string robot, shape;
    double tolerance;
  };
  const std::vector<Run> runs = {
      {(kConfigs / "robots/unlv_three_link.yaml").string(), "plugin: ko", 0.02},
      {(kConfigs / "robots/unlv_three_link.yaml").string(), "plugin: modal", 0.01},
      {(dir_ / "robot5.yaml").string(), "plugin: poly, degree: 2", 1e-9},
      {(dir_ / "robot5.yaml").string(), "plugin: ko", 0.02},
  };
  for (const auto& r : runs) {
    const fs::path g = dir_ / "g.yaml";
    std::ofstream(g)
        << "robot: " << r.robot
        << "\nnodes:\n  acquire: {plugin: sim, rate_hz: max, output: strain, motion: sine, payload: 4, shoulder: 0.2}\n"
           "  shape: {"
        << r.shape << ", input: acquire}\n"
        << "  rbme: {plugin: chain, input: shape}\n  transform: {plugin: global, input: rbme}\n"
           "  csv: {plugin: csv, input: transform, path: "
        << est.string() << ", extra: [true_l2_v, true_l3_v]}\n";
    std::string out;
    ASSERT_EQ(run_cli({"run", g.string(), "--scans", "500", "--quiet"}, out), 0) << r.shape << "\n" << out;
    const Csv c = read_csv(est);
    ASSERT_EQ(c.rows.size(), 500u);
    double worst = 0;
    for (const auto& row : c.rows)
      for (const char* l : {"l2_v", "l3_v"}) {
        const double truth = row[c.col(std::string("true_") + l)];
        worst = std::max(worst, std::abs(row[c.col(l)] - truth) / std::abs(truth));
      }
    EXPECT_LT(worst, r.tolerance) << r.shape << " on " << r.robot;
  }
  // The paper's fit takes exactly three sets, and says so at validation.
  const fs::path g = dir_ / "lag.yaml";
  std::ofstream(g) << "robot: " << (dir_ / "robot5.yaml").string()
                   << "\nnodes:\n  acquire: {plugin: sim}\n  shape: {plugin: lagrange, input: acquire}\n"
                      "  out: {plugin: null, input: shape}\n";
  std::string out;
  EXPECT_EQ(run_cli({"validate", g.string()}, out), 2);
  EXPECT_NE(out.find("nodes.shape: plugin 'lagrange'"), std::string::npos) << out;
  EXPECT_NE(out.find("flexible link 'l2': the quadratic Lagrange fit takes exactly 3 gage sets per link, found 5"),
            std::string::npos)
      << out;
}

}  // namespace
