// SPDX-License-Identifier: Apache-2.0
// Per-node statistics. Every counter has a single writer (the node's own
// thread, or the producer of its input edge for drops), so writers use
// relaxed load+store rather than read-modify-write; readers (the status
// line, the summary) take relaxed snapshots that may be a block behind.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace sf {

// Log-linear histogram of nanoseconds: 16 sub-buckets per power of two, so a
// percentile is reported within 1/16 (6%) of its true value.
class LatencyHistogram {
 public:
  static constexpr int kSub = 16;
  static constexpr int kBuckets = 64 * kSub;

  void record(int64_t ns) {
    const uint64_t v = ns < 0 ? 0 : static_cast<uint64_t>(ns);
    auto& b = buckets_[bucket(v)];
    b.store(b.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    count_.store(count_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    sum_.store(sum_.load(std::memory_order_relaxed) + v, std::memory_order_relaxed);
    if (v > max_.load(std::memory_order_relaxed)) max_.store(v, std::memory_order_relaxed);
  }
  uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  uint64_t max() const { return max_.load(std::memory_order_relaxed); }
  uint64_t sum() const { return sum_.load(std::memory_order_relaxed); }
  // below[k] = values < 2^(first_pow2 + k), for k < n: exact, since every
  // power of two is a bucket edge.
  void below_pow2(int first_pow2, uint64_t* below, int n) const;
  // Upper edge of the bucket holding quantile q (0..1); 0 if empty.
  uint64_t percentile(double q) const;

  static int bucket(uint64_t v) {
    if (v < kSub) return static_cast<int>(v);
    const int e = 63 - __builtin_clzll(v);  // e >= 4
    const int sub = static_cast<int>((v >> (e - 4)) & (kSub - 1));
    const int idx = (e - 3) * kSub + sub;
    return idx < kBuckets ? idx : kBuckets - 1;
  }
  static uint64_t bucket_upper(int idx) {
    if (idx < kSub) return static_cast<uint64_t>(idx);
    const int e = idx / kSub + 3;
    const int sub = idx % kSub;
    return ((static_cast<uint64_t>(kSub + sub) + 1) << (e - 4)) - 1;
  }

 private:
  std::atomic<uint64_t> buckets_[kBuckets] = {};
  std::atomic<uint64_t> count_{0};
  std::atomic<uint64_t> max_{0};
  std::atomic<uint64_t> sum_{0};
};

inline void bump(std::atomic<uint64_t>& c, uint64_t by = 1) {
  c.store(c.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
}

struct NodeStats {
  std::atomic<uint64_t> scans_in{0}, scans_out{0}, blocks{0};
  std::atomic<uint64_t> busy_ns{0};
  std::atomic<uint64_t> dropped_scans{0}, dropped_blocks{0};  // evicted from this node's input edge
  std::atomic<uint64_t> queue_hwm{0};                         // of this node's input edge, blocks
  std::atomic<uint64_t> gap_scans{0};                         // sinks: scans the driver lost (sequence gaps it saw)
  std::atomic<uint64_t> drop_seen{0};                         // sinks: scans missing because we dropped them
  std::atomic<uint64_t> disorder{0};                          // sinks: scans whose sequence went backwards
  LatencyHistogram latency;  // acquisition -> done at this node, oldest scan of each block
};

struct NodeSnapshot {
  std::string name, plugin, kind;
  uint64_t scans_in, scans_out, blocks, dropped_scans, dropped_blocks, queue_hwm, queue_capacity;
  uint64_t queue_depth;
  uint64_t gap_scans, drop_seen, disorder;
  double busy_fraction;
  uint64_t busy_ns;
  uint64_t lat_p50_ns, lat_p99_ns, lat_max_ns, lat_count, lat_sum_ns;
  static constexpr int kLatFirstPow2 = 10, kLatBuckets = 24;  // as sf_node_stats.lat_below
  uint64_t lat_below[kLatBuckets];
  int worker = 0;                                        // the worker thread that runs it
  bool fused = false;                                    // on its producer's worker, with no queue
  std::vector<std::pair<std::string, double>> counters;  // the node's own (ABI 2.1), in its order
};

struct WorkerSnapshot {
  std::vector<int> cpus;  // affinity ({}: any)
  int fifo_priority = 0;  // 0: SCHED_OTHER
};

struct RunSnapshot {
  double elapsed_s = 0;
  std::vector<NodeSnapshot> nodes;
  std::string threads;                   // the graph's threads: setting
  std::string calibration;               // the calibration in force: "file (sha256 ...)", "" for none
  int reloads = 0, reloads_refused = 0;  // SIGHUP reloads accepted and refused (strainflow run)
  std::vector<WorkerSnapshot> workers;
  // threads: auto's moves of the cut behind the driver (-1: no run to balance).
  int balance_moves = -1;
  int balance_undone = 0;  // of those, moves back after one that did not make the slower side cheaper
};

// Which node runs on which worker, CPU and priority: a few lines.
std::string format_workers(const RunSnapshot& s);
// A worker's settings as format_workers says them: "any CPU", "CPU 0",
// "CPUs 0,1"; "SCHED_OTHER", "SCHED_FIFO 80".
std::string cpus_text(const std::vector<int>& cpus);
std::string policy_text(int fifo_priority);

std::string format_summary(const RunSnapshot& s);
std::string format_status_line(const RunSnapshot& s, double rate);
std::string to_json(const RunSnapshot& s, const std::string& outcome, const std::string& graph);

}  // namespace sf
