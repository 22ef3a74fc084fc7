// SPDX-License-Identifier: Apache-2.0
// strainflow run GRAPH: validates, runs with a live status line, drains on
// SIGINT/SIGTERM, prints the summary and says how the run ended.
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <thread>

#include "cli.hpp"
#include "core/src/engine.hpp"
#include "core/src/files.hpp"
#include "core/src/reload.hpp"
#include "dds_tools.hpp"
#include "fleet.hpp"
#include "model/src/robot_files.hpp"
#include "signals.hpp"

namespace sf::cli {
namespace {

// SIGHUP (systemctl reload): the graph file is read and validated again.
// Refused: the message (file:line:col) is logged and the run goes on as it
// was. Accepted: every node that is the same in both (plugin, parameters,
// input and columns) is carried over, running, into the new graph: the
// driver keeps its sequence numbers (so no scan is lost or renumbered) and
// a recording sink keeps its file. The old graph's driver pauses, every
// queue drains, every sink flushes; nodes not carried are stopped; the new
// graph starts. A changed driver is stopped and the new one starts its
// own sequence: the reload is then a gap, and the log says so.
class Reloader {
 public:
  Reloader(const GraphArgs& a, RunLimits limits) : a_(a), limits_(limits) {}

  int reloads() const { return reloads_; }
  int driver_changes() const { return driver_changes_; }
  int refused() const { return refused_; }

  // Replaces `pipe` (running `plan`) by the reloaded graph's; false when
  // the run cannot go on (the old one failed, or the new one did not start).
  bool reload(std::unique_ptr<GraphPlan>& plan, std::unique_ptr<Pipeline>& pipe) {
    std::unique_ptr<GraphPlan> next;
    try {
      next = std::move(load_fleet(a_)[0].plan);
    } catch (const std::exception& e) {
      ++refused_;
      std::fprintf(stderr, "strainflow: reload refused, the running graph goes on: %s\n", e.what());
      return true;
    }
    Carry carry;
    try {
      carry = mark_carry(*plan, *next);
    } catch (const std::exception& e) {
      ++refused_;
      std::fprintf(stderr, "strainflow: reload refused, the running graph goes on: %s\n", e.what());
      return true;
    }
    const bool same_driver = carry.same_driver;
    pipe->request_stop();
    pipe->join();
    if (pipe->outcome() == Outcome::kFailed) return false;
    if (!a_.quiet) std::printf("until reload %d:\n%s", reloads_ + 1, format_summary(pipe->snapshot()).c_str());
    const int64_t last_seq = pipe->last_seq();
    done_scans_ += pipe->driver_scans();
    pipe.reset();
    carry_instances(*plan, *next, carry);
    const std::string kept = carry.names();
    ++reloads_;
    // A new driver's numbers continue after the old one's last (a sink
    // carried over sees one sequence); the pause is a gap in time only.
    RunLimits limits = limits_;
    limits.continue_after_seq = last_seq;
    // --scans counts the whole run, across reloads.
    if (limits_.max_scans) limits.max_scans = limits_.max_scans > done_scans_ ? limits_.max_scans - done_scans_ : 1;
    if (!same_driver) ++driver_changes_;
    std::fprintf(stderr, "strainflow: reload %d: %s accepted; kept running: %s%s\n", reloads_, a_.graph.c_str(),
                 kept.empty() ? "nothing" : kept.c_str(),
                 same_driver ? ""
                             : ("; the driver changed: a new one, its sequence numbers continuing after " +
                                std::to_string(last_seq) + ", the time it was paused a gap")
                                   .c_str());
    // Carried instances were bound to the old plan's columns and host: the
    // plan stays, and its host reports the new run.
    if (!carry.nodes.empty()) retired_.push_back(std::move(plan));
    plan = std::move(next);
    try {
      pipe = std::make_unique<Pipeline>(*plan, limits);
      pipe->start();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "strainflow: reload %d: the new graph failed to start: %s\n", reloads_, e.what());
      return false;
    }
    for (const auto& old : retired_)
      if (same_nodes(*old, *plan)) old->host->attach([p = pipe.get()] { return p->snapshot(); });
    return true;
  }

 private:
  static bool same_nodes(const GraphPlan& a, const GraphPlan& b) {
    if (a.nodes.size() != b.nodes.size()) return false;
    for (size_t k = 0; k < a.nodes.size(); ++k)
      if (a.nodes[k].name != b.nodes[k].name || a.nodes[k].plugin != b.nodes[k].plugin) return false;
    return true;
  }

  const GraphArgs& a_;
  RunLimits limits_;
  int reloads_ = 0, refused_ = 0, driver_changes_ = 0;
  uint64_t done_scans_ = 0;  // the driver's scans before the current run
  std::vector<std::unique_ptr<GraphPlan>> retired_;
};

// Until every pipeline finishes: the stop on a signal or --duration, the
// statistics on DDS, the status line on a terminal (the sum over a fleet).
// `reload` (one pipeline, not a fleet) answers SIGHUP: 1 the pipeline was
// replaced, 0 the file was refused (nothing changed), -1 the run ends.
void supervise(const std::vector<Pipeline*>& pipes, const GraphArgs& a,
               const std::vector<std::unique_ptr<StatsPublisher>>& stats_pubs, const std::function<int()>& reload) {
  const bool tty = !a.quiet && isatty(2);
  const int64_t t0 = now_ns();
  int64_t last_t = t0, last_print = 0, last_pub = 0, last_summary = t0;
  uint64_t summary_scans = 0;
  uint64_t last_scans = 0;
  double rate = 0;
  bool stop_sent = false;
  const auto all_finished = [&] {
    for (const Pipeline* p : pipes)
      if (!p->finished()) return false;
    return true;
  };
  while (!all_finished()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!stop_signal() && take_reload()) {
      if (!reload) {
        std::fprintf(stderr,
                     "strainflow: SIGHUP: a --robots run is not reloaded; restart it to apply a changed graph\n");
      } else {
        if (tty) std::fprintf(stderr, "\r\033[K");
        const int r = reload();
        if (r < 0) break;
        if (r > 0) last_scans = summary_scans = 0;  // the new run counts from 0
      }
    }
    const int64_t now = now_ns();
    if (!stop_sent && (stop_signal() || (a.duration > 0 && now - t0 >= static_cast<int64_t>(a.duration * 1e9)))) {
      for (Pipeline* p : pipes) p->request_stop();
      stop_sent = true;
    }
    if (!stats_pubs.empty() && now - last_pub >= 500'000'000) {
      for (size_t i = 0; i < pipes.size(); ++i) stats_pubs[i]->publish(pipes[i]->snapshot());
      last_pub = now;
    }
    // --summary-every: a line for a journal, the rate since the last one.
    if (a.summary_every > 0 && now - last_summary >= static_cast<int64_t>(a.summary_every * 1e9)) {
      uint64_t s = 0;
      for (const Pipeline* p : pipes) s += p->driver_scans();
      const double r = (s - summary_scans) / ((now - last_summary) / 1e9);
      summary_scans = s;
      last_summary = now;
      for (size_t i = 0; i < pipes.size(); ++i)
        std::fprintf(stderr, "%s%s\n", pipes.size() > 1 ? ("pipeline " + std::to_string(i) + ": ").c_str() : "",
                     format_status_line(pipes[i]->snapshot(), pipes.size() > 1 ? 0 : r).c_str());
      std::fflush(stderr);
    }
    if (tty && now - last_print >= 250'000'000) {
      uint64_t s = 0;
      for (const Pipeline* p : pipes) s += p->driver_scans();
      if (now > last_t) rate = (s - last_scans) / ((now - last_t) / 1e9);
      last_t = now;
      last_scans = s;
      last_print = now;
      if (pipes.size() == 1)
        std::fprintf(stderr, "\r\033[K%s", format_status_line(pipes[0]->snapshot(), rate).c_str());
      else
        std::fprintf(stderr, "\r\033[Kt=%.1fs  %zu pipelines  scans %llu  %.0f scans/s", (now - t0) / 1e9, pipes.size(),
                     static_cast<unsigned long long>(s), rate);
      std::fflush(stderr);
    }
  }
  if (tty) std::fprintf(stderr, "\r\033[K");
}

// The outcome's word and exit code.
int outcome_of(const Pipeline& pipe, std::string& outcome) {
  switch (pipe.outcome()) {
    case Outcome::kFailed:
      outcome = "failed";
      return kExitFailed;
    case Outcome::kCompleted:
      outcome = "completed";
      return kExitCompleted;
    default:
      break;
  }
  const int sig = stop_signal();
  if (!sig) {
    outcome = "completed";  // --duration
    return kExitCompleted;
  }
  outcome = std::string("stopped by ") + (sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "signal");
  return kExitSignal + sig;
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

// A fleet's pipeline: its name in messages and on DDS.
std::string member_label(const GraphArgs& a, const FleetMember& m) {
  return a.robots.empty() ? a.graph : a.graph + " (robot " + std::to_string(m.robot_id) + ")";
}

// The fleet's pipelines, allocated and started; on failure those started
// are stopped again. kExitCompleted: all running.
int start_fleet(const GraphArgs& a, std::vector<FleetMember>& fleet, const RunLimits& limits,
                std::vector<std::unique_ptr<Pipeline>>& owned, std::vector<Pipeline*>& pipes) {
  for (auto& m : fleet) {
    try {
      owned.push_back(std::make_unique<Pipeline>(*m.plan, limits));
      pipes.push_back(owned.back().get());
    } catch (const std::bad_alloc&) {
      std::fprintf(stderr, "strainflow: %s: cannot allocate the block pool (%.1f MiB); nothing ran\n",
                   member_label(a, m).c_str(), static_cast<double>(m.plan->pool_bytes) / 1048576.0);
      return kExitUsage;
    }
  }
  for (size_t i = 0; i < pipes.size(); ++i) {
    try {
      pipes[i]->start();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "strainflow: %s%s\n", a.robots.empty() ? "" : (member_label(a, fleet[i]) + ": ").c_str(),
                   e.what());
      for (size_t k = 0; k < i; ++k) pipes[k]->request_stop();
      for (size_t k = 0; k < i; ++k) pipes[k]->join();
      return kExitFailed;
    }
  }
  if (a.verbose)
    for (size_t i = 0; i < pipes.size(); ++i)
      std::fprintf(stderr, "%s%s",
                   a.robots.empty() ? "" : ("robot " + std::to_string(fleet[i].robot_id) + ": ").c_str(),
                   format_workers(pipes[i]->snapshot()).c_str());
  return kExitCompleted;
}

// --stats-dds: one publisher per pipeline. Throws as StatsPublisher does.
std::vector<std::unique_ptr<StatsPublisher>> open_stats(const GraphArgs& a, const std::vector<FleetMember>& fleet) {
  std::vector<std::unique_ptr<StatsPublisher>> pubs;
  if (a.stats_dds.empty()) return pubs;
  for (const auto& m : fleet)
    pubs.push_back(std::make_unique<StatsPublisher>(
        a.robots.empty() ? a.stats_dds : a.stats_dds + "/" + std::to_string(m.robot_id),
        static_cast<uint32_t>(a.stats_domain), a.stats_partition));
  return pubs;
}

// After the run: each pipeline joined, its summary printed and its
// statistics in --stats-json. The exit code: failed if any failed.
int finish_fleet(const GraphArgs& a, const std::vector<FleetMember>& fleet, const std::vector<Pipeline*>& pipes,
                 const std::vector<std::unique_ptr<StatsPublisher>>& stats_pubs, const Reloader& reloader,
                 const std::string& reload_error) {
  int code = kExitCompleted;
  std::string json = a.robots.empty() ? "" : "{\n\"robots\": [\n";
  for (size_t i = 0; i < pipes.size(); ++i) {
    Pipeline& pipe = *pipes[i];
    pipe.join();
    if (!stats_pubs.empty()) stats_pubs[i]->publish(pipe.snapshot());
    RunSnapshot snap = pipe.snapshot();
    std::string outcome;
    int c = outcome_of(pipe, outcome);
    if (!reload_error.empty() && c != kExitFailed) {
      c = kExitFailed;
      outcome = "failed: " + reload_error;
    }
    snap.reloads = reloader.reloads();
    snap.reloads_refused = reloader.refused();
    if (c == kExitFailed || code == kExitCompleted) code = c;
    if (!a.quiet) {
      if (!a.robots.empty()) std::printf("robot %u:\n", fleet[i].robot_id);
      std::printf("%s", format_summary(snap).c_str());
    }
    if (a.robots.empty())
      json = to_json(snap, outcome, a.graph);
    else
      json += "{\"robot_id\": " + std::to_string(fleet[i].robot_id) + ", \"run\": " + to_json(snap, outcome, a.graph) +
              "}" + (i + 1 < pipes.size() ? "," : "") + "\n";
    const std::string who = a.robots.empty() ? "" : member_label(a, fleet[i]) + ": ";
    if (c == kExitFailed)
      std::fprintf(stderr, "strainflow: %s%s\n", who.c_str(), pipe.error().c_str());
    else if (!a.quiet)
      std::fprintf(stderr, "strainflow: %s%s\n", who.c_str(), outcome.c_str());
  }
  if (!a.robots.empty()) json += "]}\n";
  if (!a.stats_json.empty()) {
    std::ofstream f(a.stats_json);
    f << json;
    if (!f) std::fprintf(stderr, "strainflow: cannot write %s\n", a.stats_json.c_str());
  }
  return code;
}

}  // namespace

int cmd_run(int argc, char** argv) {
  GraphArgs a;
  std::string err;
  if (!parse_graph_args("run", argc, argv, a, err)) return usage_error("run", err);
  if (a.view && !a.robots.empty())
    return usage_error("run", "--view and --robots: one view per process serves one arm");
  install_signals(true);  // before loading: a reload asked for meanwhile is applied once the run is up
  std::vector<FleetMember> fleet;
  try {
    if (a.view) a.sets.push_back(view_override(a));
    fleet = load_fleet(a);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitUsage;
  }
  if (!a.stats_json.empty())
    for (const auto& m : fleet) {
      std::vector<FileUse> files = m.plan->files;
      files.push_back({"--stats-json", a.stats_json, true});
      if (const std::string why = file_refusal(files); !why.empty()) return usage_error("run", why);
    }
  RunLimits limits;
  limits.max_scans = a.scans;
  std::vector<std::unique_ptr<Pipeline>> owned;
  std::vector<Pipeline*> pipes;
  if (const int c = start_fleet(a, fleet, limits, owned, pipes); c != kExitCompleted) return c;
  std::vector<std::unique_ptr<StatsPublisher>> stats_pubs;
  try {
    stats_pubs = open_stats(a, fleet);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: --stats-dds: %s\n", e.what());
    for (Pipeline* p : pipes) p->request_stop();
    for (Pipeline* p : pipes) p->join();
    return kExitUsage;
  }
  Reloader reloader(a, limits);
  std::string reload_error;
  std::function<int()> reload;
  if (a.robots.empty())
    reload = [&] {
      const int before = reloader.reloads();
      const bool ok = reloader.reload(fleet[0].plan, owned[0]);
      pipes[0] = owned[0].get();
      if (!ok) {
        reload_error = "reload " + std::to_string(reloader.reloads()) + " failed";
        return -1;
      }
      if (!stats_pubs.empty()) stats_pubs[0]->publish(pipes[0]->snapshot());
      return reloader.reloads() != before ? 1 : 0;
    };
  supervise(pipes, a, stats_pubs, reload);
  return finish_fleet(a, fleet, pipes, stats_pubs, reloader, reload_error);
}

}  // namespace sf::cli
