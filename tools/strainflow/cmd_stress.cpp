// SPDX-License-Identifier: Apache-2.0
// strainflow stress GRAPH: the highest rate the graph sustains on this
// machine, through the public run path (load_graph, the engine, the same
// plugins). It doubles the driver's rate_hz each step, then bisects
// between the last good and the first bad rate, until a step fails:
//   a scan dropped (a drop edge, or the board losing scans),
//   the p99 latency from acquisition to a sink above --p99-us,
//   a queue full at the end of the step, or
//   the driver delivering under 97% of the rate asked (back-pressure).
// A driver at `rate_hz: max` has no rate to ramp: block sizes and the
// thread mapping are tried instead, and the fastest reported.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "core/src/engine.hpp"
#include "core/src/files.hpp"
#include "model/src/robot_files.hpp"
#include "signals.hpp"

namespace sf::cli {
namespace {

struct StressArgs {
  std::string graph;
  std::vector<std::string> sets;
  double p99_us = 0;  // 0: max_latency_us + 1000
  double step_s = 2;
  double max_rate = 0;  // 0: the parameter's upper bound
  bool json = false;
};

struct Step {
  std::string label;  // "rate_hz=4000" or "block_size=1024 threads=auto"
  double target = 0;  // scans/s asked (0 for max)
  double rate = 0;    // scans/s the driver delivered
  uint64_t p50 = 0, p99 = 0, max = 0, dropped = 0;
  std::string busiest;
  double busy = 0;
  std::string full;  // the last node whose input queue was full at the end
  std::string fail;  // why the step failed ("" if it held)
};

bool parse(int argc, char** argv, StressArgs& a, std::string& err) {
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    const auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        err = s + " needs a value";
        return nullptr;
      }
      return argv[++i];
    };
    const char* v = nullptr;
    double* num = s == "--p99-us" ? &a.p99_us : s == "--step-s" ? &a.step_s : s == "--max-rate" ? &a.max_rate : nullptr;
    if (s == "--set") {
      if (!(v = value())) return false;
      a.sets.push_back(v);
    } else if (num) {
      if (!(v = value()) || !option_number(s, v, *num, err)) return false;
      if (!(*num > 0) || (s == "--step-s" && *num > 3600)) {
        err = s + ": expected a number > 0" + (s == "--step-s" ? " and at most 3600" : "") + ", found '" + v + "'";
        return false;
      }
    } else if (s == "--json") {
      a.json = true;
    } else if (!graph_argument("stress", s, a.graph, err)) {
      return false;
    }
  }
  if (a.graph.empty()) err = "missing GRAPH";
  return err.empty();
}

// One step: the graph with `sets`, for step_s; what the run showed.
// target 0 (rate_hz: max): only drops fail a step; queues are full and
// latency is long by design when the driver goes as fast as it can.
Step run_step(const StressArgs& a, const std::string& text, std::vector<std::string> sets, double target,
              double p99_bound_ns) {
  Step st;
  st.target = target;
  GraphPlan plan = load_graph_text(text, a.graph, sets);
  Pipeline pipe(plan);
  pipe.start();
  // The rate over the step's last 80%: the start-up is not the board's pace.
  const auto t0 = std::chrono::steady_clock::now();
  const auto wait_until = [&](double f) {
    while (!pipe.finished() && !stop_signal() &&
           std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(f * a.step_s))
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
  };
  wait_until(0.2);
  const RunSnapshot warm = pipe.snapshot();
  wait_until(1.0);
  const RunSnapshot before_stop = pipe.snapshot();  // queues as the load left them
  pipe.request_stop();
  pipe.join();
  const RunSnapshot s = pipe.snapshot();
  if (pipe.outcome() == Outcome::kFailed) throw std::runtime_error(pipe.error());
  const double span = before_stop.elapsed_s - warm.elapsed_s;
  st.rate = span > 0 ? (before_stop.nodes[0].scans_out - warm.nodes[0].scans_out) / span : 0;
  for (size_t i = 0; i < s.nodes.size(); ++i) {
    const NodeSnapshot& n = s.nodes[i];
    st.dropped += n.dropped_scans + (n.kind == "sink" ? n.gap_scans : 0);
    if (n.kind == "sink") {
      st.p50 = std::max(st.p50, n.lat_p50_ns);
      st.p99 = std::max(st.p99, n.lat_p99_ns);
      st.max = std::max(st.max, n.lat_max_ns);
    }
    if (i > 0 && n.busy_fraction > st.busy) st.busy = n.busy_fraction, st.busiest = n.name;
    const NodeSnapshot& b = before_stop.nodes[i];
    // The last full queue in the graph's order: its consumer is the bottleneck
    // (the queues before it are full because it holds them up).
    if (b.queue_capacity && b.queue_depth >= b.queue_capacity) st.full = n.name;
  }
  char why[160] = "";
  if (st.dropped)
    std::snprintf(why, sizeof why, "%llu scans dropped or lost", static_cast<unsigned long long>(st.dropped));
  else if (target == 0)
    ;
  else if (st.p99 > p99_bound_ns)
    std::snprintf(why, sizeof why, "p99 latency %.0f us above %.0f us", st.p99 / 1e3, p99_bound_ns / 1e3);
  else if (!st.full.empty())
    std::snprintf(why, sizeof why, "the queue into %s full", st.full.c_str());
  else if (target > 0 && st.rate < 0.97 * target)
    std::snprintf(why, sizeof why, "the driver delivered %.0f of %.0f scans/s", st.rate, target);
  st.fail = why;
  return st;
}

std::string whole(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f", v);
  return b;
}

void print_step(const Step& s, bool tty) {
  if (tty) std::fprintf(stderr, "\r\033[K");
  std::printf("%-34s %12.0f %9.1f %9.1f %9.1f %8llu  %-12s %5.1f%%  %s\n", s.label.c_str(), s.rate, s.p50 / 1e3,
              s.p99 / 1e3, s.max / 1e3, static_cast<unsigned long long>(s.dropped), s.busiest.c_str(), 100 * s.busy,
              s.fail.empty() ? "ok" : s.fail.c_str());
  std::fflush(stdout);
}

std::string json_step(const Step& s) {
  char b[512];
  std::snprintf(b, sizeof b,
                "{\"step\": \"%s\", \"target_scans_per_s\": %.0f, \"scans_per_s\": %.1f, \"p50_us\": %.1f, "
                "\"p99_us\": %.1f, \"max_us\": %.1f, \"dropped\": %llu, \"busiest\": \"%s\", \"busy\": %.4f, "
                "\"queue_full\": \"%s\", \"failed\": \"%s\"}",
                s.label.c_str(), s.target, s.rate, s.p50 / 1e3, s.p99 / 1e3, s.max / 1e3,
                static_cast<unsigned long long>(s.dropped), s.busiest.c_str(), s.busy, s.full.c_str(), s.fail.c_str());
  return b;
}

// What the ramp moves: the driver's rate_hz (its text in the graph, its
// bounds in the plugin's schema) and the latency bound.
struct Ramp {
  std::string key;  // nodes.<driver>.rate_hz
  double lo = 0, hi = 0, p99_bound_ns = 0;
  bool max_rate = false;  // rate_hz: max: block sizes and thread mappings instead
};

Ramp plan_ramp(const StressArgs& a, const GraphPlan& probe) {
  const NodePlan& drv = probe.nodes[0];
  Ramp r;
  const ParamValue* rate = drv.find_param("rate_hz");
  const sf_plugin_descriptor& d = drv.lib->desc();
  for (uint32_t i = 0; i < d.n_params; ++i)
    if (std::string(d.params[i].name) == "rate_hz") r.lo = d.params[i].min, r.hi = d.params[i].max;
  if (!rate)
    throw ConfigError(a.graph + ": stress ramps the driver's rate_hz, and driver '" + drv.name + "' (plugin " +
                      drv.plugin + ") has none: stress a graph whose driver is paced (sim, or a board with rate_hz)");
  r.max_rate = (rate->flags & SF_TYPED_MAX) != 0;
  r.p99_bound_ns = a.p99_us > 0 ? a.p99_us * 1e3 : probe.max_latency_ns + 1e6;
  if (a.max_rate > 0) r.hi = std::min(r.hi, a.max_rate);
  r.key = "nodes." + drv.name + ".rate_hz";
  return r;
}

// The steps run so far, each printed as it ends.
struct Stepper {
  const StressArgs& a;
  const std::string& text;
  const Ramp& ramp;
  bool tty;
  std::vector<Step> steps;

  Step step(std::vector<std::string> sets, const std::string& label, double target) {
    if (tty) std::fprintf(stderr, "\r\033[K[step %zu] %s ...", steps.size() + 1, label.c_str()), std::fflush(stderr);
    Step s = run_step(a, text, std::move(sets), target, ramp.p99_bound_ns);
    s.label = label;
    if (!a.json) print_step(s, tty);
    steps.push_back(s);
    return s;
  }
};

// rate_hz: max: each block size under each thread mapping; the fastest.
std::string sweep_configs(Stepper& st) {
  for (const char* threads : {"auto", "per-node"})
    for (int bs : {256, 1024, 4096}) {
      if (stop_signal()) break;
      std::vector<std::string> sets = st.a.sets;
      sets.push_back("block_size=" + std::to_string(bs));
      sets.push_back(std::string("threads=") + threads);
      st.step(sets, "block_size=" + std::to_string(bs) + " threads=" + threads, 0);
    }
  const Step* best = nullptr;
  for (const Step& s : st.steps)
    if (s.fail.empty() && (!best || s.rate > best->rate)) best = &s;
  char b[256];
  if (best)
    std::snprintf(b, sizeof b, "fastest: %s, %.0f scans/s (busiest: %s, %.0f%%)", best->label.c_str(), best->rate,
                  best->busiest.c_str(), 100 * best->busy);
  else
    std::snprintf(b, sizeof b, "no configuration held (see the table)");
  return b;
}

// A paced driver: double the rate until a step fails, then bisect the knee.
std::string ramp_rate(Stepper& st) {
  const Ramp& r = st.ramp;
  double rate = std::max(r.lo, std::min(r.hi, 1000.0)), good = 0, bad = 0;
  const auto at = [&](double hz) {
    std::vector<std::string> sets = st.a.sets;
    sets.push_back(r.key + "=" + whole(hz));
    return st.step(sets, "rate_hz=" + whole(hz), hz);
  };
  while (!stop_signal()) {
    if (!at(rate).fail.empty()) {
      bad = rate;
      break;
    }
    good = rate;
    if (rate >= r.hi) break;
    rate = std::min(r.hi, rate * 2);
  }
  for (int k = 0; k < 3 && bad > 0 && good > 0 && !stop_signal(); ++k) {
    const double mid = std::round((good + bad) / 2);
    (at(mid).fail.empty() ? good : bad) = mid;
  }
  const Step* first_bad = nullptr;
  for (const Step& s : st.steps)
    if (!s.fail.empty() && s.target == bad) first_bad = &s;
  char b[512];
  if (good == 0)
    std::snprintf(b, sizeof b, "not even the first step held: %s",
                  st.steps.empty() ? "stopped" : st.steps[0].fail.c_str());
  else if (!first_bad)
    std::snprintf(b, sizeof b, "sustained %.0f scans/s, the highest rate tried (--max-rate or rate_hz's bound)", good);
  else if (!first_bad->full.empty())
    std::snprintf(b, sizeof b, "sustained %.0f scans/s; at %.0f: %s; limiting node: %s, its queue full", good, bad,
                  first_bad->fail.c_str(), first_bad->full.c_str());
  else
    std::snprintf(b, sizeof b, "sustained %.0f scans/s; at %.0f: %s; busiest node: %s (busy %.0f%%)", good, bad,
                  first_bad->fail.c_str(), first_bad->busiest.c_str(), 100 * first_bad->busy);
  return b;
}

}  // namespace

int cmd_stress(int argc, char** argv) {
  StressArgs a;
  std::string err;
  if (!parse(argc, argv, a, err)) return usage_error("stress", err);
  std::string text;
  Ramp ramp;
  try {
    text = read_config_file(a.graph, "graph file");
    ramp = plan_ramp(a, load_graph_text(text, a.graph, a.sets));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitUsage;
  }
  install_signals();
  Stepper st{a, text, ramp, isatty(2) && !a.json, {}};
  if (!a.json) {
    std::printf("stress %s: %s, %.3g s a step, p99 bound %.0f us\n", a.graph.c_str(),
                ramp.max_rate ? "rate_hz max: block sizes and thread mappings" : ("ramping " + ramp.key).c_str(),
                a.step_s, ramp.p99_bound_ns / 1e3);
    std::printf("%-34s %12s %9s %9s %9s %8s  %-12s %6s  %s\n", "step", "scans/s", "p50 us", "p99 us", "max us",
                "dropped", "busiest", "busy", "");
  }
  try {
    const std::string verdict = ramp.max_rate ? sweep_configs(st) : ramp_rate(st);
    if (st.tty) std::fprintf(stderr, "\r\033[K");
    if (a.json) {
      std::printf("{\"graph\": \"%s\", \"ramp\": \"%s\", \"p99_bound_us\": %.0f, \"steps\": [", a.graph.c_str(),
                  ramp.max_rate ? "block_size,threads" : ramp.key.c_str(), ramp.p99_bound_ns / 1e3);
      for (size_t i = 0; i < st.steps.size(); ++i) std::printf("%s%s", i ? ", " : "", json_step(st.steps[i]).c_str());
      std::printf("], \"verdict\": \"%s\"}\n", verdict.c_str());
    } else {
      std::printf("%s\n", verdict.c_str());
    }
    return stop_signal() ? kExitSignal + stop_signal() : kExitCompleted;
  } catch (const std::exception& e) {
    if (st.tty) std::fprintf(stderr, "\r\033[K");
    std::fprintf(stderr, "strainflow stress: %s\n", e.what());
    return kExitFailed;
  }
}

}  // namespace sf::cli
