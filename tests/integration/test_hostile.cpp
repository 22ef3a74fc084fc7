// SPDX-License-Identifier: Apache-2.0
// Outputs never overwrite inputs (by any name: a path, a hard link, a
// symlink, a dangling symlink), and configuration files that are hostile
// or wrong are refused naming the file and the key, never quoting a line
// of a file that is not what it was given as.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

class HostileTest : public sf::test::TempDirTest {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // A short recording at rec.sfrec.
  void record() {
    const std::string g = path("rec.yaml");
    std::ofstream(g)
        << "robot: " << sf::test::kRobot
        << "\nnodes:\n  acquire: {plugin: sim, rate_hz: max}\n  rec: {plugin: record, input: acquire, path: "
        << path("rec.sfrec") << "}\n";
    std::string out;
    ASSERT_EQ(cli({"run", g, "--scans", "500", "--quiet"}, &out), 0) << out;
  }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(path(name)) << text;
    return path(name);
  }
};

// A graph that replays rec.sfrec and writes `sink` to `out`.
std::string replay_graph(const std::string& rec, const std::string& sinks) {
  return "robot: " + sf::test::kRobot + "\nnodes:\n  src: {plugin: replay, path: " + rec + "}\n" + sinks;
}

TEST_F(HostileTest, ARecordSinkOnTheReplayedFileIsRefusedByAnyName) {
  record();
  const std::string rec = path("rec.sfrec"), before = sf::test::read_file(rec);
  fs::create_hard_link(rec, path("hard.sfrec"));
  fs::create_symlink(rec, path("soft.sfrec"));
  for (const std::string& out : {rec, path("hard.sfrec"), path("soft.sfrec"), path("./sub/../rec.sfrec")}) {
    fs::create_directories(dir_ / "sub");
    const std::string g =
        write("g.yaml", replay_graph(rec, "  rec: {plugin: record, input: src, path: " + out + "}\n"));
    for (const char* cmd : {"validate", "run"}) {
      std::string log;
      EXPECT_EQ(cli({cmd, g}, &log), 2) << out << "\n" << log;
      EXPECT_NE(log.find("g.yaml:4:"), std::string::npos) << log;
      EXPECT_NE(log.find("nodes.rec.path: '" + out + "' is the file nodes.src.path"), std::string::npos) << log;
      EXPECT_NE(log.find("writing it would destroy that input"), std::string::npos) << log;
    }
  }
  EXPECT_EQ(sf::test::read_file(rec), before);
}

TEST_F(HostileTest, OutputsOnTheGraphRobotOrEachOtherAreRefused) {
  record();
  const std::string rec = path("rec.sfrec");
  // A csv sink on the graph file itself.
  std::string g = write("g.yaml", "");
  g = write("g.yaml", replay_graph(rec, "  out: {plugin: csv, input: src, format: scan, path: " + g + "}\n"));
  const std::string graph_text = sf::test::read_file(g);
  std::string log;
  EXPECT_EQ(cli({"run", g}, &log), 2) << log;
  EXPECT_NE(log.find("nodes.out.path: '" + g + "' is the file the graph file reads"), std::string::npos) << log;
  EXPECT_EQ(sf::test::read_file(g), graph_text);
  // Two record sinks on one file, the second through a dangling symlink.
  fs::create_symlink(path("new.sfrec"), path("alias.sfrec"));
  g = write("g2.yaml",
            replay_graph(rec, "  a: {plugin: record, input: src, path: " + path("new.sfrec") +
                                  "}\n  b: {plugin: record, input: src, path: " + path("alias.sfrec") + "}\n"));
  EXPECT_EQ(cli({"validate", g}, &log), 2) << log;
  EXPECT_NE(log.find("nodes.b.path: '" + path("alias.sfrec") + "' is the file nodes.a.path ('" + path("new.sfrec") +
                     "') writes too: two writers would corrupt it"),
            std::string::npos)
      << log;
  EXPECT_FALSE(fs::exists(path("new.sfrec")));
  // --stats-json on the graph, on the robot (a copy beside it, by hard link) or on a sink's file.
  const std::string robot = path("robot.yaml");
  sf::test::copy_robot(robot);
  fs::create_hard_link(robot, path("robot_link.json"));
  g = write("g3.yaml", "robot: " + robot + "\nnodes:\n  src: {plugin: replay, path: " + rec +
                           "}\n  out: {plugin: csv, input: src, format: scan, path: " + path("out.csv") + "}\n");
  for (const auto& [target, key] :
       std::vector<std::pair<std::string, std::string>>{{g, "the graph file reads"},
                                                        {path("robot_link.json"), "robot ('" + robot + "') reads"},
                                                        {path("out.csv"), "nodes.out.path writes too"}}) {
    EXPECT_EQ(cli({"run", g, "--stats-json", target}, &log), 2) << target << "\n" << log;
    EXPECT_NE(log.find("--stats-json: '" + target + "' is the file " + key), std::string::npos) << log;
  }
  EXPECT_EQ(sf::test::read_file(robot), sf::test::read_file(sf::test::kRobot));
  EXPECT_FALSE(fs::exists(path("out.csv")));  // nothing ran
  // And a run whose outputs are all its own still runs.
  EXPECT_EQ(cli({"run", g, "--stats-json", path("stats.json"), "--quiet"}, &log), 0) << log;
}

TEST_F(HostileTest, TheTemplateSinkRefusesInputsAndBadValues) {
  // plugins/template_sink, the sink authors copy: its log never lands on
  // an input, and its parameters are refused naming the key.
  const std::string robot = path("robot.yaml"), g = path("g.yaml");
  sf::test::copy_robot(robot);
  const auto graph = [&](const std::string& log) {
    return write("g.yaml", "robot: " + robot +
                               "\nnodes:\n  acquire: {plugin: sim, rate_hz: max}\n  shape: {plugin: lagrange, input: "
                               "acquire}\n  rbme: {plugin: chain, input: shape}\n  transform: {plugin: global, input: "
                               "rbme}\n  log: {plugin: template_sink, input: transform, " +
                               log + "}\n");
  };
  const std::vector<std::pair<std::string, std::string>> refused = {
      {"path: " + g, "nodes.log.path: '" + g + "' is the file the graph file"},
      {"path: " + robot, "nodes.log.path: '" + robot + "' is the file robot reads"},
      {"path: ''", "nodes.log.path: plugin 'template_sink': must not be empty"},
      {"path: " + path("o.csv") + ", limit_m: -1", "nodes.log.limit_m: expected a number in [0, 10] m, found -1"},
      {"path: " + path("o.csv") + ", limit_m: abc", "nodes.log.limit_m: expected a number in [0, 10] m, found 'abc'"},
      {"path: " + path("o.csv") + ", limit_m: 1e999", "found '1e999'"},
  };
  std::string log;
  for (const auto& [params, want] : refused) {
    graph(params);
    const std::string before = sf::test::read_file(g);
    EXPECT_EQ(cli({"run", g, "--scans", "1000", "--quiet"}, &log), 2) << params << "\n" << log;
    EXPECT_NE(log.find(want), std::string::npos) << log;
    EXPECT_EQ(sf::test::read_file(g), before);
  }
  EXPECT_EQ(sf::test::read_file(robot), sf::test::read_file(sf::test::kRobot));
  EXPECT_FALSE(fs::exists(path("o.csv")));
  // A folder that is not there: the run stops at start, naming the file.
  graph("path: " + path("no/such/dir/o.csv"));
  EXPECT_EQ(cli({"run", g, "--scans", "1000", "--quiet"}, &log), 1) << log;
  EXPECT_NE(log.find("node 'log' (plugin template_sink) failed to start: cannot create '" + path("no/such/dir/o.csv") +
                     "': No such file or directory"),
            std::string::npos)
      << log;
}

TEST_F(HostileTest, CalibrateNeverWritesOverItsInputs) {
  const std::string robot = path("robot.yaml"), recording = write("rec.sfrec", "recording"),
                    refs = write("refs.csv", "pose,t_start,t_end,x,y,z,sigma_m\n");
  sf::test::copy_robot(robot);
  fs::create_symlink(refs, path("refs_link.json"));
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--out", recording}, "--out: '" + recording + "' is the file --recording reads"},
      {{"--report-json", path("refs_link.json")},
       "--report-json: '" + path("refs_link.json") + "' is the file --references"},
      {{"--plot", robot}, "--plot: '" + robot + "' is the file --robot reads"},
      {{"--plot", path("p.png"), "--out", path("p.png.json")},
       "'" + path("p.png.json") + "' is the file --out writes too"},
  };
  for (const auto& [extra, want] : cases) {
    std::vector<std::string> args = {"calibrate", "--robot", robot, "--recording", recording, "--references", refs};
    args.insert(args.end(), extra.begin(), extra.end());
    std::string log;
    EXPECT_EQ(cli(args, &log), 2) << log;
    EXPECT_NE(log.find(want), std::string::npos) << want << "\n" << log;
  }
  EXPECT_EQ(sf::test::read_file(recording), "recording");
  EXPECT_EQ(sf::test::read_file(refs), "pose,t_start,t_end,x,y,z,sigma_m\n");
  EXPECT_EQ(sf::test::read_file(robot), sf::test::read_file(sf::test::kRobot));
}

// A reference of 1e308 reached the solver, which failed with "status 4".
TEST_F(HostileTest, CalibrateRefusesReferencesOutOfRangeAtTheirLine) {
  const std::string recording = write("rec.sfrec", "x");
  for (const auto& [row, want] : std::vector<std::pair<std::string, std::string>>{
           {"p1,0,1,1e308,0,0,1e-4", "refs.csv:3: column 'x': 1e308 is outside +-100 m"},
           {"p1,0,1,1,0,0,5", "refs.csv:3: column 'sigma_m': 5 is outside 1 nm..1 m"},
           {"p1,0,1e300,1,0,0,1e-4", "refs.csv:3: column 't_end': 1e300 is outside +-1e9 s"}}) {
    const std::string refs = write("refs.csv", "pose,t_start,t_end,x,y,z,sigma_m\n# a comment\n" + row + "\n");
    std::string log;
    EXPECT_EQ(cli({"calibrate", "--robot", sf::test::kRobot, "--recording", recording, "--references", refs}, &log), 2)
        << log;
    EXPECT_NE(log.find(want), std::string::npos) << want << "\n" << log;
  }
}

// --set robot=/etc/shadow quoted the file's first line in the error.
TEST_F(HostileTest, AFileThatIsNotARobotIsNamedNotQuoted) {
  const std::string secret = "root:$6$s3cr3t$hash:20228:0:99999:7:::";
  const std::string graph = (fs::path(STRAINFLOW_SOURCE_DIR) / "pipeline_configs/demo.yaml").string();
  for (const std::string& text : {secret + "\n", "a: '" + secret + "'\n", "- " + secret + "\n", secret + ": 1\n"}) {
    const std::string f = write("notes.txt", text);
    std::string log;
    EXPECT_EQ(cli({"validate", graph, "--set", "robot=" + f}, &log), 2) << log;
    EXPECT_NE(log.find(f + ": not a robot file (a YAML map with keys such as links"), std::string::npos) << log;
    EXPECT_EQ(log.find("s3cr3t"), std::string::npos) << log;
    EXPECT_EQ(cli({"validate", f}, &log), 2) << log;
    EXPECT_NE(log.find(f + ": not a graph"), std::string::npos) << log;
    EXPECT_EQ(log.find("s3cr3t"), std::string::npos) << log;
  }
  // A robot file with one wrong key is still a robot file: the key is named.
  const std::string robot = write_robot("material:", "materal:");
  std::string log;
  EXPECT_EQ(cli({"validate", graph, "--set", "robot=" + robot}, &log), 2) << log;
  EXPECT_NE(log.find("unknown key 'materal'"), std::string::npos) << log;
}

// extra: [t] gave the Estimate CSV a second column t.
TEST_F(HostileTest, CsvRefusesAColumnTwice) {
  const std::string graph = (fs::path(STRAINFLOW_SOURCE_DIR) / "pipeline_configs/demo.yaml").string();
  for (const auto& [extra, want] : std::vector<std::pair<std::string, std::string>>{
           {"[t]", "'t' is a column of the CSV already (one of the Estimate CSV's own)"},
           {"[flags]", "'flags' is a column of the CSV already (one of the Estimate CSV's own)"},
           {"[true_x, true_x]", "'true_x' is a column of the CSV already (named twice in extra)"}}) {
    std::string log;
    EXPECT_EQ(cli({"validate", graph, "--set", "nodes.csv.extra=" + extra}, &log), 2) << log;
    EXPECT_NE(log.find(want), std::string::npos) << want << "\n" << log;
  }
}

}  // namespace

namespace {

// Runs the CLI with a deadline: an input that blocks (a FIFO nobody
// writes) must be refused, not waited on. Its exit code, or -1 when it had
// to be killed.
int cli_within(const std::vector<std::string>& args, const fs::path& log, double seconds) {
  const pid_t pid = sf::test::spawn(STRAINFLOW_CLI, args, log.string());
  for (int i = 0; i < seconds * 100; ++i) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  sf::test::wait_exit(pid);
  return -1;
}

}  // namespace

// A FIFO as convert's input hung it (the format was sniffed by opening the
// file before it was checked); calibrate read a FIFO as references forever,
// and /dev/zero until memory ran out. Every input is now checked, as every
// output is, before anything is opened.
TEST_F(HostileTest, InputsThatAreNotFilesAreRefusedBeforeTheyAreOpened) {
  for (const char* name : {"in.sfrec", "in.mcap", "in.h5", "in.csv"}) {
    const std::string fifo = path(name);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    const int rc = cli_within({"convert", fifo, path(std::string("out_") + name + ".csv")}, dir_ / "log", 10);
    const std::string log = sf::test::read_file(dir_ / "log");
    EXPECT_EQ(rc, 2) << name << "\n" << log;
    EXPECT_NE(log.find("IN: '" + fifo + "' is a FIFO"), std::string::npos) << log;
  }
  EXPECT_EQ(cli_within({"convert", "/dev/zero", path("z.csv")}, dir_ / "log", 10), 2);
  EXPECT_NE(sf::test::read_file(dir_ / "log").find("IN: '/dev/zero' is a character device"), std::string::npos)
      << sf::test::read_file(dir_ / "log");
  record();
  const std::string refs = path("refs.fifo");
  ASSERT_EQ(::mkfifo(refs.c_str(), 0600), 0);
  for (const auto& [flag, input] : std::vector<std::pair<std::string, std::string>>{
           {"--references", refs}, {"--references", "/dev/zero"}, {"--zero", refs}, {"--zero", "/dev/zero"}}) {
    std::vector<std::string> args = {"calibrate",
                                     "--robot",
                                     sf::test::kRobot,
                                     "--recording",
                                     path("rec.sfrec"),
                                     "--references",
                                     write("refs.csv", "pose,t_start,t_end,x,y,z,sigma_m\n")};
    if (flag == "--references")
      args.back() = input;
    else
      args.insert(args.end(), {flag, input});
    const int rc = cli_within(args, dir_ / "log", 10);
    const std::string log = sf::test::read_file(dir_ / "log");
    EXPECT_EQ(rc, 2) << flag << " " << input << "\n" << log;
    EXPECT_NE(log.find(flag + ": '" + input + "' is a"), std::string::npos) << log;
  }
  // A references file larger than any campaign's (10000 poses) is refused by its size.
  const std::string big = path("big.csv");
  ASSERT_EQ(::truncate(write("big.csv", "").c_str(), 80ll << 20), 0);
  std::string log;
  EXPECT_EQ(
      cli({"calibrate", "--robot", sf::test::kRobot, "--recording", path("rec.sfrec"), "--references", big}, &log), 2)
      << log;
  EXPECT_NE(log.find("--references: '" + big + "' is 83886080 bytes, more than the 67108864 expected here"),
            std::string::npos)
      << log;
}

// A zero recording whose readings were +-1e308 (a board's garbage) gave
// "the solver failed (status 4)", naming neither the file nor the channel.
TEST_F(HostileTest, CalibrateRefusesAReadingNoGageGivesNamingItsChannelAndScan) {
  record();
  const std::string zero_csv = path("zero.csv");
  std::string log;
  ASSERT_EQ(cli({"convert", path("rec.sfrec"), zero_csv}, &log), 0) << log;
  // The Scan CSV with l2_s1_g2 at +-1e308 from scan 100 on.
  std::stringstream in(sf::test::read_file(zero_csv));
  std::string line, out;
  std::getline(in, line);
  out = line + "\n";
  size_t col = 0;
  for (size_t at = 0, k = 0; at != std::string::npos; at = line.find(',', at + 1), ++k)
    if (line.compare(at ? at + 1 : 0, 9, "l2_s1_g2,") == 0) col = k;
  ASSERT_GT(col, 0u) << line;
  for (int row = 0; std::getline(in, line); ++row) {
    if (row >= 100) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string v; std::getline(ls, v, ',');) f.push_back(v);
      f[col] = row % 2 ? "1e308" : "-1e308";
      line.clear();
      for (size_t k = 0; k < f.size(); ++k) line += (k ? "," : "") + f[k];
    }
    out += line + "\n";
  }
  std::ofstream(zero_csv) << out;
  const std::string refs = write("refs.csv",
                                 "pose,seq_start,seq_end,x,y,z,sigma_m\np1,0,150,1,0,0,1e-4\np2,150,300,1,0,0,1e-4\n"
                                 "p3,300,450,1,0,0,1e-4\n");
  EXPECT_EQ(cli({"calibrate", "--robot", sf::test::kRobot, "--recording", path("rec.sfrec"), "--references", refs,
                 "--fit", "offsets", "--zero", zero_csv, "--out", path("cal.yaml")},
                &log),
            2)
      << log;
  EXPECT_NE(log.find(zero_csv + ": channel l2_s1_g2, scan 100: -1e+308, beyond the +-0.1 m/m any reading can be"),
            std::string::npos)
      << log;
}
