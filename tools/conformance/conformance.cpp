// SPDX-License-Identifier: Apache-2.0
// strainflow-conformance: checks a driver plugin against what the engine
// expects of every driver. Run by CTest for each driver in the tree and,
// through the installed CMake package, for drivers built out of tree.
//
//   strainflow-conformance PLUGIN.so --robot ROBOT.yaml [--set KEY=VALUE]... [--silent-ok]
//
// Checks: the file loads (descriptor, ABI); it is a driver; create with the
// given parameters works; an out-of-range or ill-typed value for each of
// its numeric parameters is refused at validation with a message naming
// the key; start -> read -> stop -> start -> read -> stop on one instance;
// sequence numbers strictly increasing and timestamps never decreasing
// within and across blocks; read() returns within its timeout (plus slack)
// even when the board is silent, and stop() promptly. --silent-ok accepts a
// board that produces nothing here (it needs a peer: udp, dds_in).
#include <strainflow/abi.h>
#include <strainflow/testing/harness.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "core/src/engine.hpp"
#include "core/src/loader.hpp"
#include "model/src/robot_files.hpp"

namespace fs = std::filesystem;

namespace {

constexpr const char* kUsage =
    "usage: strainflow-conformance PLUGIN.so --robot ROBOT.yaml [--set KEY=VALUE]... [--silent-ok]\n";

// Each check printed as it is made, and the failures counted.
struct Tally {
  int failures = 0;
  void operator()(bool ok, const std::string& what) {
    std::printf("%s %s\n", ok ? "  ok  " : "  FAIL", what.c_str());
    if (!ok) ++failures;
  }
};

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Args {
  std::string plugin, robot;
  std::vector<std::string> sets;  // KEY=VALUE of the driver's parameters
  bool silent_ok = false;
};

// The driver into a null sink, validated by the real graph loader.
struct Graph {
  std::string text;
  const Args& args;
  std::vector<std::string> sets(const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> s;
    for (const auto& x : args.sets) s.push_back("nodes.board." + x);
    for (const auto& x : extra) s.push_back(x);
    return s;
  }
  sf::GraphPlan load(const std::vector<std::string>& extra = {}) const {
    return sf::load_graph_text(text, "conformance.yaml", sets(extra));
  }
};

// An out-of-range or ill-typed value of each numeric, bool or enum
// parameter is refused at validation, naming the key.
void check_bad_parameters(const sf_plugin_descriptor& d, const Graph& g, Tally& check) {
  for (uint32_t k = 0; k < d.n_params; ++k) {
    const sf_param_desc& p = d.params[k];
    if (p.type != SF_PARAM_INT && p.type != SF_PARAM_DOUBLE && p.type != SF_PARAM_BOOL && p.type != SF_PARAM_ENUM)
      continue;
    const std::string bad = p.type == SF_PARAM_BOOL || p.type == SF_PARAM_ENUM ? "no-such-value" : "not-a-number";
    for (const std::string& value : {bad, (p.flags & SF_PARAM_HAS_RANGE) ? std::to_string(p.max * 2 + 1) : bad}) {
      try {
        g.load({std::string("nodes.board.") + p.name + "=" + value});
        check(false, std::string("refuses ") + p.name + "=" + value);
      } catch (const std::exception& e) {
        check(std::string(e.what()).find(std::string("nodes.board.") + p.name) != std::string::npos,
              std::string("refuses ") + p.name + "=" + value + " naming the key");
      }
    }
  }
}

// The parameters as a YAML map for the harness.
std::string params_yaml(const Args& a) {
  std::string y = "{";
  for (const auto& s : a.sets) {
    const size_t eq = s.find('=');
    y += (y.size() > 1 ? ", " : "") + s.substr(0, eq) + ": " + (eq == std::string::npos ? "" : s.substr(eq + 1));
  }
  return y + "}";
}

// start -> read -> stop, twice, on one instance in the plugin harness:
// sequence numbers increase, timestamps never decrease, read() and stop()
// return promptly.
void check_lifecycle(const Args& a, const std::string& name, Tally& check) {
  sf::testing::Harness h(a.robot, 64, {fs::absolute(a.plugin).parent_path().string()});
  h.add(name, params_yaml(a));
  const sf_plugin_descriptor& d = h.descriptor(0);
  char buf[1024];
  sf_error_sink err{buf, sizeof buf};
  uint64_t scans = 0, bad_seq = 0, bad_t = 0, reads = 0, appends = 0, appended = 0, overfilled = 0;
  double worst_read = 0;
  for (int round = 0; round < 2; ++round) {
    buf[0] = '\0';
    const int rs = d.start(h.instance(0), &err);
    check(rs == SF_OK, std::string(round ? "restarts" : "starts") + (rs == SF_OK ? "" : std::string(": ") + buf));
    if (rs != SF_OK) break;
    bool have = false;
    uint64_t last_seq = 0;
    int64_t last_t = 0;
    for (const double until = now_s() + 1.0; now_s() < until;) {
      const double t0 = now_s();
      // Every other read fills a part of the block, then appends to it as
      // the engine does: read()'s `max` counts from block.n.
      const bool append = (++reads & 1) == 0;
      int rc = h.read(append ? 48 : 64, 50'000'000);
      if (append && rc == SF_OK && h.block().n > 0) {
        sf_block& part = h.block();
        const uint32_t before = part.n;
        buf[0] = '\0';
        // (fewer than the block holds: a driver that took max as a count
        // from the block's start would add nothing)
        // A read may wait and return none (a paced board sleeps to its
        // next scan): try again for up to 300 ms.
        const uint32_t more = std::min<uint32_t>(8, 64 - before);
        for (const double stop = now_s() + 0.3; rc == SF_OK && part.n == before && now_s() < stop;)
          rc = d.read(h.instance(0), &part, more, 50'000'000, &err);
        if (rc < 0) {
          check(false, std::string("read appending to a block: ") + buf);
          break;
        }
        ++appends;
        appended += part.n > before;
        overfilled += part.n > before + more;
      }
      worst_read = std::max(worst_read, now_s() - t0);
      if (rc < 0) {
        check(false, "read: " + h.error());
        break;
      }
      const sf_block& b = h.block();
      for (uint32_t i = 0; i < b.n; ++i) {
        bad_seq += have && b.seq[i] <= last_seq;
        bad_t += have && b.t_ns[i] < last_t;
        have = true;
        last_seq = b.seq[i];
        last_t = b.t_ns[i];
      }
      scans += b.n;
      if (rc == SF_END) break;
    }
    const double s0 = now_s();
    const int rc = d.stop(h.instance(0), &err);
    check(rc == SF_OK && now_s() - s0 < 1.0, std::string(round ? "stops again" : "stops") + " within 1 s");
  }
  check(worst_read < 0.5, "read() returns within its 50 ms timeout (+450 ms slack): worst " +
                              std::to_string(static_cast<int>(worst_read * 1000)) + " ms");
  if (scans == 0)
    check(a.silent_ok, "produces scans (none here" + std::string(a.silent_ok ? ", allowed: --silent-ok)" : ")"));
  else
    check(true, "produces scans: " + std::to_string(scans) + " in two runs");
  if (appends > 0)
    check(appended > 0 && overfilled == 0, "appends to a block that holds scans already, up to `max` more (" +
                                               std::to_string(appended) + " of " + std::to_string(appends) +
                                               " appends added scans, " + std::to_string(overfilled) + " overfilled)");
  check(bad_seq == 0, "sequence numbers strictly increase within a run (" + std::to_string(bad_seq) + " violations)");
  check(bad_t == 0, "timestamps never decrease within a run (" + std::to_string(bad_t) + " violations)");
}

// Through the engine: a run of a few hundred milliseconds stops cleanly.
void check_pipeline(const Graph& g, Tally& check) {
  try {
    sf::GraphPlan p2 = g.load();
    sf::Pipeline pipe(p2);
    pipe.start();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const double s0 = now_s();
    pipe.request_stop();
    pipe.join();
    check(pipe.outcome() != sf::Outcome::kFailed,
          "runs in a pipeline" + (pipe.error().empty() ? "" : ": " + pipe.error()));
    check(now_s() - s0 < 1.0, "a pipeline with it stops within 1 s of the request");
  } catch (const std::exception& e) {
    check(false, std::string("runs in a pipeline: ") + e.what());
  }
}

bool parse_args(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    if (s == "--robot" && i + 1 < argc)
      a.robot = argv[++i];
    else if (s == "--set" && i + 1 < argc)
      a.sets.push_back(argv[++i]);
    else if (s == "--silent-ok")
      a.silent_ok = true;
    else if (a.plugin.empty() && s[0] != '-')
      a.plugin = s;
    else
      return false;
  }
  return !a.plugin.empty() && !a.robot.empty();
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  Args a;
  if (!parse_args(argc, argv, a)) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  std::printf("conformance of %s\n", a.plugin.c_str());
  Tally check;
  std::shared_ptr<sf::PluginLibrary> lib;
  try {
    lib = sf::PluginLibrary::open(fs::absolute(a.plugin).string());
  } catch (const std::exception& e) {
    check(false, std::string("loads: ") + e.what());
    return 1;
  }
  const sf_plugin_descriptor& d = lib->desc();
  check(true, std::string("loads: ") + d.name + " " + d.version + ", ABI " + std::to_string(d.abi_major) + "." +
                  std::to_string(d.abi_minor));
  check(d.kind == SF_KIND_DRIVER, "is a driver");
  if (d.kind != SF_KIND_DRIVER) return 1;
  const Graph g{"robot: " + fs::absolute(a.robot).string() + "\nplugin_path: " +
                    fs::absolute(a.plugin).parent_path().string() + "\nblock_size: 64\nmax_latency_us: 20000\n" +
                    "nodes:\n  board: {plugin: " + d.name + "}\n  out: {plugin: null, input: board}\n",
                a};
  try {
    g.load();
    check(true, "creates with its defaults and the given parameters");
  } catch (const std::exception& e) {
    check(false, std::string("creates: ") + e.what());
    return 1;
  }
  check_bad_parameters(d, g, check);
  try {
    check_lifecycle(a, d.name, check);
  } catch (const std::exception& e) {
    check(false, std::string("runs in the plugin harness: ") + e.what());
  }
  check_pipeline(g, check);
  std::printf("%s: %d failed\n", check.failures ? "FAILED" : "PASSED", check.failures);
  return check.failures ? 1 : 0;
}
