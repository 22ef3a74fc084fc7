// SPDX-License-Identifier: Apache-2.0
#include "stats.hpp"

#include <strainflow/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace sf {

uint64_t LatencyHistogram::percentile(double q) const {
  uint64_t total = 0;
  for (const auto& b : buckets_) total += b.load(std::memory_order_relaxed);
  if (total == 0) return 0;
  const double want = q * static_cast<double>(total);
  uint64_t acc = 0;
  for (int i = 0; i < kBuckets; ++i) {
    acc += buckets_[i].load(std::memory_order_relaxed);
    if (static_cast<double>(acc) >= want && acc > 0) {
      const uint64_t up = bucket_upper(i);
      const uint64_t m = max();
      return up < m ? up : m;
    }
  }
  return max();
}

void LatencyHistogram::below_pow2(int first_pow2, uint64_t* below, int n) const {
  uint64_t acc = 0;
  int i = 0;
  for (int k = 0; k < n; ++k) {
    // bucket_upper(i) < 2^p for every bucket below index (p - 3) * kSub.
    const int p = first_pow2 + k;
    const int end = p <= 4 ? (1 << p) : std::min(kBuckets, (p - 3) * kSub);
    for (; i < end; ++i) acc += buckets_[i].load(std::memory_order_relaxed);
    below[k] = acc;
  }
}

static std::string us(uint64_t ns) {
  char b[32];
  if (ns < 10'000)
    std::snprintf(b, sizeof b, "%.1f", ns / 1e3);
  else
    std::snprintf(b, sizeof b, "%.0f", ns / 1e3);
  return b;
}

// A node counter's value: a count as the integer it is, anything else in
// nine digits; JSON has no NaN or infinity, so those are null there.
static std::string counter_text(double v, bool json) {
  if (!std::isfinite(v)) return json ? "null" : (std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
  char b[40];
  if (v == std::floor(v) && std::fabs(v) < 9007199254740992.0)
    std::snprintf(b, sizeof b, "%.0f", v);
  else
    std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

std::string format_summary(const RunSnapshot& s) {
  std::ostringstream o;
  char line[512];
  std::snprintf(line, sizeof line, "%-12s %-10s %12s %12s %10s %9s %6s %9s %9s %9s %9s\n", "node", "plugin", "scans in",
                "scans out", "dropped", "queue hwm", "busy", "p50 us", "p99 us", "max us", "gaps");
  o << line;
  for (const auto& n : s.nodes) {
    char q[32];
    if (n.queue_capacity)
      std::snprintf(q, sizeof q, "%llu/%llu", static_cast<unsigned long long>(n.queue_hwm),
                    static_cast<unsigned long long>(n.queue_capacity));
    else
      std::snprintf(q, sizeof q, "-");
    char gaps[32] = "-";
    if (n.kind == "sink") std::snprintf(gaps, sizeof gaps, "%llu", static_cast<unsigned long long>(n.gap_scans));
    std::snprintf(line, sizeof line, "%-12s %-10s %12llu %12llu %10llu %9s %5.1f%% %9s %9s %9s %9s\n", n.name.c_str(),
                  n.plugin.c_str(), static_cast<unsigned long long>(n.scans_in),
                  static_cast<unsigned long long>(n.scans_out), static_cast<unsigned long long>(n.dropped_scans), q,
                  100.0 * n.busy_fraction, us(n.lat_p50_ns).c_str(), us(n.lat_p99_ns).c_str(), us(n.lat_max_ns).c_str(),
                  gaps);
    o << line;
  }
  // The nodes' own counters (ABI 2.1), a line each.
  for (const auto& n : s.nodes) {
    if (n.counters.empty()) continue;
    o << n.name << ":";
    for (size_t k = 0; k < n.counters.size(); ++k)
      o << (k ? ", " : " ") << n.counters[k].first << " " << counter_text(n.counters[k].second, false);
    o << "\n";
  }
  std::snprintf(line, sizeof line, "elapsed %.3f s\n", s.elapsed_s);
  o << line;
  o << "calibration: " << (s.calibration.empty() ? "none" : s.calibration) << "\n";
  if (s.balance_moves > 0) o << format_workers(s);
  if (s.reloads || s.reloads_refused)
    o << "reloads: " << s.reloads << " accepted, " << s.reloads_refused << " refused (these figures: since the last)\n";
  return o.str();
}

std::string format_status_line(const RunSnapshot& s, double rate) {
  uint64_t drops = 0, gaps = 0, p50 = 0, p99 = 0, scans = 0;
  for (const auto& n : s.nodes) {
    drops += n.dropped_scans;
    if (n.kind == "driver") scans = n.scans_out;
    if (n.kind == "sink") {
      gaps += n.gap_scans;
      if (n.lat_p99_ns >= p99) {
        p99 = n.lat_p99_ns;
        p50 = n.lat_p50_ns;
      }
    }
  }
  char b[256];
  std::snprintf(b, sizeof b, "t=%.1fs  scans %llu  %.0f scans/s  dropped %llu  gaps %llu  latency p50 %s us p99 %s us",
                s.elapsed_s, static_cast<unsigned long long>(scans), rate, static_cast<unsigned long long>(drops),
                static_cast<unsigned long long>(gaps), us(p50).c_str(), us(p99).c_str());
  return b;
}

static std::string json_str(const std::string& s) {
  std::string o;
  append_json_string(o, s);
  return o;
}

std::string cpus_text(const std::vector<int>& c) {
  if (c.empty()) return "any CPU";
  std::string o = c.size() == 1 ? "CPU " : "CPUs ";
  for (size_t i = 0; i < c.size(); ++i) o += (i ? "," : "") + std::to_string(c[i]);
  return o;
}

std::string policy_text(int fifo_priority) {
  return fifo_priority ? "SCHED_FIFO " + std::to_string(fifo_priority) : "SCHED_OTHER";
}

std::string format_workers(const RunSnapshot& s) {
  std::string o = "threads: " + s.threads + ": " + std::to_string(s.workers.size()) + " worker" +
                  (s.workers.size() == 1 ? "" : "s");
  if (s.balance_moves == 0)
    o += " (the cut behind the driver moves with the costs measured while it runs)";
  else if (s.balance_moves > 0)
    o += " (balanced while it ran: the cut behind the driver moved " + std::to_string(s.balance_moves) + " time" +
         (s.balance_moves == 1 ? "" : "s") +
         (s.balance_undone ? ", " + std::to_string(s.balance_undone) + " of them back after a move that did not pay"
                           : std::string()) +
         ")";
  o += "\n";
  for (size_t w = 0; w < s.workers.size(); ++w) {
    o += "  worker " + std::to_string(w) + ":";
    bool first = true;
    for (const auto& n : s.nodes)
      if (n.worker == static_cast<int>(w)) {
        o += (first ? " " : " -> ") + n.name;
        first = false;
      }
    o += "  [" + cpus_text(s.workers[w].cpus) + ", " + policy_text(s.workers[w].fifo_priority) + "]\n";
  }
  return o;
}

std::string to_json(const RunSnapshot& s, const std::string& outcome, const std::string& graph) {
  std::ostringstream o;
  o << "{\n  \"graph\": " << json_str(graph) << ",\n  \"outcome\": " << json_str(outcome)
    << ",\n  \"elapsed_s\": " << s.elapsed_s << ",\n  \"threads\": " << json_str(s.threads)
    << ",\n  \"calibration\": " << json_str(s.calibration) << ",\n  \"reloads\": " << s.reloads
    << ",\n  \"reloads_refused\": " << s.reloads_refused << ",\n  \"balance_moves\": " << s.balance_moves
    << ",\n  \"balance_undone\": " << s.balance_undone << ",\n  \"workers\": [";
  for (size_t w = 0; w < s.workers.size(); ++w) {
    o << (w ? ", " : "") << "{\"cpus\": [";
    for (size_t k = 0; k < s.workers[w].cpus.size(); ++k) o << (k ? ", " : "") << s.workers[w].cpus[k];
    o << "], \"fifo_priority\": " << s.workers[w].fifo_priority << "}";
  }
  o << "],\n  \"nodes\": [\n";
  for (size_t i = 0; i < s.nodes.size(); ++i) {
    const auto& n = s.nodes[i];
    o << "    {\"name\": " << json_str(n.name) << ", \"plugin\": " << json_str(n.plugin)
      << ", \"kind\": " << json_str(n.kind) << ", \"scans_in\": " << n.scans_in << ", \"scans_out\": " << n.scans_out
      << ", \"blocks\": " << n.blocks << ", \"dropped_scans\": " << n.dropped_scans
      << ", \"dropped_blocks\": " << n.dropped_blocks << ", \"queue_hwm\": " << n.queue_hwm
      << ", \"queue_capacity\": " << n.queue_capacity << ", \"busy_fraction\": " << n.busy_fraction
      << ", \"gap_scans\": " << n.gap_scans << ", \"drop_seen\": " << n.drop_seen << ", \"disorder\": " << n.disorder
      << ", \"latency_ns\": {\"p50\": " << n.lat_p50_ns << ", \"p99\": " << n.lat_p99_ns
      << ", \"max\": " << n.lat_max_ns << ", \"count\": " << n.lat_count << "}, \"worker\": " << n.worker
      << ", \"fused\": " << (n.fused ? "true" : "false") << ", \"counters\": {";
    for (size_t k = 0; k < n.counters.size(); ++k)
      o << (k ? ", " : "") << json_str(n.counters[k].first) << ": " << counter_text(n.counters[k].second, true);
    o << "}}" << (i + 1 < s.nodes.size() ? "," : "") << "\n";
  }
  o << "  ]\n}\n";
  return o.str();
}

}  // namespace sf
