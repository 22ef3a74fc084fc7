// SPDX-License-Identifier: Apache-2.0
// Recording and replay: record -> convert and record -> replay reproduce
// every scan bit for bit; a file cut at any byte replays up to its last
// whole block and reports the cut; a corrupted block is refused by name.
#include <gtest/gtest.h>
#include <strainflow/channel_roles.hpp>
#include <strainflow/recording.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

class RecordingTest : public sf::test::TempDirTest {
 protected:
  // sim -> {record, Scan CSV} over `scans` scans; blocks of 333 so the
  // recording's blocks are odd-sized (the padding path).
  void make_recording(int scans) {
    rec_ = (dir_ / "run.sfrec").string();
    csv_ = (dir_ / "run.csv").string();
    const std::string g = (dir_ / "rec.yaml").string();
    std::ofstream(g) << "robot: " << sf::test::kRobot
                     << "\nblock_size: 333\nnodes:\n  acquire: {plugin: sim, rate_hz: max, motion: sine, noise: 1e-6}\n"
                        "  rec: {plugin: record, input: acquire, path: "
                     << rec_ << "}\n  csv: {plugin: csv, input: acquire, format: scan, path: " << csv_ << "}\n";
    std::string out;
    ASSERT_EQ(cli({"run", g, "--scans", std::to_string(scans), "--quiet"}, &out), 0) << out;
  }

 public:
  // Offsets of every block of a recording, and each block's sequence numbers.
  struct Layout {
    uint64_t header_end = 0;
    std::vector<uint64_t> starts;
    std::vector<std::vector<uint64_t>> seqs;
  };

 protected:
  static Layout layout(const std::string& path) {
    Layout l;
    sf::rec::Reader r(path);
    l.header_end = r.offset();
    sf::rec::BlockData b;
    for (uint64_t at = r.offset(); r.next(b) == sf::rec::Reader::Status::kBlock; at = r.offset()) {
      l.starts.push_back(at);
      l.seqs.push_back(b.seq);
    }
    return l;
  }
  std::string damaged(const std::string& bytes, uint64_t at, unsigned char mask) {
    std::string b = bytes;
    b[at] = static_cast<char>(b[at] ^ mask);
    const std::string path = (dir_ / "bad.sfrec").string();
    std::ofstream(path, std::ios::binary) << b;
    return path;
  }
  static std::string damage_of(const std::string& path) {
    try {
      sf::rec::Reader r(path);
      sf::rec::BlockData b;
      while (r.next(b) == sf::rec::Reader::Status::kBlock) {
      }
    } catch (const sf::rec::DamageError& e) {
      return e.what();
    }
    return "";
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

// Another arm's recording (docs/robots.md): units by the robot, strains
// by the pattern of their names whatever the link is called.
TEST_F(RecordingTest, AnyArmsChannelsGetTheirUnits) {
  const std::string rec = (dir_ / "planar.sfrec").string();
  std::string out;
  ASSERT_EQ(cli({"run", std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/planar_two_link.yaml", "--set",
                 "nodes.acquire.rate_hz=max", "--set", "nodes.rec={plugin: record, input: acquire, path: " + rec + "}",
                 "--set", "nodes.csv.path=" + (dir_ / "e.csv").string(), "--scans", "10"},
                &out),
            0)
      << out;
  const sf::rec::Reader reader(rec);
  const sf::rec::Header& h = reader.header();
  std::map<std::string, std::string> unit;
  for (size_t c = 0; c < h.channels.size(); ++c) unit[h.channels[c]] = h.units[c];
  EXPECT_EQ(unit["shoulder"], "rad");
  EXPECT_EQ(unit["elbow"], "rad");
  EXPECT_EQ(unit["upper_s3_g4"], "m/m");
  EXPECT_EQ(unit["fore_rn_e45"], "m/m");
  EXPECT_EQ(unit["true_fore_w"], "m");
  EXPECT_TRUE(sf::channels::is_strain("boom_s12_g1"));
  for (const char* no : {"boom_s_g1", "boom_s1_g5", "boom_rp_e30", "_s1_g1", "s1_g1", "boom_rn_e", "shoulder"})
    EXPECT_FALSE(sf::channels::is_strain(no)) << no;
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
  EXPECT_EQ(replayed, sf::test::read_file(csv_).substr(0, replayed.size()));   // a prefix, to the byte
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

// One flipped bit in a block's scan count made the reader take the rest of
// the file as a cut block and exit 0: now the block header's own CRC says
// damage, naming the block, its offset and the last good sequence number.
TEST_F(RecordingTest, AFlippedScanCountIsDamageNotACut) {
  make_recording(3000);
  const Layout l = layout(rec_);
  const std::string bad = damaged(sf::test::read_file(rec_), l.starts[2] + 4, 0x04);
  EXPECT_NE(
      damage_of(bad).find("corrupt block 2 at byte " + std::to_string(l.starts[2]) + " (block header CRC mismatch)"),
      std::string::npos)
      << damage_of(bad);
  EXPECT_NE(damage_of(bad).find("after sequence number " + std::to_string(l.seqs[1].back())), std::string::npos);
  std::string out;
  EXPECT_EQ(cli({"convert", bad, (dir_ / "out.csv").string()}, &out), 1) << out;
  EXPECT_NE(out.find("this is damage, not a cut"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "out.csv")) << "no partial output left behind";
}

TEST_F(RecordingTest, AFlipInsideTheLastBlockIsDamage) {
  make_recording(3000);
  const Layout l = layout(rec_);
  const std::string bytes = sf::test::read_file(rec_);
  const std::string bad = damaged(bytes, (l.starts.back() + bytes.size()) / 2, 0x10);
  EXPECT_NE(damage_of(bad).find("corrupt block " + std::to_string(l.starts.size() - 1)), std::string::npos)
      << damage_of(bad);
}

// A file cut inside its first eight bytes read as an empty recording.
TEST_F(RecordingTest, ACutInsideTheFileMagicIsAnError) {
  make_recording(400);
  const std::string bytes = sf::test::read_file(rec_);
  for (size_t cut : {1, 5, 7, 8, 20}) {
    const std::string path = (dir_ / "cut.sfrec").string();
    std::ofstream(path, std::ios::binary) << bytes.substr(0, cut);
    std::string out;
    EXPECT_EQ(cli({"convert", path, (dir_ / "out.csv").string()}, &out), 1) << cut << ": " << out;
    EXPECT_NE(out.find("not a complete strainflow recording header"), std::string::npos) << cut << ": " << out;
  }
}

// --salvage skips a damaged block, reads on from the next good one, and
// says exactly which sequence numbers were lost.
TEST_F(RecordingTest, SalvageSkipsTheDamageAndNamesTheLostScans) {
  make_recording(3000);
  const Layout l = layout(rec_);
  const std::string bytes = sf::test::read_file(rec_);
  const std::string bad = damaged(bytes, l.starts[3] + 500, 0x01);  // inside block 3's data
  const std::string csv = (dir_ / "salvaged.csv").string();
  std::string out;
  ASSERT_EQ(cli({"convert", "--salvage", bad, csv}, &out), 0) << out;
  const uint64_t first = l.seqs[3].front(), last = l.seqs[3].back();
  EXPECT_NE(out.find("sequence numbers " + std::to_string(first) + ".." + std::to_string(last) + " lost (333 scans)"),
            std::string::npos)
      << out;
  const auto t = sf::test::read_table(csv);
  ASSERT_EQ(t.rows.size(), 3000u - 333u);
  for (const auto& row : t.rows) {
    const auto seq = static_cast<uint64_t>(row[0]);
    EXPECT_TRUE(seq < first || seq > last) << seq;
  }
  // The same through replay: the sink counts the lost scans as the board's gap.
  const std::string g = (dir_ / "g.yaml").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n  acquire: {plugin: replay, path: " << bad
                   << ", salvage: true}\n  out: {plugin: null, input: acquire}\n";
  ASSERT_EQ(cli({"run", g, "--quiet", "--stats-json", (dir_ / "s.json").string()}, &out), 0) << out;
  EXPECT_NE(sf::test::read_file(dir_ / "s.json").find("\"gap_scans\": 333"), std::string::npos)
      << sf::test::read_file(dir_ / "s.json");
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n  acquire: {plugin: replay, path: " << bad
                   << "}\n  out: {plugin: null, input: acquire}\n";
  EXPECT_EQ(cli({"run", g, "--quiet"}, &out), 1) << "without salvage, damage fails the run";
  EXPECT_NE(out.find("corrupt block 3"), std::string::npos) << out;
}

// A damaged stretch longer than the reader's search chunk (1 MiB): it
// resynchronises at the first good block after it, and no sooner.
TEST_F(RecordingTest, SalvageResynchronisesAfterAMegabyteOfDamage) {
  make_recording(3000);
  const Layout l = layout(rec_);
  std::string bytes = sf::test::read_file(rec_);
  std::mt19937_64 rng(7);
  for (uint64_t at = l.starts[1]; at < l.starts[9]; ++at) bytes[at] = static_cast<char>(rng());
  ASSERT_GT(l.starts[9] - l.starts[1], 1u << 20);
  const std::string bad = (dir_ / "bad.sfrec").string();
  std::ofstream(bad, std::ios::binary) << bytes;
  sf::rec::Reader r(bad, true);
  sf::rec::BlockData b;
  std::vector<std::vector<uint64_t>> got;
  while (r.next(b) == sf::rec::Reader::Status::kBlock) got.push_back(b.seq);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], l.seqs[0]);
  EXPECT_EQ(got[1], l.seqs[9]);
  ASSERT_EQ(r.damage().size(), 1u);
  EXPECT_NE(r.damage()[0].find("sequence numbers " + std::to_string(l.seqs[1].front()) + ".." +
                               std::to_string(l.seqs[8].back()) + " lost"),
            std::string::npos)
      << r.damage()[0];
  EXPECT_EQ(r.lost_scans(), l.seqs[8].back() - l.seqs[1].front() + 1);
}

// convert a.sfrec a.sfrec destroyed the recording; now OUT may not be IN
// by any name, and a failed conversion leaves OUT untouched.
TEST_F(RecordingTest, ConvertNeverOverwritesItsInput) {
  make_recording(400);
  const std::string before = sf::test::read_file(rec_);
  fs::create_hard_link(rec_, dir_ / "hard.csv");
  fs::create_symlink(rec_, dir_ / "soft.csv");
  for (const fs::path& out : {fs::path(rec_), dir_ / "hard.csv", dir_ / "soft.csv"}) {
    std::string log;
    EXPECT_EQ(cli({"convert", rec_, out.string()}, &log), 2) << out;
    EXPECT_NE(log.find("writing it would destroy that input"), std::string::npos) << log;
  }
  EXPECT_EQ(sf::test::read_file(rec_), before);
}

// A Scan CSV row wider than its header lost the extra values silently.
TEST_F(RecordingTest, ConvertRefusesRowsWiderThanTheHeader) {
  const std::string in = (dir_ / "in.csv").string(), out = (dir_ / "out.sfrec").string();
  std::ofstream(in) << "seq,t,x\n0,0,1\n1,0.001,2,99\n";
  std::string log;
  EXPECT_EQ(cli({"convert", in, out}, &log), 1);
  EXPECT_NE(log.find(in + ":3: more values than the header's 3 columns"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
  std::ofstream(in) << "seq,t,x\n0,0,1\n-1,0.001,2\n";
  EXPECT_EQ(cli({"convert", in, out}, &log), 1);
  EXPECT_NE(log.find(in + ":3: seq: expected a whole number >= 0, found '-1'"), std::string::npos) << log;
}

// A refused recording closes its file: fuzz_recording ran out of file
// descriptors after some thousand refusals.
TEST_F(RecordingTest, RefusedRecordingsLeakNoFileDescriptor) {
  const std::string path = (dir_ / "bad.sfrec").string();
  std::ofstream(path, std::ios::binary) << std::string("SFREC\0\0\2", 8) << "garbage";
  auto open_fds = [] {
    size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator("/proc/self/fd")) ++n;
    return n;
  };
  const size_t before = open_fds();
  for (int i = 0; i < 2000; ++i) EXPECT_THROW(sf::rec::Reader r(path), std::runtime_error);
  EXPECT_LE(open_fds(), before + 1);
}

// rec_ rewritten as version 1 wrote it: magic ...\1, a zero where the
// block header CRC is, each block's CRC and the file header's CRC
// recomputed. Returns its bytes; `l` is rec_'s layout.
std::string as_version1(const std::string& rec, const RecordingTest::Layout& l) {
  std::string b = sf::test::read_file(rec);
  // Rewrite it as version 1 did: magic ...\1, a zero where the block
  // header CRC is, each block's CRC and the file header's CRC recomputed.
  b[7] = 1;
  const uint32_t hcrc = sf::rec::crc32(b.data(), l.header_end - 4);
  std::memcpy(&b[l.header_end - 4], &hcrc, 4);
  for (size_t k = 0; k < l.starts.size(); ++k) {
    const uint64_t at = l.starts[k], end = k + 1 < l.starts.size() ? l.starts[k + 1] : b.size();
    std::memset(&b[at + 12], 0, 4);
    const uint32_t crc = sf::rec::crc32(b.data() + at, end - at - 4);
    std::memcpy(&b[end - 4], &crc, 4);
  }
  return b;
}

// Version 1 recordings (no block header CRC) are still read.
TEST_F(RecordingTest, Version1RecordingsStillRead) {
  make_recording(1000);
  const Layout l = layout(rec_);
  const std::string v1 = (dir_ / "v1.sfrec").string();
  std::ofstream(v1, std::ios::binary) << as_version1(rec_, l);
  const Layout l1 = layout(v1);
  EXPECT_EQ(l1.seqs, l.seqs);
}

// Version 1 has no block header CRC: a damaged scan count made a block run
// past the end of the file, and the reader called that a cut (exit 0,
// every block after it lost). Whole blocks after it make it damage.
TEST_F(RecordingTest, Version1DamagedScanCountIsDamageWhenBlocksFollow) {
  make_recording(2000);
  const Layout l = layout(rec_);
  ASSERT_GE(l.starts.size(), 4u);
  std::string b = as_version1(rec_, l);
  b[l.starts[1] + 4 + 2] = static_cast<char>(b[l.starts[1] + 4 + 2] ^ 0x40);  // n += 2^22 scans
  const std::string bad = (dir_ / "v1bad.sfrec").string();
  std::ofstream(bad, std::ios::binary) << b;
  const std::string why = damage_of(bad);
  EXPECT_NE(why.find("a partial block of"), std::string::npos) << why;
  EXPECT_NE(why.find("yet whole blocks follow: a damaged scan count"), std::string::npos) << why;
  std::string log;
  EXPECT_EQ(cli({"convert", bad, (dir_ / "v1bad.csv").string()}, &log), 1) << log;
  // Salvage reads on at block 2, and says which scans block 1 held.
  sf::rec::Reader r(bad, true);
  sf::rec::BlockData blk;
  std::vector<uint64_t> seqs;
  while (r.next(blk) == sf::rec::Reader::Status::kBlock) seqs.insert(seqs.end(), blk.seq.begin(), blk.seq.end());
  ASSERT_EQ(r.damage().size(), 1u);
  EXPECT_EQ(r.lost_scans(), l.seqs[1].size());
  EXPECT_EQ(seqs.size(), 2000u - l.seqs[1].size());
  // A cut in the last block (nothing whole after it) is still a cut.
  const std::string cut = (dir_ / "v1cut.sfrec").string();
  const std::string whole = as_version1(rec_, l);
  std::ofstream(cut, std::ios::binary) << whole.substr(0, whole.size() - 100);
  sf::rec::Reader c(cut);
  while (c.next(blk) == sf::rec::Reader::Status::kBlock) {
  }
  EXPECT_NE(c.truncation().find("truncated"), std::string::npos);
}

}  // namespace
