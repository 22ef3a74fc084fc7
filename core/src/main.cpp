// strainflow command line: run, validate, plugins.
#include <strainflow/version.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "convert.hpp"
#include "udp_send.hpp"
#include "dds_tools.hpp"
#include "engine.hpp"
#include "graph.hpp"
#include "loader.hpp"

namespace {

// Exit codes: say how a run ended.
constexpr int kExitCompleted = 0;  // the driver ended (end of data, --scans, --duration)
constexpr int kExitFailed = 1;     // a node failed while running
constexpr int kExitUsage = 2;      // bad command line, graph or plugin: nothing ran
constexpr int kExitSignal = 128;   // + signal number, after a clean drain

volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) {
  if (g_signal) {
    // A second signal: the user insists. Leave without draining.
    const char msg[] = "\nstrainflow: second signal, exiting without drain\n";
    (void)!write(2, msg, sizeof msg - 1);
    _exit(kExitSignal + sig);
  }
  g_signal = sig;
}

void usage(std::FILE* f) {
  std::fprintf(f,
               "usage:\n"
               "  strainflow run GRAPH [--set KEY=VALUE]... [--duration S] [--scans N]\n"
               "                       [--stats-json FILE] [--stats-dds NAME] [--quiet]\n"
               "  strainflow validate GRAPH [--set KEY=VALUE]...\n"
               "  strainflow plugins [NAME]\n"
               "  strainflow echo TOPIC [--robot ID] [--csv] [--count N] [--timeout S] [--domain D]\n"
               "                  [--partition P] [--profile sensor|reliable]   (TOPIC: state, tips, raw, stats)\n"
               "  strainflow monitor [--domain D] [--timeout S]\n"
               "  strainflow convert IN OUT   (.sfrec recording <-> Scan CSV)\n"
               "  strainflow udp-send [--port P] [--packets N] [--loss p] [--dup p] [--reorder p] [--garbage p] ...\n"
               "  strainflow --version\n"
               "\n"
               "KEY is a dotted path into the graph, e.g. nodes.acquire.rate_hz=5000.\n"
               "Plugins are searched in the graph's plugin_path, $STRAINFLOW_PLUGIN_PATH,\n"
               "then the build's and the install's plugin folders.\n"
               "Exit: 0 completed, 1 a node failed, 2 bad input, 128+N stopped by signal N.\n");
}

struct Args {
  std::string graph;
  std::vector<std::string> sets;
  double duration = 0;
  unsigned long long scans = 0;
  std::string stats_json;
  std::string stats_dds;  // publish statistics on DDS under this pipeline name
  bool quiet = false;
};

bool parse_args(int argc, char** argv, int from, Args& a, std::string& err) {
  for (int i = from; i < argc; ++i) {
    std::string s = argv[i];
    auto value = [&](const char* opt) -> const char* {
      if (i + 1 >= argc) {
        err = std::string(opt) + " needs a value";
        return nullptr;
      }
      return argv[++i];
    };
    if (s == "--set") {
      const char* v = value("--set");
      if (!v) return false;
      a.sets.push_back(v);
    } else if (s.rfind("--set=", 0) == 0) {
      a.sets.push_back(s.substr(6));
    } else if (s == "--duration") {
      const char* v = value("--duration");
      if (!v) return false;
      char* end = nullptr;
      a.duration = std::strtod(v, &end);
      if (*end || a.duration <= 0) {
        err = std::string("--duration: expected seconds > 0, found '") + v + "'";
        return false;
      }
    } else if (s == "--scans") {
      const char* v = value("--scans");
      if (!v) return false;
      char* end = nullptr;
      a.scans = std::strtoull(v, &end, 10);
      if (*end || a.scans == 0) {
        err = std::string("--scans: expected a count > 0, found '") + v + "'";
        return false;
      }
    } else if (s == "--stats-json") {
      const char* v = value("--stats-json");
      if (!v) return false;
      a.stats_json = v;
    } else if (s == "--stats-dds") {
      const char* v = value("--stats-dds");
      if (!v) return false;
      a.stats_dds = v;
    } else if (s == "--quiet" || s == "-q") {
      a.quiet = true;
    } else if (!s.empty() && s[0] == '-') {
      err = "unknown option '" + s + "'";
      return false;
    } else if (a.graph.empty()) {
      a.graph = s;
    } else {
      err = "unexpected argument '" + s + "'";
      return false;
    }
  }
  if (a.graph.empty()) {
    err = "missing GRAPH";
    return false;
  }
  return true;
}

int cmd_plugins(int argc, char** argv) {
  sf::PluginRegistry reg;
  if (argc >= 3) {
    const std::string name = argv[2];
    std::shared_ptr<sf::PluginLibrary> lib;
    try {
      lib = reg.find(name);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "strainflow: %s\n", e.what());
      return kExitUsage;
    }
    const sf_plugin_descriptor& d = lib->desc();
    std::printf("%s %s (%s, %s)\n  %s\n  file: %s\n  ABI %u.%u\n\nparameters:\n", d.name, d.version, sf::kind_name(d.kind),
                d.role, d.description, lib->path().c_str(), d.abi_major, d.abi_minor);
    for (uint32_t i = 0; i < d.n_params; ++i) {
      const sf_param_desc& p = d.params[i];
      std::string range;
      if (p.flags & SF_PARAM_HAS_RANGE) {
        char b[96];
        std::snprintf(b, sizeof b, "[%g, %g]%s", p.min, p.max, (p.flags & SF_PARAM_ALLOW_MAX) ? " or max" : "");
        range = b;
      }
      std::printf("  %-16s %-24s %-6s default %-12s %s\n      %s\n", p.name, sf::param_type_name(p).c_str(),
                  p.unit && *p.unit ? p.unit : "-", p.default_value ? p.default_value : "(required)", range.c_str(),
                  p.doc ? p.doc : "");
    }
    return 0;
  }
  std::printf("search path:\n");
  for (const auto& p : reg.search_path()) std::printf("  %s\n", p.c_str());
  std::printf("\n%-12s %-8s %-11s %-8s %s\n", "name", "kind", "role", "version", "description");
  int bad = 0;
  for (const auto& f : reg.discover()) {
    if (f.lib) {
      const auto& d = f.lib->desc();
      std::printf("%-12s %-8s %-11s %-8s %s\n", d.name, sf::kind_name(d.kind), d.role, d.version, d.description);
    } else {
      ++bad;
      std::printf("%-12s refused: %s\n", f.file.c_str(), f.error.c_str());
    }
  }
  return bad ? kExitUsage : 0;
}

int cmd_validate(const Args& a) {
  try {
    sf::GraphPlan plan = sf::load_graph(a.graph, a.sets);
    std::printf("%s: ok: %zu nodes, %zu channels, block %u scans, pool %zu blocks\n", a.graph.c_str(), plan.nodes.size(),
                plan.column_names.size(), plan.block_size, plan.pool_blocks);
    for (const auto& n : plan.nodes)
      std::printf("  %-12s %-10s %-7s %s%s\n", n.name.c_str(), n.plugin.c_str(), sf::kind_name(n.kind),
                  n.input >= 0 ? ("<- " + plan.nodes[n.input].name).c_str() : "",
                  n.in_policy == sf::EdgePolicy::kDrop ? " (drop)" : "");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitUsage;
  }
}

int cmd_run(const Args& a) {
  std::unique_ptr<sf::GraphPlan> plan;
  try {
    plan = std::make_unique<sf::GraphPlan>(sf::load_graph(a.graph, a.sets));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitUsage;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  sf::RunLimits limits;
  limits.max_scans = a.scans;
  sf::Pipeline pipe(*plan, limits);
  try {
    pipe.start();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitFailed;
  }
  std::unique_ptr<sf::StatsPublisher> stats_pub;
  if (!a.stats_dds.empty()) {
    try {
      stats_pub = std::make_unique<sf::StatsPublisher>(a.stats_dds, 0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "strainflow: --stats-dds: %s\n", e.what());
      pipe.request_stop();
      pipe.join();
      return kExitUsage;
    }
  }
  int64_t last_pub = 0;
  const bool tty = !a.quiet && isatty(2);
  const int64_t t0 = sf::now_ns();
  int64_t last_t = t0;
  uint64_t last_scans = 0;
  double rate = 0;
  int64_t last_print = 0;
  bool stop_sent = false;
  while (!pipe.finished()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const int64_t now = sf::now_ns();
    if (!stop_sent && (g_signal || (a.duration > 0 && now - t0 >= static_cast<int64_t>(a.duration * 1e9)))) {
      pipe.request_stop();
      stop_sent = true;
    }
    if (stats_pub && now - last_pub >= 500'000'000) {
      stats_pub->publish(pipe.snapshot());
      last_pub = now;
    }
    if (tty && now - last_print >= 250'000'000) {
      const uint64_t s = pipe.driver_scans();
      if (now > last_t) rate = (s - last_scans) / ((now - last_t) / 1e9);
      last_t = now;
      last_scans = s;
      last_print = now;
      std::fprintf(stderr, "\r\033[K%s", sf::format_status_line(pipe.snapshot(), rate).c_str());
      std::fflush(stderr);
    }
  }
  pipe.join();
  if (stats_pub) stats_pub->publish(pipe.snapshot());
  if (tty) std::fprintf(stderr, "\r\033[K");
  const sf::RunSnapshot snap = pipe.snapshot();
  std::string outcome;
  int code = kExitCompleted;
  switch (pipe.outcome()) {
    case sf::Outcome::kFailed:
      outcome = "failed";
      code = kExitFailed;
      break;
    case sf::Outcome::kCompleted: outcome = "completed"; break;
    default:
      if (g_signal) {
        outcome = std::string("stopped by ") + (g_signal == SIGINT ? "SIGINT" : g_signal == SIGTERM ? "SIGTERM" : "signal");
        code = kExitSignal + g_signal;
      } else {
        outcome = "completed";  // --duration
      }
  }
  if (!a.quiet) std::printf("%s", sf::format_summary(snap).c_str());
  if (!a.stats_json.empty()) {
    std::ofstream f(a.stats_json);
    f << sf::to_json(snap, outcome, a.graph);
    if (!f) std::fprintf(stderr, "strainflow: cannot write %s\n", a.stats_json.c_str());
  }
  if (code == kExitFailed) std::fprintf(stderr, "strainflow: %s\n", pipe.error().c_str());
  else if (!a.quiet) std::fprintf(stderr, "strainflow: %s\n", outcome.c_str());
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return kExitUsage;
  }
  const std::string cmd = argv[1];
  if (cmd == "-h" || cmd == "--help" || cmd == "help") {
    usage(stdout);
    return 0;
  }
  if (cmd == "--version") {
    std::printf("strainflow %s (plugin ABI %d.%d)\n", STRAINFLOW_VERSION_STRING, SF_ABI_MAJOR, SF_ABI_MINOR);
    return 0;
  }
  if (cmd == "plugins") return cmd_plugins(argc, argv);
  if (cmd == "echo") return sf::cmd_echo(argc, argv);
  if (cmd == "convert") return sf::cmd_convert(argc, argv);
  if (cmd == "udp-send") return sf::cmd_udp_send(argc, argv);
  if (cmd == "monitor") return sf::cmd_monitor(argc, argv);
  if (cmd == "run" || cmd == "validate") {
    Args a;
    std::string err;
    if (!parse_args(argc, argv, 2, a, err)) {
      std::fprintf(stderr, "strainflow %s: %s\n", cmd.c_str(), err.c_str());
      usage(stderr);
      return kExitUsage;
    }
    return cmd == "run" ? cmd_run(a) : cmd_validate(a);
  }
  std::fprintf(stderr, "strainflow: unknown command '%s'\n", cmd.c_str());
  usage(stderr);
  return kExitUsage;
}
