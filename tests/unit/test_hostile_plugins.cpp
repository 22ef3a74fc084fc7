// SPDX-License-Identifier: Apache-2.0
// The hostile plugin kit (tests/plugins/hostile_plugins.cpp) against the
// real CLI: a descriptor, a schema or a channel table that lies in one
// field is refused, exit 2, naming the file or the plugin and the field,
// by `strainflow plugins NAME`, `plugins` (the listing goes on past it),
// `validate` and `doctor`; never a signal. Before, `n_params: 3` with no
// array crashed the loader, a NULL output name threw from std::string, a
// default of "banana" loaded, and outputs named "a,b" or "" ran.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "tests/support/test_support.hpp"

namespace {

const std::string kDir = STRAINFLOW_HOSTILE_DIR;

class HostilePlugins : public sf::test::TempDirTest {
 protected:
  // strainflow ARGS with the kit on the plugin path.
  int run(const std::vector<std::string>& args, std::string& out) {
    ::setenv("STRAINFLOW_PLUGIN_PATH", kDir.c_str(), 1);
    const int rc = cli(args, &out);
    ::unsetenv("STRAINFLOW_PLUGIN_PATH");
    return rc;
  }
  std::string graph(int k) {
    const std::string g = (dir_ / ("h" + std::to_string(k) + ".yaml")).string();
    std::ofstream(g) << "robot: " << sf::test::kRobot << "\nplugin_path: " << kDir
                     << "\nnodes:\n  acquire: {plugin: sim}\n  bad: {plugin: thostile" << k << ", input: acquire}\n";
    return g;
  }
};

TEST_F(HostilePlugins, ADescriptorThatLiesIsRefusedNamingTheFileAndTheField) {
  const std::vector<std::pair<int, std::string>> cases = {
      {1, "declares 3 parameters and no array of them (params is NULL)"},
      {2, "parameter 0 is named NULL, not a name"},
      {3, "parameter 0 is named 'a b', not a name"},
      {4, "parameter 'gain' is declared twice"},
      {5, "parameter 'gain' has type 99, which no ABI defines"},
      {6, "parameter 'gain': its default 'banana' is refused by its own schema (expected a number in [-10, 10]"},
      {7, "parameter 'count': its default '5' is refused by its own schema (expected an integer in [10, 20]"},
      {8, "parameter 'mode' is an enum without choices"},
      {9, "parameter 'mode': its default 'c' is refused by its own schema (expected one of a|b"},
      {10, "parameter 'gain': its unit and doc must be one line of text each"},
      {11, "the descriptor's version, role and description must be one line of text each, found NULL"},
      {12, "the descriptor's version, role and description must be one line of text each, found '1.0', 'sink', NULL"},
      {13, "parameter 'gain' has no default and is not required"},
      {14, "the descriptor declares 1073741824 parameters; at most 1024"},
      {15, "parameter 'on': its default 'perhaps' is refused by its own schema (expected true or false"},
      {16, "parameter 'gain': its unit and doc must be one line of text each (\"\" for none), found unit 'm\\x0Am'"},
      {17, "parameter 'gain': its range [5.000000, -5.000000] is empty"},
  };
  for (const auto& [k, want] : cases) {
    const std::string name = "thostile" + std::to_string(k), file = kDir + "/sf_" + name + ".so";
    std::string out;
    EXPECT_EQ(run({"plugins", name}, out), 2) << name << "\n" << out;
    EXPECT_NE(out.find(file + ": "), std::string::npos) << name << ": the file is not named\n" << out;
    EXPECT_NE(out.find(want), std::string::npos) << name << ": expected '" << want << "'\n" << out;
    EXPECT_EQ(run({"validate", graph(k)}, out), 2) << name << "\n" << out;
    EXPECT_NE(out.find(want), std::string::npos) << name << "\n" << out;
  }
  // The whole listing names each refusal and goes on; doctor refuses the graph.
  std::string out;
  const int rc = run({"plugins"}, out);
  EXPECT_LT(rc, 128) << out;
  EXPECT_NE(out.find("thostile1.so refused: "), std::string::npos) << out;
  EXPECT_NE(out.find("thostile17.so refused: "), std::string::npos) << out;
  EXPECT_NE(out.find("sim "), std::string::npos) << "the sound plugins are listed too\n" << out;
  EXPECT_EQ(run({"doctor", graph(6)}, out), 2) << out;
  EXPECT_NE(out.find("its default 'banana'"), std::string::npos) << out;
}

TEST_F(HostilePlugins, AChannelTableThatLiesIsRefusedNamingThePlugin) {
  const std::vector<std::pair<int, std::string>> cases = {
      {20, "plugin 'thostile20' lists 1 inputs and 3 outputs, and no array of outputs (NULL)"},
      {21, "plugin 'thostile21' names its output 1 NULL, not a channel name"},
      {22, "plugin 'thostile22' names its output 0 'a,b', not a channel name"},
      {23, "plugin 'thostile23' names its output 0 '', not a channel name"},
      {24, "plugin 'thostile24' names its output 0 'a\\x0Ab', not a channel name"},
      {25, "plugin 'thostile25' lists output channel 'y' twice"},
      {26, "plugin 'thostile26' lists 2 inputs and 0 outputs, and no array of inputs (NULL)"},
      {28, "plugin 'thostile28' lists 1 inputs and 150000 outputs; at most 65536 each"},
  };
  for (const auto& [k, want] : cases) {
    std::string out;
    EXPECT_EQ(run({"validate", graph(k)}, out), 2) << k << "\n" << out;
    EXPECT_NE(out.find(want), std::string::npos) << k << ": expected '" << want << "'\n" << out;
    EXPECT_NE(out.find("nodes.bad"), std::string::npos) << "the node's key\n" << out;
  }
}

TEST_F(HostilePlugins, SixtyThousandOutputsAreCheckedInLinearTime) {
  // Before, each output was compared with every earlier one: 150,000 took
  // past 10 s. 60,000 sound names now take well under a second to check
  // (the graph may still be refused, for the block memory they would need).
  std::string out;
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = run({"validate", graph(27)}, out);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(rc == 0 || rc == 2) << out;
  EXPECT_LT(s, 8.0) << out;
}

}  // namespace
