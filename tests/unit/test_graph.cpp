// SPDX-License-Identifier: Apache-2.0
// The graph validator: one test per error class, each checking that the
// message names the file, line and column, and the key path.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "model/src/robot_files.hpp"
#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

// Graphs are loaded from their text (load_graph_text), named as if they
// were the file g.yaml in the test's folder.
class GraphTest : public sf::test::TempDirTest {
 protected:
  std::string write(const std::string& body, const std::string& robot = sf::test::kRobot) {
    const std::string name = (dir_ / "g.yaml").string();
    text_ = graph_text(body, robot);
    return name;
  }
  sf::GraphPlan load(const std::string& name, const std::vector<std::string>& sets = {}) {
    return sf::load_graph_text(text_, name, sets);
  }
  // The message of the error that loading throws.
  std::string error_of(const std::string& path, const std::vector<std::string>& sets = {}) {
    try {
      load(path, sets);
    } catch (const std::exception& e) {
      return e.what();
    }
    ADD_FAILURE() << "graph validated but should not have";
    return "";
  }
  static std::string error_of_text(const std::string& text, const std::string& name) {
    try {
      sf::load_graph_text(text, name);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
  std::string text_;
};

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << "message: " << (msg)

TEST_F(GraphTest, ValidGraphResolvesChannels) {
  const auto p = write(
      "nodes:\n"
      "  src: {plugin: tcounter, count: 10}\n"
      "  scale: {plugin: tgood, input: src, gain: 4}\n"
      "  out: {plugin: null, input: scale, require: y}\n");
  sf::GraphPlan plan = load(p);
  ASSERT_EQ(plan.nodes.size(), 3u);
  EXPECT_EQ(plan.nodes[0].name, "src");
  EXPECT_EQ(plan.column_names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(plan.nodes[1].params[0].key, "gain");
  EXPECT_EQ(plan.nodes[1].params[0].text, "4");
  EXPECT_EQ(plan.nodes[1].params[1].text, "0");  // default filled in
}

// ABI 1.6: each number typed once, by the host, from the value it checked.
TEST_F(GraphTest, ParametersAreTypedOnceByTheHost) {
  const auto p = write(
      "nodes:\n"
      "  src: {plugin: tcounter, count: 1000, silent: yes}\n"
      "  scale: {plugin: tgood, input: src, gain: -2.5}\n"
      "  out: {plugin: null, input: scale}\n");
  const sf::GraphPlan plan = load(p);
  const sf::ParamValue* count = plan.nodes[0].find_param("count");
  ASSERT_NE(count, nullptr);
  EXPECT_EQ(count->text, "1000");
  EXPECT_EQ(count->flags, SF_TYPED_NUMBER | SF_TYPED_INTEGER);
  EXPECT_EQ(count->integer, 1000);
  EXPECT_EQ(count->number, 1000.0);
  const sf::ParamValue* silent = plan.nodes[0].find_param("silent");
  EXPECT_EQ(silent->flags, SF_TYPED_BOOL);
  EXPECT_EQ(silent->integer, 1);
  const sf::ParamValue* gain = plan.nodes[1].find_param("gain");
  EXPECT_EQ(gain->flags, SF_TYPED_NUMBER);  // not an integer
  EXPECT_EQ(gain->number, -2.5);
  const sf::ParamValue* out = plan.nodes[1].find_param("out");  // a string: text only
  EXPECT_EQ(out->flags, 0u);
  EXPECT_EQ(out->text, "y");
  EXPECT_EQ(plan.nodes[1].find_param("no such"), nullptr);
}

TEST_F(GraphTest, UnknownTopLevelKeySuggestsNearest) {
  const auto p = write("nodse:\n  src: {plugin: tcounter}\n");
  const auto m = error_of(p);
  EXPECT_HAS(m, p + ":3:1: nodse: unknown key 'nodse' (did you mean 'nodes'?)");
}

TEST_F(GraphTest, UnknownParameterSuggestsNearest) {
  const auto p = write("nodes:\n  src: {plugin: tcounter, cuont: 5}\n  out: {plugin: null, input: src}\n");
  const auto m = error_of(p);
  EXPECT_HAS(m, p + ":4:27: nodes.src.cuont: unknown key 'cuont' for plugin 'tcounter' (did you mean 'count'?)");
}

TEST_F(GraphTest, WrongTypeNamesExpectedAndFound) {
  const auto p = write("nodes:\n  src: {plugin: tcounter, count: lots}\n  out: {plugin: null, input: src}\n");
  EXPECT_HAS(error_of(p), p + ":4:34: nodes.src.count: expected an integer in [1, 1000000000000] scans, found 'lots'");
}

TEST_F(GraphTest, OutOfRangeNamesTheRange) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n  scale:\n    plugin: tgood\n    input: src\n    gain: 11\n"
      "  out: {plugin: null, input: scale}\n");
  EXPECT_HAS(error_of(p), p + ":8:11: nodes.scale.gain: expected a number in [-10, 10], found 11");
}

TEST_F(GraphTest, MissingInput) {
  const auto p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null}\n");
  EXPECT_HAS(error_of(p), p + ":5:8: nodes.out: missing required key 'input' (plugin 'null' is a sink)");
}

TEST_F(GraphTest, UnknownInputSuggestsNode) {
  const auto p = write("nodes:\n  source: {plugin: tcounter}\n  out: {plugin: null, input: sourc}\n");
  EXPECT_HAS(error_of(p), p + ":5:30: nodes.out.input: no node named 'sourc' (did you mean 'source'?)");
}

TEST_F(GraphTest, CyclicInputs) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n  a: {plugin: tgood, input: b}\n  b: {plugin: tgood, input: a}\n"
      "  out: {plugin: null, input: b}\n");
  const auto m = error_of(p);
  EXPECT_HAS(m, p + ":5:29: nodes.a.input: inputs form a cycle: a <- b <- a");
}

TEST_F(GraphTest, UnknownPluginSuggestsName) {
  const auto p = write("nodes:\n  src: {plugin: tcountr}\n");
  const auto m = error_of(p);
  EXPECT_HAS(m, p + ":4:17: nodes.src.plugin: unknown plugin 'tcountr' (did you mean 'tcounter'?)");
}

TEST_F(GraphTest, MissingChannelNamesChannelAndInput) {
  // csv in estimate format needs 't' and the pose channels; tcounter has x.
  const auto p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: csv, input: src, path: x.csv}\n");
  EXPECT_HAS(error_of(p),
             p + ":5:29: nodes.out.input: plugin 'csv' needs channel 't', which its input 'src' does not carry");
}

TEST_F(GraphTest, MissingEstimateSaysWhichNodeMakesIt) {
  // The EECP's x .. rz: a chain stage makes them, on any arm (the paper's
  // in either form too).
  const std::string robots = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/";
  const auto graph = [&](const std::string& robot, const std::string& driver) {
    return write("nodes:\n  src: {plugin: " + driver +
                     "}\n  shape: {plugin: lagrange, input: src}\n  out: {plugin: csv, input: shape, path: x.csv}\n",
                 robots + robot);
  };
  for (const auto& [robot, driver] : std::vector<std::pair<std::string, std::string>>{
           {"planar_two_link.yaml", "sim_arm"}, {"unlv_three_link.yaml", "sim"}, {"unlv_three_link_urdf.yaml", "sim"}})
    EXPECT_HAS(error_of(graph(robot, driver)),
               "needs channel 'x', which its input 'shape' does not carry (nearest: 't'); a chain stage (it gives the "
               "EECP in the base link's frame) makes it: put one upstream of this node");
}

TEST_F(GraphTest, BadEnumSuggestsChoice) {
  const auto p = write(
      "nodes:\n  src: {plugin: sim}\n"
      "  shape: {plugin: lagrange, input: src}\n  rbme: {plugin: chain, input: shape, variant: exakt}\n"
      "  out: {plugin: null, input: rbme}\n");
  EXPECT_HAS(error_of(p),
             "nodes.rbme.variant: expected one of superposition|exact, found 'exakt' (did you mean 'exact'?)");
}

// The sidecar's `up` is z or y; anything else is refused at its line.
TEST_F(GraphTest, RobotUpIsAnAxisTheViewAndTfKnow) {
  int line = 0;
  const std::string robot = write_robot("up: y ", "up: sideways ", &line);
  const auto p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", robot);
  EXPECT_HAS(error_of(p), robot + ":" + std::to_string(line) +
                              ":5: up: expected the base link's axis that points up, z (the default, as REP 103 has "
                              "it) or y (the paper's G), found 'sideways'");
}

TEST_F(GraphTest, RobotGeometryErrorsNameTheRobotFile) {
  int line = 0;
  const std::string robot =
      write_robot("gage_sets: [0.10, 0.40, 0.70]", "gage_sets: [0.10, 0.05, 0.70]", &line, sf::test::kPaperFormRobot);
  const auto p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", robot);
  EXPECT_HAS(error_of(p),
             robot + ":" + std::to_string(line) + ":23: links.l2.gage_sets[1]: gage sets must be strictly increasing");
}

TEST_F(GraphTest, RobotGageSetBeyondLength) {
  const std::string robot =
      write_robot("gage_sets: [0.09, 0.36, 0.63]", "gage_sets: [0.09, 0.36, 0.95]", nullptr, sf::test::kPaperFormRobot);
  const auto p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", robot);
  EXPECT_HAS(error_of(p), "links.l3.gage_sets[2]: gage set lies beyond the link's length 0.900 m");
}

TEST_F(GraphTest, OverrideSetsAnyKeyAndIsBlamedWhenWrong) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n  scale: {plugin: tgood, input: src}\n  out: {plugin: null, input: scale}\n");
  sf::GraphPlan plan = load(p, {"nodes.scale.gain=-3.5"});
  EXPECT_EQ(plan.nodes[1].params[0].text, "-3.5");
  EXPECT_EQ(plan.nodes[1].params[0].number, -3.5);
  EXPECT_HAS(error_of(p, {"nodes.scale.gain=loud"}), "--set nodes.scale.gain: nodes.scale.gain: expected a number");
  EXPECT_HAS(error_of(p, {"nodes.scale"}), "expected KEY=VALUE");
}

TEST_F(GraphTest, EdgePolicyOnUnknownEdge) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\nedges:\n  src->ot: {policy: drop}\n");
  EXPECT_HAS(error_of(p), p + ":7:3: edges.src->ot: no such edge 'src->ot' (did you mean 'src->out'?)");
}

TEST_F(GraphTest, EdgePolicyValue) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\nedges:\n  src->out: {policy: lossy}\n");
  EXPECT_HAS(error_of(p), p + ":7:22: edges.src->out.policy: expected 'block' (lossless) or 'drop'");
}

TEST_F(GraphTest, RecordedDataRefusesDropEdges) {
  const std::string csv = (dir_ / "scans.csv").string();
  std::ofstream(csv) << "seq,t,x\n0,0,1\n";
  const auto p = write("nodes:\n  src: {plugin: replay, path: " + csv +
                       "}\n  out: {plugin: null, input: src}\nedges:\n  src->out: {policy: drop}\n");
  EXPECT_HAS(error_of(p),
             p + ":7:13: edges.src->out: edge src->out drops, but driver 'src' (plugin replay) replays recorded data");
}

TEST_F(GraphTest, RobotZeroDepth) {
  const std::string robot = write_robot("section: {h: 0.0508", "section: {h: 0.0", nullptr, sf::test::kPaperFormRobot);
  const auto p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", robot);
  EXPECT_HAS(error_of(p), "links.l2.section.h: expected a positive length in m, found 0.0");
}

// Geometry that would make the fit ill-conditioned or the estimates
// overflow is refused at its key (the estimate was NaN or 5e6 m before).
TEST_F(GraphTest, RobotGeometryThatBreaksTheFitIsRefused) {
  int line = 0;
  std::string robot =
      write_robot("gage_sets: [0.10, 0.40, 0.70]", "gage_sets: [0.10, 0.40, 0.4001]", &line, sf::test::kPaperFormRobot);
  auto p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", robot);
  EXPECT_HAS(error_of(p), robot + ":" + std::to_string(line) +
                              ":29: links.l2.gage_sets[2]: gage sets at 0.40 and 0.4001 m "
                              "are closer than 1% of the link's length");
  robot = write_robot("section: {h: 0.0508", "section: {h: 1e-9", nullptr, sf::test::kPaperFormRobot);
  EXPECT_HAS(error_of(write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", robot)),
             "links.l2.section.h: a section side of at least 0.1 mm, found 1e-9 m");
  robot = write_robot("length: 1.000", "length: 1e300", nullptr, sf::test::kPaperFormRobot);
  EXPECT_HAS(error_of(write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", robot)),
             "links.l2.length: expected a length of at most 100 m, found 1e300");
  robot = write_robot("length: 1.000", "length: .nan", nullptr, sf::test::kPaperFormRobot);
  EXPECT_HAS(error_of(write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", robot)),
             "links.l2.length: expected a number, found '.nan'");
}

TEST_F(GraphTest, DriverWithInputAndTwoDrivers) {
  auto p = write("nodes:\n  src: {plugin: tcounter}\n  src2: {plugin: tcounter, input: src}\n");
  EXPECT_HAS(error_of(p), "nodes.src2.input: plugin 'tcounter' is a driver and takes no input");
  p = write("nodes:\n  src: {plugin: tcounter}\n  src2: {plugin: tcounter}\n");
  EXPECT_HAS(error_of(p), "a graph has one driver");
}

TEST_F(GraphTest, CreateFailureNamesNodeAndCause) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n  bad: {plugin: tthrows, input: src}\n  out: {plugin: null, input: bad}\n");
  EXPECT_HAS(error_of(p), p + ":5:8: nodes.bad: plugin 'tthrows'");
  EXPECT_HAS(error_of(p), "sensor calibration file missing");
}

// ABI 1.3: a list and a map reach the plugin structured; tstruct names its
// outputs after what it received.
TEST_F(GraphTest, ListsAndMapsReachAPluginStructured) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n"
      "  st:\n    plugin: tstruct\n    input: src\n    names: [a, b]\n"
      "    table: {AI0: {role: r, unit: ue}, AI1: s}\n"
      "  out: {plugin: null, input: st}\n");
  const sf::GraphPlan plan = load(p);
  EXPECT_EQ(plan.column_names, (std::vector<std::string>{"x", "a", "b", "AI0.role=r", "AI0.unit=ue", "AI1.=s"}));
  // One string is a list split at its commas.
  EXPECT_EQ(load(p, {"nodes.st.names=c,d", "nodes.st.table={}"}).column_names,
            (std::vector<std::string>{"x", "c", "d"}));
}

// A plugin's refusal names its key in a field of its own: the host reports
// it at that key's line and column, however deep.
TEST_F(GraphTest, PluginRefusalIsReportedAtItsKey) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n"
      "  st:\n    plugin: tstruct\n    input: src\n"
      "    table:\n      AI0: {role: r}\n      AI1: {role: s, reject: never}\n"
      "  out: {plugin: null, input: st}\n");
  EXPECT_HAS(error_of(p), p + ":10:30: nodes.st.table.AI1.reject: plugin 'tstruct': refused on purpose: 'never'");
}

// A plugin built for ABI 1.2 still loads and receives every value as text,
// as 1.2 defined it: a list comma-joined, a map one line per entry.
TEST_F(GraphTest, PluginsBuiltForAbi12StillGetText) {
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n"
      "  old: {plugin: tlegacy, input: src, names: [a, b], table: {AI0: {role: x, unit: ue}, AI1: y}}\n"
      "  out: {plugin: null, input: old}\n");
  EXPECT_EQ(load(p).column_names, (std::vector<std::string>{"x", "names:a+b", "table:AI0|role=x|unit=ue;AI1|=y;"}));
  EXPECT_EQ(load(p).nodes[1].lib->desc().abi_minor, 2u);
  // Its refusal has no key field: reported at the node, in its own words.
  EXPECT_HAS(error_of(p, {"nodes.old.refuse=true"}), p + ":5:8: nodes.old: plugin 'tlegacy'");
  EXPECT_HAS(error_of(p, {"nodes.old.refuse=true"}), "failed to create: table: refused in prose, the 1.2 way");
}

// A plugin of ABI 1.x knows only the paper's arm: on another arm it is
// refused at its node, naming the ABI, the robot file, why the arm is not
// the paper's and what to rebuild; plugins of 2.0 (tcounter, null) take it.
TEST_F(GraphTest, Abi1PluginsAreRefusedOnAnotherArm) {
  const std::string planar = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/planar_two_link.yaml";
  const auto p = write(
      "nodes:\n  src: {plugin: tcounter}\n  old: {plugin: tlegacy, input: src}\n  out: {plugin: null, input: old}\n",
      planar);
  const std::string e = error_of(p);
  EXPECT_HAS(e, p + ":5:8: nodes.old: plugin 'tlegacy'");
  EXPECT_HAS(e, "is built for ABI 1.2: " + planar + ": this arm is not the shape of the paper's");
  EXPECT_HAS(e, "its chain has 3 joints, not 4");
  EXPECT_HAS(e, "Rebuild it against strainflow");
  EXPECT_NO_THROW(load(write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", planar)));
}

// load_graph_text resolves relative paths against the folder of the name.
TEST_F(GraphTest, TextResolvesRelativePathsAgainstItsName) {
  fs::create_directories(dir_ / "robots");
  sf::test::copy_robot((dir_ / "robots" / "r.yaml").string());
  const std::string text = "robot: robots/r.yaml\nplugin_path: " + std::string(STRAINFLOW_TEST_PLUGIN_DIR) +
                           "\nnodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n";
  EXPECT_EQ(sf::load_graph_text(text, (dir_ / "g.yaml").string()).robot_file, (dir_ / "robots/r.yaml").string());
  EXPECT_HAS(error_of_text(text, "elsewhere/g.yaml"), "robot file 'elsewhere/robots/r.yaml' does not exist");
}

// YAML keeps one of two equal keys and silently drops the other; a graph
// with a key twice is refused, naming both places.
TEST_F(GraphTest, DuplicateKeysAreRefusedAtBothLines) {
  auto p = write("nodes:\n  src: {plugin: tcounter}\nnodes:\n  out: {plugin: null, input: src}\n");
  EXPECT_HAS(error_of(p), p + ":5:1: nodes: key 'nodes' given twice, here and at line 3 column 1");
  p = write("nodes:\n  src: {plugin: tcounter, count: 5, count: 6}\n  out: {plugin: null, input: src}\n");
  EXPECT_HAS(error_of(p), p + ":4:37: nodes.src.count: key 'count' given twice, here and at line 4 column 27");
  p = write("nodes:\n  src: {plugin: tcounter}\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n");
  EXPECT_HAS(error_of(p), p + ":5:3: nodes.src: key 'src' given twice, here and at line 4 column 3");
}

// Aliases that expand exponentially, or into themselves, are refused at
// once instead of filling the memory.
TEST_F(GraphTest, AliasBombsAndSelfReferencesAreRefused) {
  std::string body = "a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
  for (int k = 1; k < 9; ++k) {
    body += "a" + std::to_string(k) + ": &a" + std::to_string(k) + " [";
    for (int j = 0; j < 10; ++j) body += std::string(j ? ", " : "") + "*a" + std::to_string(k - 1);
    body += "]\n";
  }
  auto p = write(body + "nodes:\n  src: {plugin: tcounter}\n");
  EXPECT_HAS(error_of(p), "more than 200000 values (with aliases expanded)");
  p = write("nodes: &n\n  src: {plugin: tcounter}\n  again: *n\n");
  EXPECT_HAS(error_of(p), "nested deeper than 64 levels");
}

// Where a regular file is expected, a FIFO (open would block forever), a
// folder or a device is refused, naming the key; nothing is opened.
TEST_F(GraphTest, FifosAndFoldersWhereAFileIsExpectedAreRefused) {
  const std::string fifo = (dir_ / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  auto p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n", fifo);
  EXPECT_HAS(error_of(p), p + ":1:8: robot: robot file '" + fifo + "' is a FIFO, not a regular file");
  p = write("nodes:\n  src: {plugin: replay, path: " + fifo + "}\n  out: {plugin: null, input: src}\n");
  EXPECT_HAS(error_of(p), p + ":4:31: nodes.src.path: '" + fifo + "' is a FIFO, not a regular file");
  p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: csv, input: src, format: scan, path: " + dir_.string() +
            "}\n");
  EXPECT_HAS(error_of(p), "nodes.out.path: '" + dir_.string() + "' is a folder, not a regular file to write");
  p = write("nodes:\n  src: {plugin: tcounter}\n  out: {plugin: csv, input: src, format: scan, path: /dev/null}\n");
  EXPECT_HAS(error_of(p), "nodes.out.path: '/dev/null' is a character device");
  EXPECT_HAS(
      [&] {
        try {
          sf::load_graph(fifo);
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      fifo + ": graph file is a FIFO, not a regular file");
}

// The block pool is allocated whole at start: a graph whose pool cannot
// fit is refused before anything runs, naming the keys that drive it.
TEST_F(GraphTest, APoolBeyondTheMemoryIsRefusedBeforeTheRun) {
  std::string body = "block_size: 65536\nqueue: {depth: 4096}\nnodes:\n  src: {plugin: tcounter}\n";
  std::string prev = "src";
  for (int k = 0; k < 4; ++k) {
    body += "  s" + std::to_string(k) + ": {plugin: tgood, input: " + prev + ", out: y" + std::to_string(k) + "}\n";
    prev = "s" + std::to_string(k);
  }
  auto p = write(body + "  out: {plugin: null, input: " + prev + "}\n");
  // 2 + 1 + 5 x (1 + 4096) = 20488 blocks, each 65544 scans (the padded
  // stride) x (5 columns x 8 + seq 8 + time 8 + 5 flag columns x 4) bytes:
  // 102057775872 bytes, 97330 MiB.
  EXPECT_HAS(error_of(p),
             p + ":3:13: block_size: the block pool needs 97330 MiB (20488 blocks of 65536 scans x 5 channels)");
  EXPECT_HAS(error_of(p), "more than this machine's memory");
  p = write("max_memory_mb: 1\nnodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n");
  // 2 + 1 + (1 + 8) = 12 blocks of 264 scans x (8 + 8 + 8 + 4) bytes = 88704 bytes: fits in 1 MiB.
  EXPECT_NO_THROW(load(p));
  p = write(
      "max_memory_mb: 1\nblock_size: 8192\nnodes:\n  src: {plugin: tcounter}\n  out: {plugin: null, input: src}\n");
  // 12 blocks of 8200 scans x 28 bytes = 2755200 bytes, 3 MiB rounded up.
  EXPECT_HAS(error_of(p),
             p + ":3:16: max_memory_mb: the block pool needs 3 MiB (12 blocks of 8192 scans x 1 channels)");
}

TEST_F(GraphTest, NodeNamesAndCountsAreBounded) {
  auto p = write("nodes:\n  src.x: {plugin: tcounter}\n");
  EXPECT_HAS(error_of(p), p + ":4:3: nodes.src.x: a node's name is 1 to 64 letters, digits, '_' or '-'");
  std::string body = "nodes:\n  src: {plugin: tcounter}\n";
  for (int k = 0; k < 300; ++k) body += "  n" + std::to_string(k) + ": {plugin: null, input: src}\n";
  EXPECT_HAS(error_of(write(body)), "301 nodes, more than the 256 a graph may have");
}

// A partition name that libddsc would crash on is refused at validation.
TEST_F(GraphTest, AnOverlongDdsPartitionIsRefusedAtItsKey) {
  const auto p = write("nodes:\n  src: {plugin: sim}\n  out: {plugin: dds, input: src, topic: raw, partition: " +
                       std::string(66000, 'p') + "}\n");
  EXPECT_HAS(error_of(p), "nodes.out.partition: plugin 'dds': a partition name of 66000 characters, more than 256");
}

TEST_F(GraphTest, YamlSyntaxErrorHasPosition) {
  const auto p = write("nodes:\n  src: {plugin: tcounter\n");
  EXPECT_HAS(error_of(p), p + ":");
}

}  // namespace
