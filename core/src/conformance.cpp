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

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "engine.hpp"
#include "graph.hpp"
#include "loader.hpp"

namespace fs = std::filesystem;

namespace {

constexpr const char* kUsage =
    "usage: strainflow-conformance PLUGIN.so --robot ROBOT.yaml [--set KEY=VALUE]... [--silent-ok]\n";

int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s %s\n", ok ? "  ok  " : "  FAIL", what.c_str());
  if (!ok) ++failures;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::string plugin, robot;
  std::vector<std::string> sets;
  bool silent_ok = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--robot" && i + 1 < argc) robot = argv[++i];
    else if (a == "--set" && i + 1 < argc) sets.push_back(argv[++i]);
    else if (a == "--silent-ok") silent_ok = true;
    else if (plugin.empty()) plugin = a;
    else {
      std::fputs(kUsage, stderr);
      return 2;
    }
  }
  if (plugin.empty() || robot.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  std::printf("conformance of %s\n", plugin.c_str());
  std::shared_ptr<sf::PluginLibrary> lib;
  try {
    lib = sf::PluginLibrary::open(fs::absolute(plugin).string());
  } catch (const std::exception& e) {
    check(false, std::string("loads: ") + e.what());
    return 1;
  }
  const sf_plugin_descriptor& d = lib->desc();
  check(true, std::string("loads: ") + d.name + " " + d.version + ", ABI " + std::to_string(d.abi_major) + "." +
                  std::to_string(d.abi_minor));
  if (d.kind != SF_KIND_DRIVER) {
    check(false, "is a driver");
    return 1;
  }
  check(true, "is a driver");

  // A graph of the driver into a null sink, validated by the real loader.
  const fs::path dir = fs::temp_directory_path() / ("sf_conformance_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string graph = (dir / "g.yaml").string();
  std::ofstream(graph) << "robot: " << fs::absolute(robot).string() << "\nplugin_path: "
                       << fs::absolute(plugin).parent_path().string() << "\nblock_size: 64\nmax_latency_us: 20000\n"
                       << "nodes:\n  board: {plugin: " << d.name << "}\n  out: {plugin: null, input: board}\n";
  auto node_sets = [&](std::vector<std::string> extra) {
    std::vector<std::string> s;
    for (const auto& x : sets) s.push_back("nodes.board." + x);
    for (auto& x : extra) s.push_back(x);
    return s;
  };
  std::unique_ptr<sf::GraphPlan> plan;
  try {
    plan = std::make_unique<sf::GraphPlan>(sf::load_graph(graph, node_sets({})));
    check(true, "creates with its defaults and the given parameters");
  } catch (const std::exception& e) {
    check(false, std::string("creates: ") + e.what());
    fs::remove_all(dir);
    return 1;
  }

  // Bad parameters refused, by key.
  for (uint32_t k = 0; k < d.n_params; ++k) {
    const sf_param_desc& p = d.params[k];
    if (p.type != SF_PARAM_INT && p.type != SF_PARAM_DOUBLE && p.type != SF_PARAM_BOOL && p.type != SF_PARAM_ENUM) continue;
    std::string bad = p.type == SF_PARAM_BOOL || p.type == SF_PARAM_ENUM ? "no-such-value" : "not-a-number";
    for (const std::string& value : {bad, (p.flags & SF_PARAM_HAS_RANGE) ? std::to_string(p.max * 2 + 1) : bad}) {
      if (value.empty()) continue;
      try {
        sf::load_graph(graph, node_sets({std::string("nodes.board.") + p.name + "=" + value}));
        check(false, std::string("refuses ") + p.name + "=" + value);
      } catch (const std::exception& e) {
        check(std::string(e.what()).find(std::string("nodes.board.") + p.name) != std::string::npos,
              std::string("refuses ") + p.name + "=" + value + " naming the key");
      }
    }
  }

  // Lifecycle on one instance, by the ABI directly.
  sf::NodePlan& n = plan->nodes[0];
  sf_instance* inst = n.inst.get();
  const uint32_t stride = static_cast<uint32_t>(sf::column_stride(64));
  std::vector<double> data(plan->column_names.size() * stride);
  std::vector<uint64_t> seq(stride);
  std::vector<int64_t> t(stride);
  std::vector<uint32_t> flags(plan->n_flag_columns * stride);
  char buf[1024];
  sf_error_sink err{buf, sizeof buf};
  uint64_t scans = 0, bad_seq = 0, bad_t = 0;
  double worst_read = 0;
  for (int round = 0; round < 2; ++round) {
    buf[0] = '\0';
    const int rs = d.start(inst, &err);
    check(rs == SF_OK, std::string(round ? "restarts" : "starts") + (rs == SF_OK ? "" : std::string(": ") + buf));
    if (rs != SF_OK) break;
    bool have = false;
    uint64_t last_seq = 0;
    int64_t last_t = 0;
    const double until = now_s() + 1.0;
    while (now_s() < until) {
      sf_block b{0, stride, data.data(), seq.data(), t.data(), flags.data(), {}};
      const double t0 = now_s();
      const int rc = d.read(inst, &b, 64, 50'000'000, &err);
      worst_read = std::max(worst_read, now_s() - t0);
      if (rc < 0) {
        check(false, std::string("read: ") + buf);
        break;
      }
      for (uint32_t i = 0; i < b.n; ++i) {
        if (have && b.seq[i] <= last_seq) ++bad_seq;
        if (have && b.t_ns[i] < last_t) ++bad_t;
        have = true;
        last_seq = b.seq[i];
        last_t = b.t_ns[i];
      }
      scans += b.n;
      if (rc == SF_END) break;
    }
    const double s0 = now_s();
    const int rc = d.stop(inst, &err);
    check(rc == SF_OK && now_s() - s0 < 1.0, std::string(round ? "stops again" : "stops") + " within 1 s");
  }
  check(worst_read < 0.5, "read() returns within its 50 ms timeout (+450 ms slack): worst " +
                              std::to_string(static_cast<int>(worst_read * 1000)) + " ms");
  if (scans == 0)
    check(silent_ok, "produces scans (none here" + std::string(silent_ok ? ", allowed: --silent-ok)" : ")"));
  else
    check(true, "produces scans: " + std::to_string(scans) + " in two runs");
  check(bad_seq == 0, "sequence numbers strictly increase within a run (" + std::to_string(bad_seq) + " violations)");
  check(bad_t == 0, "timestamps never decrease within a run (" + std::to_string(bad_t) + " violations)");

  // And through the engine: a run of a few hundred milliseconds stops cleanly.
  plan.reset();
  try {
    sf::GraphPlan p2 = sf::load_graph(graph, node_sets({}));
    sf::Pipeline pipe(p2);
    pipe.start();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const double s0 = now_s();
    pipe.request_stop();
    pipe.join();
    check(pipe.outcome() != sf::Outcome::kFailed, "runs in a pipeline" + (pipe.error().empty() ? "" : ": " + pipe.error()));
    check(now_s() - s0 < 1.0, "a pipeline with it stops within 1 s of the request");
  } catch (const std::exception& e) {
    check(false, std::string("runs in a pipeline: ") + e.what());
  }
  fs::remove_all(dir);
  std::printf("%s: %d failed\n", failures ? "FAILED" : "PASSED", failures);
  return failures ? 1 : 0;
}
