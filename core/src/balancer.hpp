// SPDX-License-Identifier: Apache-2.0
// threads: auto's balancer. The run behind the driver is split between two
// workers: the driver's (A) runs seg[0..cut-1], the run's (B) seg[cut..]
// (seg[0] is the driver). The balancer only decides: from costs measured
// over windows it says when one node should cross the cut, and the engine
// moves it (markers on the queues, engine.cpp) and says so. Only A's thread
// calls it, at block boundaries; B's thread reads sample_cpu(), and any
// thread moves() and undone().
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sf {

// A balanced run's nodes sample their CPU time on one block in this many.
constexpr uint32_t kCpuSampleEvery = 8;

class Balancer {
 public:
  enum class Move {
    kNone,
    kPull,  // B's first node onto A
    kPush,  // A's last node onto B
  };
  // A node's counters, as the engine keeps them: CPU time in process() on
  // sampled blocks, the scans of those blocks, and wall time in process().
  struct Counters {
    uint64_t cpu_ns = 0, cpu_scans = 0, busy_ns = 0;
  };

  // decimations[i]: seg[i]'s (seg[0], the driver's, is not used).
  explicit Balancer(const std::vector<uint32_t>& decimations);

  // The driver's reads: one that brought nothing waited (idle); one that
  // brought scans kept A busy for wall_ns. On sampled blocks, the CPU time
  // the driver's reads took and the scans they brought.
  void read_done(bool brought_scans, int64_t wall_ns);
  void read_cpu(uint64_t cpu_ns, uint32_t scans);

  // After each block of scans: whether a window has ended, so decide() is
  // to be called with the counters read now.
  bool window_due(int64_t now_ns);
  // counters[i] for seg[1..] (counters[0] is not read). The move the
  // engine is to make now, at the cut(); after making it, moved().
  Move decide(int64_t now_ns, const std::vector<Counters>& counters, bool stopping);
  void moved(Move m);

  size_t cut() const { return cut_; }
  size_t size() const { return per_driver_scan_.size(); }
  // Whether the run's nodes sample their CPU time: only while a side was
  // at least half busy in the last window (a paced run at 10 kHz pays no
  // system call for it).
  bool sample_cpu() const { return sample_cpu_.load(std::memory_order_relaxed); }
  int moves() const { return moves_.load(std::memory_order_relaxed); }
  int undone() const { return undone_.load(std::memory_order_relaxed); }

 private:
  size_t cut_ = 1;
  int64_t win_start_ = 0;
  uint64_t idle_reads_ = 0, blocks_ = 0;             // in the window; blocks: the driver's, each with scans
  uint64_t read_cpu_ns_ = 0, read_cpu_scans_ = 0;    // the driver's, on sampled blocks
  uint64_t read_wall_ns_ = 0;                        // the driver's reads that brought scans
  std::vector<uint64_t> cpu0_, cpu_scans0_, busy0_;  // each node's counters at the window's start
  std::vector<double> per_driver_scan_;              // scans each node sees per driver scan (1 / decimations before it)
  std::vector<double> cost_;                         // decide()'s: CPU time per driver scan, by node
  int cooldown_ = 0;
  uint64_t window_ = 0;  // windows measured
  // The move on trial (kept only if the slower side got cheaper), and where
  // moves that did not pay are refused until which window, by the cut they
  // left. An undo decided and not yet made: refused until undo_until_.
  bool trial_ = false, trial_pull_ = false;
  double cost_before_ = 0;  // the slower side's CPU time per driver scan before it
  int undone_count_ = 0;
  uint64_t undo_until_ = 0;
  bool undoing_ = false;
  std::vector<uint64_t> pull_refused_until_, push_refused_until_;

  std::atomic<bool> sample_cpu_{false};
  std::atomic<int> moves_{0}, undone_{0};
};

}  // namespace sf
