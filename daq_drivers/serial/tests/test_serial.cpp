// SPDX-License-Identifier: Apache-2.0
// The serial driver against serial_board, a board emulator on a
// pseudo-terminal, through `strainflow run`: every scan arrives in order
// with its values; each fault the board injects (lines that do not
// parse, frames with a damaged byte, counter jumps, a hang-up and a new
// port behind the same name, a drifting clock) is counted exactly in the
// driver's counters in --stats-json, and the sinks count the lost scans
// as the board's gaps. Hostile settings are refused naming the key.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <strainflow/testing/harness.hpp>

#include <fcntl.h>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/support/test_support.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kPlanar = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/planar_two_link.yaml";

// The value the board sends in channel c of the scan whose counter is k
// (serial_board.cpp's value()).
double board_value(uint64_t k, long c) {
  return static_cast<double>((k * 131 + static_cast<uint64_t>(c) * 7919) % 2000001) - 1e6;
}

// The number after `key` in `text` (a JSON key with its quotes and colon).
double number_after(const std::string& text, const std::string& key) {
  const size_t at = text.find(key);
  if (at == std::string::npos) return -1e300;
  return std::strtod(text.c_str() + at + key.size(), nullptr);
}

class SerialTest : public sf::test::TempDirTest {
 protected:
  struct Run {
    int rc = -1;
    std::string log, board, stats;
    sf::test::Table csv;
  };
  // The board with `board_args`, the graph's driver with `driver` (YAML
  // map entries after `device`), a csv sink of every channel; the run
  // lasts `seconds`.
  Run run(const std::vector<std::string>& board_args, const std::string& driver, double seconds,
          const std::string& robot = sf::test::kRobot) {
    Run r;
    const std::string link = (dir_ / "board.tty").string(), csv = (dir_ / "out.csv").string(),
                      stats = (dir_ / "stats.json").string(), g = (dir_ / "g.yaml").string();
    std::vector<std::string> args = {"--link", link};
    args.insert(args.end(), board_args.begin(), board_args.end());
    const pid_t board = sf::test::spawn(SERIAL_BOARD, args, (dir_ / "board.log").string());
    for (int i = 0; i < 400 && !fs::is_symlink(link); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::ofstream(g) << "robot: " << robot << "\nblock_size: 64\nnodes:\n  acquire: {plugin: serial, device: " << link
                     << (driver.empty() ? "" : ", ") << driver
                     << "}\n  csv: {plugin: csv, input: acquire, format: scan, path: " << csv << "}\n";
    r.rc = cli({"run", g, "--quiet", "--duration", std::to_string(seconds), "--stats-json", stats}, &r.log);
    ::kill(board, SIGTERM);
    sf::test::wait_exit(board);
    r.board = sf::test::read_file(dir_ / "board.log");
    if (fs::exists(stats)) r.stats = sf::test::read_file(stats);
    if (fs::exists(csv) && r.rc == 0) r.csv = sf::test::read_table(csv);
    return r;
  }
  // A counter of the driver's in --stats-json.
  static double counter(const Run& r, const std::string& name) {
    const size_t at = r.stats.find("\"counters\": {");
    return number_after(r.stats.substr(at == std::string::npos ? 0 : at), "\"" + name + "\": ");
  }
  static double sink_gaps(const Run& r) {
    return number_after(r.stats.substr(r.stats.find("\"name\": \"csv\"")), "\"gap_scans\": ");
  }
  // The board's own account: "... crc errors C, ..."
  static long board_said(const Run& r, const std::string& what) {
    return static_cast<long>(number_after(r.board, what + " "));
  }
};

// Every row in order, one a counter value, its channels the board's values
// times `scale` plus `offset`; returns how many rows were wrong.
long wrong_rows(const sf::test::Table& t, size_t first_value_col, long channels, double scale, double offset) {
  long bad = 0;
  double last = -1;
  const size_t seq_col = 0;
  for (const auto& row : t.rows) {
    const double seq = row[seq_col];
    if (seq <= last) ++bad;
    last = seq;
    for (long c = 0; c < channels; ++c)
      if (row[first_value_col + static_cast<size_t>(c)] !=
          board_value(static_cast<uint64_t>(seq), c) * scale + offset) {
        ++bad;
        break;
      }
  }
  return bad;
}

// The robot's scan channels after t: what the board sends by default.
long default_columns(const std::string& robot) {
  sf::testing::Harness h(robot, 64);
  h.add("serial", "{device: /dev/null}");
  return static_cast<long>(h.outputs(0).size()) - 1;
}

TEST_F(SerialTest, BinaryAt10kHzOf56ChannelsCountsCrcErrorsAndJumpsExactly) {
  const long cols = 56;
  std::string channels;
  for (long c = 0; c < cols; ++c) channels += (c ? ", " : "") + std::string("ch") + std::to_string(c);
  const Run r = run({"--format", "binary", "--channels", std::to_string(cols), "--rate", "10000", "--scans", "25000",
                     "--crc-errors", "7", "--jumps", "5", "--jump-len", "3", "--counter-start", "4294960000"},
                    "format: binary, channels: [" + channels + "]", 4.5);
  ASSERT_EQ(r.rc, 0) << r.log;
  EXPECT_EQ(board_said(r, "crc errors"), 7) << r.board;
  EXPECT_EQ(counter(r, "frames_bad_crc"), 7) << r.stats;
  EXPECT_EQ(counter(r, "frames_malformed"), 0) << r.stats;
  // A damaged frame's scan is lost too: its neighbours' counters jump by 2.
  EXPECT_EQ(counter(r, "counter_jumps"), 5 + 7) << r.stats;
  EXPECT_EQ(counter(r, "scans_lost"), 5 * 3 + 7) << r.stats;
  EXPECT_EQ(sink_gaps(r), 5 * 3 + 7) << r.stats;
  EXPECT_EQ(counter(r, "disconnects"), 0);
  ASSERT_EQ(static_cast<long>(r.csv.rows.size()), 25000 - 7) << r.log;
  // The counter started 7296 below 2^32 and wrapped: the sequence numbers go on.
  EXPECT_EQ(r.csv.rows.front()[0], 4294960000.0);
  EXPECT_EQ(r.csv.rows.back()[0], 4294960000.0 + 25000 + 15 - 1);
  // value(k, c) for k modulo 2^32: the board's counter is 32 bits.
  long bad = 0;
  for (const auto& row : r.csv.rows) {
    const auto k = static_cast<uint64_t>(row[0]) % 4294967296ull;
    for (long c = 0; c < cols; ++c)
      if (row[2 + static_cast<size_t>(c)] != board_value(k, c)) ++bad;
  }
  EXPECT_EQ(bad, 0);
}

TEST_F(SerialTest, TextAt1kHzOf24ChannelsWithAHeaderScalesAndCountsBadLines) {
  std::string names, channels;
  for (int c = 23; c >= 0; --c) names += (names.empty() ? "" : ",") + std::string("ch") + std::to_string(c);
  for (int c = 0; c < 24; ++c) channels += (c ? ", " : "") + std::string("ch") + std::to_string(c);
  // The header names the columns in reverse: the driver maps by name. The
  // board sends value(k, col) in column col, i.e. channel chN holds value(k, 23 - N).
  const Run r =
      run({"--format", "text", "--channels", "24", "--rate", "1000", "--scans", "2000", "--bad-lines", "9", "--names",
           names, "--counter"},
          "channels: [n, " + channels + "], counter_column: n, scale: 2.5e-9, column_offset: {ch0: 1.0}", 3.5, kPlanar);
  ASSERT_EQ(r.rc, 0) << r.log;
  EXPECT_EQ(board_said(r, "bad lines"), 9) << r.board;
  EXPECT_EQ(counter(r, "lines_bad"), 9) << r.stats;
  EXPECT_EQ(counter(r, "headers"), 1) << r.stats;
  EXPECT_EQ(counter(r, "lines"), 2000 + 9) << r.stats;
  EXPECT_EQ(counter(r, "scans_lost"), 0) << r.stats;
  ASSERT_EQ(r.csv.rows.size(), 2000u) << r.log;
  long bad = 0;
  for (size_t i = 0; i < r.csv.rows.size(); ++i) {
    const auto& row = r.csv.rows[i];
    if (row[0] != static_cast<double>(i)) ++bad;  // the counter column numbers the scans
    for (int ch = 0; ch < 24; ++ch) {
      const double want = board_value(i, 23 - ch) * 2.5e-9 + (ch == 0 ? 1.0 : 0.0);
      if (std::fabs(row[2 + static_cast<size_t>(ch)] - want) > 1e-15) ++bad;
    }
  }
  EXPECT_EQ(bad, 0);
}

TEST_F(SerialTest, AHangUpIsReopenedAndEveryScanIsDeliveredOrCountedLost) {
  const Run r = run({"--format", "binary", "--channels", "8", "--rate", "2000", "--scans", "4000", "--hangup-at",
                     "1500", "--hangup-ms", "300", "--sample", "int32"},
                    "format: binary, channels: [a, b, c, d, e, f, g, h]", 4.5, kPlanar);
  ASSERT_EQ(r.rc, 0) << r.log;
  EXPECT_EQ(counter(r, "disconnects"), 1) << r.stats << r.log;
  EXPECT_EQ(counter(r, "reopens"), 1) << r.stats;
  EXPECT_GE(counter(r, "disconnected_s"), 0.3) << r.stats;
  const long away = board_said(r, "lost");
  ASSERT_GT(away, 500) << r.board;  // 300 ms at 2 kHz, and the driver's back-off
  // Scans in flight when the port closed are lost too: counted by the counter.
  const double lost = counter(r, "scans_lost");
  EXPECT_GE(lost, away);
  EXPECT_EQ(static_cast<double>(r.csv.rows.size()) + lost, 4000.0 + static_cast<double>(away)) << r.board << r.stats;
  EXPECT_EQ(sink_gaps(r), lost);
  EXPECT_EQ(wrong_rows(r.csv, 2, 8, 1, 0), 0);
}

TEST_F(SerialTest, TheBoardsClockDriftIsMeasured) {
  const Run r =
      run({"--format", "binary", "--channels", "2", "--rate", "2000", "--scans", "9000", "--drift-ppm", "800"},
          "format: binary, channels: [a, b]", 5.5, kPlanar);
  ASSERT_EQ(r.rc, 0) << r.log;
  EXPECT_NEAR(counter(r, "clock_drift_ppm"), 800, 150) << r.stats;
  // t: the board's time placed on the host's. From scan 2000 to the last
  // the board's own clock counts 3.4995 s * 1.0008 (2.8 ms too many); the
  // host's, which paced the board, 3.4995 s.
  ASSERT_EQ(r.csv.rows.size(), 9000u);
  EXPECT_NEAR(r.csv.rows.back()[1] - r.csv.rows[2000][1], 6999 / 2000.0, 0.5e-3);
}

TEST_F(SerialTest, GarbageAtTheWrongBaudRateIsCountedNeverFatal) {
  // What a UART at the wrong rate delivers: bytes that make no lines, or
  // lines that do not parse; then the board at the right rate.
  const Run r = run({"--format", "text", "--channels", "3", "--rate", "500", "--scans", "400", "--bad-lines", "40",
                     "--noise", "20000"},
                    "channels: [a, b, c], header: none", 2.5, kPlanar);
  ASSERT_EQ(r.rc, 0) << r.log;
  const long noise = board_said(r, "noise lines");
  ASSERT_GT(noise, 20) << r.board;
  EXPECT_EQ(counter(r, "lines_bad"), 40 + noise) << r.stats << r.board;
  EXPECT_EQ(r.csv.rows.size(), 400u);
  EXPECT_EQ(wrong_rows(r.csv, 2, 3, 1, 0), 0);
}

TEST_F(SerialTest, ABinaryStreamOfRandomBytesIsCountedMalformed) {
  // Random bytes on the port (a text board read as binary, or noise).
  const Run r = run({"--format", "text", "--channels", "3", "--rate", "1000", "--scans", "1500"},
                    "format: binary, channels: [a, b, c]", 2, kPlanar);
  ASSERT_EQ(r.rc, 0) << r.log;
  EXPECT_EQ(r.csv.rows.size(), 0u);
  EXPECT_GT(counter(r, "frames_malformed"), 0) << r.stats;
}

TEST_F(SerialTest, HostileSettingsAreRefusedNamingTheKey) {
  const std::string g = (dir_ / "h.yaml").string();
  auto validate = [&](const std::string& driver, std::string* log) {
    std::ofstream(g) << "robot: " << kPlanar << "\nnodes:\n  acquire: {plugin: serial, " << driver
                     << "}\n  out: {plugin: null, input: acquire}\n";
    return cli({"validate", g}, log);
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"device: /dev/ttyACM0, baud: 12345", "baud"},
      {"device: /dev/ttyACM0, baud: 1e12", "baud"},
      {"device: /dev/ttyACM0, framing: 9N1", "framing"},
      {"device: '', channels: [a]", "device"},
      {"device: /dev/ttyACM0, channels: [a, a]", "channels"},
      {"device: /dev/ttyACM0, channels: [t, a]", "channels"},
      {"device: /dev/ttyACM0, channels: [a], column_scale: {b: 2}", "column_scale.b"},
      {"device: /dev/ttyACM0, channels: [a], column_scale: {a: banana}", "column_scale.a"},
      {"device: /dev/ttyACM0, channels: [a], column_offset: {a: 1e300}", "column_offset.a"},
      {"device: /dev/ttyACM0, channels: [a], counter_column: n", "counter_column"},
      {"device: /dev/ttyACM0, format: binary, channels: [n, a], counter_column: n", "counter_column"},
  };
  for (const auto& [driver, key] : cases) {
    std::string log;
    EXPECT_EQ(validate(driver, &log), 2) << driver << "\n" << log;
    EXPECT_NE(log.find(key), std::string::npos) << driver << "\n" << log;
  }
}

TEST_F(SerialTest, APortThatIsMissingOrHeldIsRefusedNamingIt) {
  const std::string g = (dir_ / "m.yaml").string();
  std::ofstream(g) << "robot: " << kPlanar << "\nnodes:\n  acquire: {plugin: serial, device: " << (dir_ / "none")
                   << ", channels: [a]}\n  out: {plugin: null, input: acquire}\n";
  std::string log;
  EXPECT_EQ(cli({"run", g, "--duration", "1"}, &log), 1) << log;
  EXPECT_NE(log.find((dir_ / "none").string() + ": No such file"), std::string::npos) << log;
  // Held: another process has the port open with its lock (as pyserial's exclusive=True).
  const std::string link = (dir_ / "held.tty").string();
  const pid_t board = sf::test::spawn(SERIAL_BOARD, {"--link", link, "--scans", "0"}, (dir_ / "board.log").string());
  for (int i = 0; i < 400 && !fs::is_symlink(link); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const int fd = ::open(link.c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  std::ofstream(g) << "robot: " << kPlanar << "\nnodes:\n  acquire: {plugin: serial, device: " << link
                   << ", channels: [a]}\n  out: {plugin: null, input: acquire}\n";
  EXPECT_EQ(cli({"run", g, "--duration", "1"}, &log), 1) << log;
  EXPECT_NE(log.find("held by another process (pid " + std::to_string(::getpid())), std::string::npos) << log;
  ::close(fd);
  ::kill(board, SIGTERM);
  sf::test::wait_exit(board);
}

TEST_F(SerialTest, TheDefaultColumnsAreTheRobotsScanAfterT) {
  // The paper's arm: t, its joints and actuators, two links' 12 gages and 6 rosette elements.
  EXPECT_EQ(default_columns(sf::test::kRobot), 41);
  // The planar arm: two joints and two links of 18 strains.
  EXPECT_EQ(default_columns(kPlanar), 2 + 2 * 18);
}

TEST_F(SerialTest, AHeaderThatLacksAChannelEndsTheRunNamingIt) {
  const Run r = run({"--format", "text", "--channels", "2", "--rate", "500", "--scans", "200", "--names", "a,x"},
                    "channels: [a, b]", 2, kPlanar);
  EXPECT_EQ(r.rc, 1) << r.log;
  EXPECT_NE(r.log.find("header line names no column 'b' (header: a,x"), std::string::npos) << r.log;
}

}  // namespace
