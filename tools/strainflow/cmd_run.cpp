// strainflow run GRAPH: validates, runs with a live status line, drains on
// SIGINT/SIGTERM, prints the summary and says how the run ended.
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <thread>

#include "cli.hpp"
#include "dds_tools.hpp"
#include "engine.hpp"
#include "files.hpp"
#include "graph.hpp"

namespace sf::cli {
namespace {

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

void install_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// Until the pipeline finishes: the stop on a signal or --duration, the
// statistics on DDS, the status line on a terminal.
void supervise(Pipeline& pipe, const GraphArgs& a, StatsPublisher* stats_pub) {
  const bool tty = !a.quiet && isatty(2);
  const int64_t t0 = now_ns();
  int64_t last_t = t0, last_print = 0, last_pub = 0;
  uint64_t last_scans = 0;
  double rate = 0;
  bool stop_sent = false;
  while (!pipe.finished()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const int64_t now = now_ns();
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
      std::fprintf(stderr, "\r\033[K%s", format_status_line(pipe.snapshot(), rate).c_str());
      std::fflush(stderr);
    }
  }
  if (tty) std::fprintf(stderr, "\r\033[K");
}

// The outcome's word and exit code.
int outcome_of(const Pipeline& pipe, std::string& outcome) {
  switch (pipe.outcome()) {
    case Outcome::kFailed: outcome = "failed"; return kExitFailed;
    case Outcome::kCompleted: outcome = "completed"; return kExitCompleted;
    default: break;
  }
  if (!g_signal) {
    outcome = "completed";  // --duration
    return kExitCompleted;
  }
  outcome = std::string("stopped by ") + (g_signal == SIGINT ? "SIGINT" : g_signal == SIGTERM ? "SIGTERM" : "signal");
  return kExitSignal + g_signal;
}

// --view: a view node fed by the graph's last stage (the driver if it has
// none), as one more --set, so that it is checked like any node.
std::string view_override(const GraphArgs& a) {
  const GraphDesc desc = parse_graph(read_config_file(a.graph, "graph file"), a.graph, a.sets);
  const GraphPlan plan = resolve_graph(desc);
  std::string last, name = "view";
  for (const auto& n : plan.nodes)
    if (n.kind != SF_KIND_SINK) last = n.name;
  auto taken = [&](const std::string& nm) {
    for (const auto& n : plan.nodes)
      if (n.name == nm) return true;
    return false;
  };
  for (int k = 2; taken(name); ++k) name = "view_" + std::to_string(k);
  return "nodes." + name + "={plugin: view, input: " + last + ", bind: '" + a.view_bind +
         "', port: " + std::to_string(a.view_port) + "}";
}

}  // namespace

int cmd_run(int argc, char** argv) {
  GraphArgs a;
  std::string err;
  if (!parse_graph_args("run", argc, argv, a, err)) return usage_error("run", err);
  std::unique_ptr<GraphPlan> plan;
  try {
    if (a.view) a.sets.push_back(view_override(a));
    plan = std::make_unique<GraphPlan>(load_graph(a.graph, a.sets));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitUsage;
  }
  install_signals();
  RunLimits limits;
  limits.max_scans = a.scans;
  std::unique_ptr<Pipeline> owned;
  try {
    owned = std::make_unique<Pipeline>(*plan, limits);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "strainflow: %s: cannot allocate the block pool (%.1f MiB); nothing ran\n", a.graph.c_str(),
                 static_cast<double>(plan->pool_bytes) / 1048576.0);
    return kExitUsage;
  }
  Pipeline& pipe = *owned;
  try {
    pipe.start();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitFailed;
  }
  std::unique_ptr<StatsPublisher> stats_pub;
  if (!a.stats_dds.empty()) {
    try {
      stats_pub = std::make_unique<StatsPublisher>(a.stats_dds, static_cast<uint32_t>(a.stats_domain), a.stats_partition);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "strainflow: --stats-dds: %s\n", e.what());
      pipe.request_stop();
      pipe.join();
      return kExitUsage;
    }
  }
  supervise(pipe, a, stats_pub.get());
  pipe.join();
  if (stats_pub) stats_pub->publish(pipe.snapshot());
  const RunSnapshot snap = pipe.snapshot();
  std::string outcome;
  const int code = outcome_of(pipe, outcome);
  if (!a.quiet) std::printf("%s", format_summary(snap).c_str());
  if (!a.stats_json.empty()) {
    std::ofstream f(a.stats_json);
    f << to_json(snap, outcome, a.graph);
    if (!f) std::fprintf(stderr, "strainflow: cannot write %s\n", a.stats_json.c_str());
  }
  if (code == kExitFailed)
    std::fprintf(stderr, "strainflow: %s\n", pipe.error().c_str());
  else if (!a.quiet)
    std::fprintf(stderr, "strainflow: %s\n", outcome.c_str());
  return code;
}

}  // namespace sf::cli
