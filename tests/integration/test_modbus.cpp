// SPDX-License-Identifier: Apache-2.0
// The modbus driver against a libmodbus server started by the test on
// loopback, restarted in the middle: values arrive scaled as mapped, the
// driver reconnects, and the polls lost while the server was down show as
// gaps in the sequence numbers.
#include <gtest/gtest.h>
#include <modbus/modbus.h>
#include <sys/select.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>

#include <strainflow/plugin.hpp>

#include "tests/support/test_support.hpp"

namespace {

const std::string kCli = STRAINFLOW_CLI;
constexpr int kRegs = 41;  // the default robot's scan minus t

// A Modbus-TCP module: holding register k holds (k + 1) * 10.
class Server {
 public:
  explicit Server(int port) : port_(port) {
    map_ = modbus_mapping_new(0, 0, kRegs, 0);
    for (int k = 0; k < kRegs; ++k) map_->tab_registers[k] = static_cast<uint16_t>((k + 1) * 10);
  }
  ~Server() {
    stop();
    modbus_mapping_free(map_);
  }
  void start() {
    stop_ = false;
    th_ = std::thread([this] { run(); });
  }
  void stop() {
    stop_ = true;
    if (th_.joinable()) th_.join();
  }

 private:
  void run() {
    modbus_t* ctx = modbus_new_tcp("127.0.0.1", port_);
    int listener = modbus_tcp_listen(ctx, 1);
    ASSERT_GE(listener, 0) << modbus_strerror(errno);
    modbus_set_indication_timeout(ctx, 0, 50'000);
    uint8_t query[MODBUS_TCP_MAX_ADU_LENGTH];
    while (!stop_) {
      fd_set rd;
      FD_ZERO(&rd);
      FD_SET(listener, &rd);
      timeval tv{0, 50'000};
      if (select(listener + 1, &rd, nullptr, nullptr, &tv) <= 0) continue;
      int s = listener;
      if (modbus_tcp_accept(ctx, &s) < 0) continue;
      while (!stop_) {
        const int rc = modbus_receive(ctx, query);
        if (rc > 0) {
          modbus_reply(ctx, query, rc, map_);
        } else if (rc == -1 && errno != ETIMEDOUT) {
          break;  // the client went away
        }
      }
      modbus_close(ctx);  // the accepted connection
    }
    ::close(listener);
    modbus_free(ctx);
  }
  int port_;
  modbus_mapping_t* map_;
  std::thread th_;
  std::atomic<bool> stop_{false};
};

class ModbusTest : public sf::test::TempDirTest {};

TEST_F(ModbusTest, PollsScalesAndReconnectsThroughAServerRestart) {
  const int port = 30000 + ::getpid() % 20000;
  Server server(port);
  server.start();
  const std::string csv = (dir_ / "mb.csv").string(), g = (dir_ / "mb.yaml").string(), log = (dir_ / "mb.log").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nblock_size: 10\nmax_latency_us: 20000\nnodes:\n"
                   << "  acquire: {plugin: modbus, port: " << port << ", rate_hz: 200, scale: 0.5, offset: 1}\n"
                   << "  csv: {plugin: csv, input: acquire, format: scan, path: " << csv << "}\n";
  const pid_t run = sf::test::spawn(kCli, {"run", g, "--quiet", "--duration", "3"}, log);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  server.stop();  // the module drops the connection and is gone for a while
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  server.start();
  EXPECT_EQ(sf::test::wait_exit(run), 0) << sf::test::read_file(log);
  server.stop();
  const std::string out = sf::test::read_file(log);
  EXPECT_NE(out.find("reconnects"), std::string::npos) << out;
  EXPECT_EQ(out.find(", 0 reconnects"), std::string::npos) << out;
  std::stringstream ss(sf::test::read_file(csv));
  std::string line;
  std::getline(ss, line);
  long long rows = 0, last = -1, gaps = 0, bad = 0, after_restart = 0;
  while (std::getline(ss, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) v.push_back(std::stod(x));
    const long long seq = static_cast<long long>(v[0]);
    if (last >= 0 && seq != last + 1) ++gaps;
    if (gaps > 0) ++after_restart;
    last = seq;
    // columns: seq, t, then channel k = register k: (k + 1) * 10 * 0.5 + 1
    for (size_t k = 0; k + 2 < v.size(); ++k)
      if (v[k + 2] != (k + 1) * 10 * 0.5 + 1) ++bad;
    ++rows;
  }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(rows, 200);
  EXPECT_GE(gaps, 1) << "the polls lost during the restart leave a gap";
  EXPECT_GT(after_restart, 100) << "scans arrive again after the restart";
}

TEST_F(ModbusTest, AModulesOwnChannelNamesFromAnyRegister) {
  // Three channels of the module's own naming from register 5 on, renamed
  // by nothing: the scan carries them as the module calls them.
  const int port = 30000 + (::getpid() + 7) % 20000;
  Server server(port);
  server.start();
  const std::string csv = (dir_ / "mb.csv").string(), g = (dir_ / "mb.yaml").string(), log = (dir_ / "mb.log").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nblock_size: 5\nnodes:\n"
                   << "  acquire: {plugin: modbus, port: " << port
                   << ", rate_hz: 500, first_register: 5, channels: [AI0, AI1, AI2]}\n"
                   << "  csv: {plugin: csv, input: acquire, format: scan, path: " << csv << "}\n";
  EXPECT_EQ(sf::test::wait_exit(sf::test::spawn(kCli, {"run", g, "--quiet", "--scans", "20"}, log)), 0)
      << sf::test::read_file(log);
  server.stop();
  std::stringstream ss(sf::test::read_file(csv));
  std::string line;
  std::getline(ss, line);
  EXPECT_EQ(line, "seq,t,AI0,AI1,AI2");
  int rows = 0;
  while (std::getline(ss, line)) {
    const auto v = sf::split_nonempty(line);
    ASSERT_EQ(v.size(), 5u);
    // register 5 + k holds (5 + k + 1) * 10, scaled by the default 1e-6
    for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(std::stod(v[2 + k]), (6 + k) * 10 * 1e-6) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 20);
  // 't' is the driver's own: a module channel of that name is refused.
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n"
                   << "  acquire: {plugin: modbus, port: " << port << ", channels: [t, AI0]}\n"
                   << "  csv: {plugin: csv, input: acquire, format: scan, path: " << csv << "}\n";
  EXPECT_EQ(sf::test::wait_exit(sf::test::spawn(kCli, {"validate", g}, log)), 2);
  EXPECT_NE(
      sf::test::read_file(log).find("channels: plugin 'modbus': 't' appears twice (the driver writes 't' itself)"),
      std::string::npos)
      << sf::test::read_file(log);
}

}  // namespace
