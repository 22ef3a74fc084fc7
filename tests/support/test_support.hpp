// SPDX-License-Identifier: Apache-2.0
// What several test files share: a per-test temporary folder, reading a
// file (or a CSV) whole, and the default robot with one line of it changed.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf::test {

namespace fs = std::filesystem;

// The default robot: the paper's arm as its URDF and sidecar.
inline const std::string kRobot =
    std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/unlv_three_link_urdf.yaml";
inline const std::string kRobotUrdf =
    std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/unlv_three_link.urdf";
// The same arm in the paper's own older form (its adapter's tests).
inline const std::string kPaperFormRobot =
    std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/unlv_three_link.yaml";

// The default robot's URDF beside a copy of its sidecar in `dir`.
inline void put_robot_urdf(const fs::path& dir) {
  fs::copy_file(kRobotUrdf, dir / fs::path(kRobotUrdf).filename(), fs::copy_options::overwrite_existing);
}
// The default robot (its sidecar and URDF) copied to `path` and beside it.
inline void copy_robot(const std::string& path) {
  fs::copy_file(kRobot, path);
  put_robot_urdf(fs::path(path).parent_path());
}

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A CSV read whole: the header's names and the rows' numbers.
struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<double>> rows;
  size_t col(const std::string& name) const {
    for (size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return i;
    throw std::runtime_error("no column " + name);
  }
  double at(size_t r, const std::string& name) const { return rows.at(r).at(col(name)); }
};

inline Table read_table(const fs::path& path) {
  Table t;
  std::stringstream ss(read_file(path));
  std::string line;
  std::getline(ss, line);
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');) t.head.push_back(h);
  while (std::getline(ss, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) v.push_back(std::strtod(x.c_str(), nullptr));
    t.rows.push_back(v);
  }
  return t;
}

// Starts `exe args...` with stdout and stderr into `log`; returns its pid.
inline pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const std::string& log,
                   const std::string& stdout_file = "") {
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* f = std::fopen(log.c_str(), "w");
    FILE* o = stdout_file.empty() ? f : std::fopen(stdout_file.c_str(), "w");
    dup2(fileno(o), 1);
    dup2(fileno(f), 2);
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// Waits for pid; its exit code, or 128 + the signal that ended it.
inline int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// A fresh folder per test, removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sf_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() +
                                        "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // strainflow ARGS...: its exit code (128+N for a signal), and what it
  // printed (stdout and stderr) in `out`.
  int cli(const std::vector<std::string>& args, std::string* out = nullptr) {
    const std::string log = (dir_ / "cli.log").string();
    const int rc = wait_exit(spawn(STRAINFLOW_CLI, args, log));
    if (out) *out = read_file(log);
    return rc;
  }

  // A graph on the default robot (or `robot`) with the test plugins on its
  // path: line 1 is robot:, line 2 plugin_path:, the body starts on line 3.
  static std::string graph_text(const std::string& body, const std::string& robot = kRobot) {
    return "robot: " + robot + "\nplugin_path: " + STRAINFLOW_TEST_PLUGIN_DIR + "\n" + body;
  }
  // The same written to g.yaml in the test's folder (for the CLI).
  std::string write_graph(const std::string& body, const std::string& robot = kRobot) {
    const std::string path = (dir_ / "g.yaml").string();
    std::ofstream(path) << graph_text(body, robot);
    return path;
  }

  // The default robot (or `base`) with `from` replaced by `to`; `line`
  // gets the line number `from` was on.
  std::string write_robot(const std::string& from, const std::string& to, int* line = nullptr,
                          const std::string& base = kRobot) {
    std::string text = read_file(base);
    const size_t at = text.find(from);
    if (at == std::string::npos) throw std::logic_error("robot file has no '" + from + "'");
    if (line) {
      *line = 1;
      for (size_t i = 0; i < at; ++i) *line += text[i] == '\n';
    }
    text.replace(at, from.size(), to);
    const std::string path = (dir_ / "robot.yaml").string();
    std::ofstream(path) << text;
    put_robot_urdf(dir_);
    return path;
  }

  fs::path dir_;
};

}  // namespace sf::test
