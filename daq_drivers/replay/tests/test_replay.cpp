// SPDX-License-Identifier: Apache-2.0
// The replay driver's Scan CSV reader: sequence numbers are whole numbers
// (refused at their row and column otherwise), a UTF-8 byte-order mark is
// no part of the first name, and scans that go backwards or repeat are
// counted one by one.
#include <gtest/gtest.h>
#include <strainflow/testing/harness.hpp>

#include <chrono>
#include <fstream>
#include <thread>

#include "core/src/engine.hpp"
#include "model/src/robot_files.hpp"
#include "tests/support/test_support.hpp"

namespace {

class ReplayTest : public sf::test::TempDirTest {
 protected:
  std::string csv(const std::string& text) {
    const std::string p = (dir_ / "scans.csv").string();
    std::ofstream(p) << text;
    return p;
  }
  // Reads the whole file through the driver in the harness; the error, or "".
  std::string read_all(const std::string& path, std::vector<uint64_t>* seqs = nullptr) {
    sf::testing::Harness h(sf::test::kRobot, 64);
    h.add("replay", "{path: " + path + ", speed: 0}");
    h.start();
    for (;;) {
      const int rc = h.read(64, 10'000'000);
      for (uint32_t i = 0; seqs && i < h.block().n; ++i) seqs->push_back(h.block().seq[i]);
      if (rc < 0) return h.error();
      if (rc == SF_END) return "";
    }
  }
};

TEST_F(ReplayTest, SequenceNumbersAreWholeNumbersOrRefusedAtTheirCell) {
  for (const std::string bad : {"", "nan", "-1", "1.5", "1e3", "99999999999999999999", " 4"}) {
    const std::string p = csv("seq,t,x\n0,0,1\n" + bad + ",0.001,2\n");
    const std::string m = read_all(p);
    EXPECT_NE(m.find(p + ":3: column 1 ('seq'): expected a whole number >= 0, found '" + bad + "'"), std::string::npos)
        << "'" << bad << "': " << m;
  }
  // Above 2^53 a double would lose the last digits; a whole number keeps them.
  std::vector<uint64_t> seqs;
  EXPECT_EQ(read_all(csv("seq,t,x\n9007199254740993,0,1\n9007199254740995,0.001,2\n"), &seqs), "");
  EXPECT_EQ(seqs, (std::vector<uint64_t>{9007199254740993ull, 9007199254740995ull}));
}

TEST_F(ReplayTest, AByteOrderMarkIsNotPartOfTheFirstName) {
  std::vector<uint64_t> seqs;
  EXPECT_EQ(read_all(csv("\xEF\xBB\xBFseq,t,x\n7,0,1\n8,0.001,2\n"), &seqs), "");
  EXPECT_EQ(seqs, (std::vector<uint64_t>{7, 8}));  // seq read as the sequence, not as a channel
}

TEST_F(ReplayTest, BackwardsAndRepeatedScansAreCountedOneByOne) {
  // 0 1 2 2 1 3 5: the second 2 and the 1 go back (2), 4 is missing (1).
  const std::string p = csv("seq,t,x\n0,0,0\n1,0,0\n2,0,0\n2,0,0\n1,0,0\n3,0,0\n5,0,0\n");
  sf::GraphPlan plan =
      sf::load_graph_text("robot: " + sf::test::kRobot + "\nnodes:\n  src: {plugin: replay, path: " + p +
                              ", speed: 0}\n  out: {plugin: null, input: src}\n",
                          "replay.yaml");
  sf::Pipeline pipe(plan);
  pipe.start();
  while (!pipe.finished()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  pipe.join();
  const sf::RunSnapshot s = pipe.snapshot();
  EXPECT_EQ(s.nodes[0].disorder, 2u);
  EXPECT_EQ(s.nodes[1].scans_in, 7u);
  EXPECT_EQ(s.nodes[1].gap_scans, 1u);
}

}  // namespace
