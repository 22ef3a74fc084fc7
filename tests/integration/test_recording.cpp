// Recording and replay: record -> convert and record -> replay reproduce
// every scan bit for bit; a file cut at any byte replays up to its last
// whole block and reports the cut; a corrupted block is refused by name.
#include <gtest/gtest.h>
#include <strainflow/recording.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kCli = STRAINFLOW_CLI;

class RecordingTest : public sf::test::TempDirTest {
 protected:
  int cli(const std::vector<std::string>& args, std::string* out = nullptr) {
    const std::string log = (dir_ / "cli.log").string();
    const int rc = sf::test::wait_exit(sf::test::spawn(kCli, args, log));
    if (out) *out = sf::test::read_file(log);
    return rc;
  }
  // sim -> {record, Scan CSV} over `scans` scans; blocks of 333 so the
  // recording's blocks are odd-sized (the padding path).
  void make_recording(int scans) {
    rec_ = (dir_ / "run.sfrec").string();
    csv_ = (dir_ / "run.csv").string();
    const std::string g = (dir_ / "rec.yaml").string();
    std::ofstream(g) << "robot: " << sf::test::kRobot
                     << "\nblock_size: 333\nnodes:\n  acquire: {plugin: sim, rate_hz: max, motion: sine, noise: 1e-6}\n"
                        "  rec: {plugin: record, input: acquire, path: " << rec_
                     << "}\n  csv: {plugin: csv, input: acquire, format: scan, path: " << csv_ << "}\n";
    std::string out;
    ASSERT_EQ(cli({"run", g, "--scans", std::to_string(scans), "--quiet"}, &out), 0) << out;
  }
  std::string rec_, csv_;
};

TEST_F(RecordingTest, ConvertReproducesEveryScanBitForBit) {
  make_recording(4000);
  const std::string back = (dir_ / "back.csv").string();
  ASSERT_EQ(cli({"convert", rec_, back}), 0);
  EXPECT_EQ(sf::test::read_file(back), sf::test::read_file(csv_));  // shortest round-trip text: same doubles
  // And CSV -> recording -> CSV.
  const std::string rec2 = (dir_ / "again.sfrec").string(), back2 = (dir_ / "back2.csv").string();
  ASSERT_EQ(cli({"convert", csv_, rec2}), 0);
  ASSERT_EQ(cli({"convert", rec2, back2}), 0);
  EXPECT_EQ(sf::test::read_file(back2), sf::test::read_file(csv_));
}

TEST_F(RecordingTest, ReplayOfARecordingReproducesIt) {
  make_recording(3000);
  const std::string g = (dir_ / "replay.yaml").string(), out_csv = (dir_ / "replayed.csv").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n  acquire: {plugin: replay, path: " << rec_
                   << "}\n  csv: {plugin: csv, input: acquire, format: scan, path: " << out_csv << "}\n";
  std::string out;
  ASSERT_EQ(cli({"run", g, "--quiet"}, &out), 0) << out;
  EXPECT_EQ(sf::test::read_file(out_csv), sf::test::read_file(csv_));
}

TEST_F(RecordingTest, HeaderCarriesChannelsUnitsRobotAndGraph) {
  make_recording(10);
  sf::rec::Reader r(rec_);
  const auto& h = r.header();
  ASSERT_GE(h.channels.size(), 42u);
  EXPECT_EQ(h.channels[0], "t");
  EXPECT_EQ(h.units[0], "s");
  EXPECT_EQ(h.units[2], "rad");  // shoulder
  EXPECT_EQ(h.units[6], "m/m");  // l2_s1_g1
  EXPECT_NE(h.robot.find("unlv_three_link"), std::string::npos);
  EXPECT_NE(h.graph.find("plugin: record"), std::string::npos);
}

TEST_F(RecordingTest, CutAtAnyByteReadsWholeBlocksAndReportsTheCut) {
  make_recording(3000);
  // Block boundaries and contents of the whole file.
  std::vector<uint64_t> ends;
  std::vector<sf::rec::BlockData> blocks;
  uint64_t header_end = 0;
  {
    sf::rec::Reader r(rec_);
    header_end = r.offset();
    sf::rec::BlockData b;
    while (r.next(b) == sf::rec::Reader::Status::kBlock) {
      ends.push_back(r.offset());
      blocks.push_back(b);
    }
  }
  ASSERT_EQ(blocks.size(), 10u);  // 9 of 333 scans and one of 3
  const std::string whole = sf::test::read_file(rec_);
  std::mt19937_64 rng(42);
  std::uniform_int_distribution<uint64_t> at(header_end, whole.size() - 1);
  std::vector<uint64_t> cuts = {header_end, ends[0], ends[0] + 1, ends[4] - 1, whole.size() - 1};
  for (int i = 0; i < 30; ++i) cuts.push_back(at(rng));
  for (uint64_t cut : cuts) {
    const std::string path = (dir_ / "cut.sfrec").string();
    std::ofstream(path, std::ios::binary) << whole.substr(0, cut);
    sf::rec::Reader r(path);
    sf::rec::BlockData b;
    size_t k = 0;
    sf::rec::Reader::Status st;
    while ((st = r.next(b)) == sf::rec::Reader::Status::kBlock) {
      ASSERT_LT(k, blocks.size());
      EXPECT_EQ(b.seq, blocks[k].seq) << "cut " << cut;
      EXPECT_EQ(0, std::memcmp(b.samples.data(), blocks[k].samples.data(), b.samples.size() * 8)) << "cut " << cut;
      ++k;
    }
    const size_t whole_blocks = std::upper_bound(ends.begin(), ends.end(), cut) - ends.begin();
    EXPECT_EQ(k, whole_blocks) << "cut " << cut;
    const bool on_boundary = cut == header_end || std::find(ends.begin(), ends.end(), cut) != ends.end();
    EXPECT_EQ(st, on_boundary ? sf::rec::Reader::Status::kEnd : sf::rec::Reader::Status::kTruncated) << "cut " << cut;
    if (!on_boundary) {
      EXPECT_NE(r.truncation().find("truncated at byte"), std::string::npos);
    }
  }
}

TEST_F(RecordingTest, TruncatedRecordingReplaysUpToTheCutAndSaysSo) {
  make_recording(3000);
  const std::string whole = sf::test::read_file(rec_);
  const std::string cut = (dir_ / "cut.sfrec").string();
  std::ofstream(cut, std::ios::binary) << whole.substr(0, whole.size() * 2 / 3);
  const std::string g = (dir_ / "replay.yaml").string(), out_csv = (dir_ / "replayed.csv").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n  acquire: {plugin: replay, path: " << cut
                   << "}\n  csv: {plugin: csv, input: acquire, format: scan, path: " << out_csv << "}\n";
  std::string out;
  ASSERT_EQ(cli({"run", g, "--quiet"}, &out), 0) << out;
  EXPECT_NE(out.find("replay: " + cut + ": truncated at byte"), std::string::npos) << out;
  const std::string replayed = sf::test::read_file(out_csv);
  EXPECT_EQ(replayed, sf::test::read_file(csv_).substr(0, replayed.size()));  // a prefix, to the byte
  EXPECT_EQ(std::count(replayed.begin(), replayed.end(), '\n') - 1, 333 * 6);  // whole blocks only
}

TEST_F(RecordingTest, CorruptBlockIsRefusedNamingItsPlace) {
  make_recording(2000);
  std::string bytes = sf::test::read_file(rec_);
  uint64_t second = 0;
  {
    sf::rec::Reader r(rec_);
    sf::rec::BlockData b;
    r.next(b);
    second = r.offset();
  }
  bytes[second + 100] ^= 0x40;  // one flipped bit inside block 1
  const std::string bad = (dir_ / "bad.sfrec").string();
  std::ofstream(bad, std::ios::binary) << bytes;
  sf::rec::Reader r(bad);
  sf::rec::BlockData b;
  EXPECT_EQ(r.next(b), sf::rec::Reader::Status::kBlock);
  try {
    r.next(b);
    FAIL() << "read a corrupt block";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt block 1 at byte " + std::to_string(second) + " (CRC mismatch)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
