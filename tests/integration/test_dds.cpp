// SPDX-License-Identifier: Apache-2.0
// Publishing over Cyclone DDS, on loopback (CYCLONEDDS_URI is set to
// pipeline_configs/cyclonedds-loopback.xml for this test): two pipeline
// processes and `strainflow echo`, as a lab would run them on two machines.
// Every run of this test has a DDS domain and a partition of its own, so
// two runs on one host (or a demo beside CI) never see each other.
#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kCli = STRAINFLOW_CLI;
const fs::path kConfigs = fs::path(STRAINFLOW_SOURCE_DIR) / "pipeline_configs";

class DdsTest : public sf::test::TempDirTest {
 protected:
  const std::string domain_ = std::to_string(1 + ::getpid() % 200);
  const std::string partition_ = "sftest-" + std::to_string(::getpid());
  std::string log(const std::string& name) { return (dir_ / (name + ".log")).string(); }
  // `args` with this run's domain and partition: for a graph, on each of
  // its DDS nodes; for echo and monitor, as options.
  std::vector<std::string> graph(std::vector<std::string> args, const std::vector<std::string>& dds_nodes) {
    for (const auto& n : dds_nodes)
      for (const std::string& k : {"domain=" + domain_, "partition=" + partition_}) {
        args.push_back("--set");
        args.push_back("nodes." + n + "." + k);
      }
    return args;
  }
  std::vector<std::string> tool(std::vector<std::string> args) {
    for (const std::string& a : {std::string("--domain"), domain_, std::string("--partition"), partition_})
      args.push_back(a);
    return args;
  }
  // The sequence numbers in an echo --csv file of the state topic.
  std::vector<long long> seqs(const std::string& csv) {
    std::vector<long long> out;
    std::stringstream ss(sf::test::read_file(csv));
    std::string line;
    std::getline(ss, line);  // header
    while (std::getline(ss, line)) {
      const size_t a = line.find(','), b = line.find(',', a + 1);
      out.push_back(std::stoll(line.substr(a + 1, b - a - 1)));
    }
    return out;
  }
};

TEST_F(DdsTest, ReliableProfileDeliversEverySequenceOnceInOrder) {
  const std::string csv = (dir_ / "echo.csv").string();
  const pid_t echo =
      sf::test::spawn(kCli, tool({"echo", "state", "--csv", "--count", "3000", "--timeout", "20"}), log("echo"), csv);
  // The estimator waits for echo; the board waits for the estimator.
  const pid_t est = sf::test::spawn(kCli,
                                    graph({"run", (kConfigs / "dds_estimate.yaml").string(), "--quiet", "--duration",
                                           "30", "--set", "nodes.publish.wait_readers=1"},
                                          {"acquire", "publish"}),
                                    log("estimate"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int acq = sf::test::wait_exit(
      sf::test::spawn(kCli,
                      graph({"run", (kConfigs / "dds_acquire.yaml").string(), "--quiet", "--scans", "3000", "--set",
                             "nodes.acquire.rate_hz=3000", "--set", "nodes.publish.wait_readers=1"},
                            {"publish"}),
                      log("acquire")));
  EXPECT_EQ(acq, 0) << sf::test::read_file(log("acquire"));
  EXPECT_EQ(sf::test::wait_exit(echo), 0) << sf::test::read_file(log("echo"));
  kill(est, SIGINT);
  EXPECT_EQ(sf::test::wait_exit(est), 128 + SIGINT) << sf::test::read_file(log("estimate"));
  const auto s = seqs(csv);
  ASSERT_EQ(s.size(), 3000u) << sf::test::read_file(log("echo")) << sf::test::read_file(log("estimate"));
  for (size_t i = 0; i < s.size(); ++i) ASSERT_EQ(s[i], static_cast<long long>(i));
  EXPECT_NE(sf::test::read_file(log("echo")).find("gaps 0 (0 scans missing), out of order or repeated 0"),
            std::string::npos)
      << sf::test::read_file(log("echo"));
}

// Raw scan blocks carry every scan bit for bit: a publisher's Scan CSV
// against its subscriber's, column by column. Batches of 37 scans from
// full blocks of 100 (the sim at its maximum rate): the sink turns columns
// into rows in tiles of 8 scans, so here full tiles and short tails.
TEST_F(DdsTest, RawBlocksCarryEveryScanBitForBit) {
  const std::string robot = (kConfigs / "robots/unlv_three_link.yaml").string();
  const std::string pub_csv = (dir_ / "pub.csv").string(), sub_csv = (dir_ / "sub.csv").string();
  const std::string at = ", domain: " + domain_ + ", partition: " + partition_;
  std::ofstream(dir_ / "sub.yaml") << "robot: " << robot << "\nblock_size: 100\nnodes:\n"
                                   << "  acquire: {plugin: dds_in, robot_id: 4, profile: reliable" << at
                                   << "}\n  out: {plugin: csv, input: acquire, format: scan, path: " << sub_csv
                                   << "}\n";
  std::ofstream(dir_ / "pub.yaml")
      << "robot: " << robot << "\nblock_size: 100\nnodes:\n"
      << "  acquire: {plugin: sim, rate_hz: max, motion: sine, payload: 5}\n"
      << "  publish: {plugin: dds, input: acquire, topic: raw, profile: reliable, robot_id: 4, scans_per_sample: 37, "
         "wait_readers: 1"
      << at << "}\n  out: {plugin: csv, input: acquire, format: scan, path: " << pub_csv << "}\n";
  const pid_t sub =
      sf::test::spawn(kCli, {"run", (dir_ / "sub.yaml").string(), "--quiet", "--scans", "1000"}, log("sub"));
  const int rc = sf::test::wait_exit(
      sf::test::spawn(kCli, {"run", (dir_ / "pub.yaml").string(), "--quiet", "--scans", "1000"}, log("pub")));
  ASSERT_EQ(rc, 0) << sf::test::read_file(log("pub"));
  ASSERT_EQ(sf::test::wait_exit(sub), 0) << sf::test::read_file(log("sub"));
  const sf::test::Table a = sf::test::read_table(pub_csv), b = sf::test::read_table(sub_csv);
  ASSERT_EQ(a.rows.size(), 1000u);
  ASSERT_EQ(b.rows.size(), 1000u);
  ASSERT_GT(b.head.size(), 40u) << "the paper's arm has 42 scan channels";
  size_t compared = 0;
  for (const std::string& c : b.head)
    for (size_t r = 0; r < 1000; ++r) {
      ASSERT_EQ(b.at(r, c), a.at(r, c)) << c << " at row " << r;
      ++compared;
    }
  EXPECT_EQ(compared, 1000 * b.head.size());
}

// Another arm's state and tips (docs/robots.md): the planar two-link arm
// has three joints (shoulder, elbow, the fixed tool mount) and two flexible
// links; the samples carry each, equal to the CSV of the same run, and the
// shoulder's origin where its URDF puts it (0, 0, 0.1), undeflected.
TEST_F(DdsTest, AnyArmsStateAndTipsCarryItsJointsAndLinks) {
  const std::string state = (dir_ / "state.csv").string(), tips = (dir_ / "tips.csv").string();
  const std::string est = (dir_ / "e.csv").string();
  const pid_t echo_state =
      sf::test::spawn(kCli, tool({"echo", "state", "--csv", "--count", "300", "--timeout", "20"}), log("es"), state);
  const pid_t echo_tips =
      sf::test::spawn(kCli, tool({"echo", "tips", "--csv", "--count", "300", "--timeout", "20"}), log("et"), tips);
  const std::string pub = "{plugin: dds, input: rbme, profile: reliable, wait_readers: 1, domain: " + domain_ +
                          ", partition: " + partition_ + ", topic: ";
  const int rc = sf::test::wait_exit(
      sf::test::spawn(kCli,
                      {"run", (kConfigs / "planar_two_link.yaml").string(), "--quiet", "--scans", "300", "--set",
                       "nodes.acquire.rate_hz=3000", "--set", "nodes.csv.path=" + est, "--set",
                       "nodes.state=" + pub + "state}", "--set", "nodes.tips=" + pub + "tips}"},
                      log("run")));
  ASSERT_EQ(rc, 0) << sf::test::read_file(log("run"));
  ASSERT_EQ(sf::test::wait_exit(echo_state), 0) << sf::test::read_file(log("es"));
  ASSERT_EQ(sf::test::wait_exit(echo_tips), 0) << sf::test::read_file(log("et"));
  const sf::test::Table e = sf::test::read_table(est), s = sf::test::read_table(state), t = sf::test::read_table(tips);
  ASSERT_EQ(s.rows.size(), 300u);
  ASSERT_EQ(t.rows.size(), 300u);
  EXPECT_EQ(s.head.back(), "j3_z");      // three joints
  EXPECT_EQ(t.head.back(), "link2_tz");  // two flexible links
  for (size_t r = 0; r < 300; ++r) {
    const size_t k = static_cast<size_t>(s.at(r, "seq"));  // the CSV holds every scan, in order
    ASSERT_LT(k, e.rows.size());
    for (const char* c : {"x", "y", "z", "dz", "rx"}) EXPECT_EQ(s.at(r, c), e.at(k, c)) << c << " at seq " << k;
    EXPECT_EQ(s.at(r, "j1_x"), 0.0);
    EXPECT_EQ(s.at(r, "j1_y"), 0.0);
    EXPECT_EQ(s.at(r, "j1_z"), 0.1);
    const size_t kt = static_cast<size_t>(t.at(r, "seq"));
    EXPECT_EQ(t.at(r, "link1_w"), e.at(kt, "upper_w"));
    EXPECT_EQ(t.at(r, "link2_ty"), e.at(kt, "fore_ty"));
  }
}

TEST_F(DdsTest, AcquisitionSurvivesEstimatorRestartAndTheGapIsReported) {
  const std::string csv = (dir_ / "echo.csv").string();
  const pid_t echo = sf::test::spawn(kCli, tool({"echo", "state", "--csv", "--timeout", "4"}), log("echo"), csv);
  const std::vector<std::string> est_args =
      graph({"run", (kConfigs / "dds_estimate.yaml").string(), "--quiet", "--duration", "30"}, {"acquire", "publish"});
  pid_t est = sf::test::spawn(kCli, est_args, log("estimate1"));
  const pid_t acq =
      sf::test::spawn(kCli,
                      graph({"run", (kConfigs / "dds_acquire.yaml").string(), "--quiet", "--duration", "6", "--set",
                             "nodes.publish.wait_readers=1", "--set", "nodes.publish.max_block_ms=50"},
                            {"publish"}),
                      log("acquire"));
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  kill(est, SIGKILL);  // the estimation machine loses power
  sf::test::wait_exit(est);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  est = sf::test::spawn(kCli, est_args, log("estimate2"));
  EXPECT_EQ(sf::test::wait_exit(acq), 0) << sf::test::read_file(log("acquire"));  // ran its 6 s to the end
  EXPECT_EQ(sf::test::wait_exit(echo), 0);
  kill(est, SIGINT);
  sf::test::wait_exit(est);
  const auto s = seqs(csv);
  ASSERT_GT(s.size(), 1000u) << sf::test::read_file(log("echo"));
  long long missing = 0;
  for (size_t i = 1; i < s.size(); ++i)
    if (s[i] > s[i - 1] + 1) missing += s[i] - s[i - 1] - 1;
  EXPECT_GT(missing, 300) << "about a second of scans lost while the estimator was down";
  EXPECT_GT(s.back(), 4000) << "scans after the restart arrived";
  // echo reports the same: the outage (and, while the dead reader's lease
  // runs out, writes that timed out) as gaps, with the scans they lost.
  const std::string e = sf::test::read_file(log("echo"));
  const size_t at = e.find("gaps ");
  ASSERT_NE(at, std::string::npos) << e;
  int gaps = 0;
  long long reported = 0;
  ASSERT_EQ(std::sscanf(e.c_str() + at, "gaps %d (%lld scans missing)", &gaps, &reported), 2) << e;
  EXPECT_GE(gaps, 1) << e;
  EXPECT_EQ(reported, missing) << e;
}

TEST_F(DdsTest, IncompatibleQosIsReportedByName) {
  // A best-effort (sensor) writer and a reader that asks for reliable.
  const std::string g = (dir_ / "g.yaml").string();
  std::ofstream(g) << "robot: " << (kConfigs / "robots/unlv_three_link.yaml").string()
                   << "\nnodes:\n  acquire: {plugin: sim, rate_hz: 200}\n"
                      "  shape: {plugin: lagrange, input: acquire}\n  rbme: {plugin: chain, input: shape}\n"
                      "  transform: {plugin: global, input: rbme}\n"
                      "  publish: {plugin: dds, input: transform, topic: state, profile: sensor, robot_id: 9}\n";
  const pid_t echo =
      sf::test::spawn(kCli, tool({"echo", "state", "--profile", "reliable", "--timeout", "3", "--quiet"}), log("echo"));
  const int rc = sf::test::wait_exit(
      sf::test::spawn(kCli, graph({"run", g, "--quiet", "--duration", "2"}, {"publish"}), log("run")));
  EXPECT_EQ(rc, 0) << sf::test::read_file(log("run"));
  sf::test::wait_exit(echo);
  EXPECT_NE(sf::test::read_file(log("echo"))
                .find("offers QoS incompatible with this reader (--profile reliable): RELIABILITY"),
            std::string::npos)
      << sf::test::read_file(log("echo"));
  EXPECT_NE(sf::test::read_file(log("run")).find("a reader requested QoS incompatible with this writer: RELIABILITY"),
            std::string::npos)
      << sf::test::read_file(log("run"));
}

TEST_F(DdsTest, MonitorShowsEveryPipelineOnTheDomain) {
  const pid_t mon = sf::test::spawn(kCli, tool({"monitor", "--timeout", "3"}), log("monitor"));
  const int rc = sf::test::wait_exit(sf::test::spawn(
      kCli,
      {"run", (kConfigs / "demo.yaml").string(), "--quiet", "--duration", "2", "--stats-dds", "rig-7", "--stats-domain",
       domain_, "--stats-partition", partition_, "--set", "nodes.csv.path=" + (dir_ / "est.csv").string()},
      log("run")));
  EXPECT_EQ(rc, 0) << sf::test::read_file(log("run"));
  sf::test::wait_exit(mon);
  const std::string m = sf::test::read_file(log("monitor"));
  for (const char* node : {"acquire", "filter", "shape", "rbme", "csv"})
    EXPECT_NE(m.find(std::string("rig-7            ") + node), std::string::npos) << node << "\n" << m;
}

// Two pipelines publishing the same robot id mix their samples on the
// topic: echo, reading both, says so.
TEST_F(DdsTest, ASecondPublisherOfTheSameRobotIdIsReported) {
  const std::string g = (dir_ / "g.yaml").string();
  std::ofstream(g) << "robot: " << (kConfigs / "robots/unlv_three_link.yaml").string()
                   << "\nnodes:\n  acquire: {plugin: sim, rate_hz: 200}\n"
                      "  publish: {plugin: dds, input: acquire, topic: raw, profile: reliable, robot_id: 4}\n";
  const pid_t echo = sf::test::spawn(kCli, tool({"echo", "raw", "--timeout", "3", "--quiet"}), log("echo"));
  const std::vector<std::string> run = graph({"run", g, "--quiet", "--duration", "2"}, {"publish"});
  const pid_t a = sf::test::spawn(kCli, run, log("run1"));
  const pid_t b = sf::test::spawn(kCli, run, log("run2"));
  EXPECT_EQ(sf::test::wait_exit(a), 0) << sf::test::read_file(log("run1"));
  EXPECT_EQ(sf::test::wait_exit(b), 0) << sf::test::read_file(log("run2"));
  sf::test::wait_exit(echo);
  EXPECT_NE(sf::test::read_file(log("echo")).find("robot 4 has samples on"), std::string::npos)
      << sf::test::read_file(log("echo"));
  EXPECT_NE(sf::test::read_file(log("echo")).find("from 2 publishers"), std::string::npos);
  // And each sink, from discovery, of the other.
  for (const char* r : {"run1", "run2"})
    EXPECT_NE(sf::test::read_file(log(r)).find("another writer (participant "), std::string::npos)
        << r << "\n"
        << sf::test::read_file(log(r));
  EXPECT_NE(
      sf::test::read_file(log("run1")).find("publishes robot 4 on strainflow_scan_blocks in partition " + partition_),
      std::string::npos)
      << sf::test::read_file(log("run1"));
}

}  // namespace
