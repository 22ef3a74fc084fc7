// SPDX-License-Identifier: Apache-2.0
#include "balancer.hpp"

#include <algorithm>

namespace sf {

// The window: how long the costs are averaged over before a move is
// considered, and how many windows pass after a move (its caches settle)
// before the next.
constexpr int64_t kBalanceWindowNs = 50'000'000;
constexpr int kBalanceCooldown = 2;
constexpr uint64_t kBalanceRetryWindows = 20;  // 1 s

Balancer::Balancer(const std::vector<uint32_t>& decimations)
    : cpu0_(decimations.size(), 0),
      cpu_scans0_(decimations.size(), 0),
      busy0_(decimations.size(), 0),
      per_driver_scan_(decimations.size(), 1.0),
      pull_refused_until_(decimations.size(), 0),
      push_refused_until_(decimations.size(), 0) {
  for (size_t i = 2; i < per_driver_scan_.size(); ++i)
    per_driver_scan_[i] = per_driver_scan_[i - 1] / std::max<uint32_t>(1, decimations[i - 1]);
  cost_.reserve(decimations.size());
}

void Balancer::read_done(bool brought_scans, int64_t wall_ns) {
  if (brought_scans)
    read_wall_ns_ += static_cast<uint64_t>(wall_ns);
  else
    ++idle_reads_;
}

void Balancer::read_cpu(uint64_t cpu_ns, uint32_t scans) {
  read_cpu_ns_ += cpu_ns;
  read_cpu_scans_ += scans;
}

bool Balancer::window_due(int64_t now) {
  ++blocks_;
  if (win_start_ == 0) win_start_ = now;
  return now - win_start_ >= kBalanceWindowNs && blocks_ >= 4 * kCpuSampleEvery;
}

// Two measures, over the window:
// - which side is saturated: the wall time its nodes spent in process()
//   (and A's driver in reads that brought scans) over the window, 85% or
//   more, A's only if the driver never waited for data (a board paced at
//   its rate, with time to spare, keeps its worker to itself). Wall time,
//   because a worker preempted by another process is still the bottleneck.
// - what a move would give: CPU time per driver scan, from one block in
//   kCpuSampleEvery while a side was at least half busy in the window
//   before (the driver's reads, each node's process() per scan
//   it sees, times the scans it sees per driver scan: decimation). CPU
//   time, because wall time would charge a node for the preemption.
// A node moves off the saturated side when the costs say that side would
// get 5% cheaper. The costs only propose: they depend on the mapping (the
// node that first touches a block from the other core pays for its cache
// misses; memory bandwidth is shared), so every move is a trial. In the
// first window measured after it, the slower side's cost, as measured now,
// must be at least 2% below what it was before, or the move is undone and
// not tried again from there for kBalanceRetryWindows windows, doubled by
// each move undone (up to 64 times: 64 s). The cut cannot flap. (Not the
// rate of scans: other processes on the machine move it more than a move
// does. Nor queue depths: a woken producer finds a queue that drained
// meanwhile.)
Balancer::Move Balancer::decide(int64_t now, const std::vector<Counters>& counters, bool stopping) {
  const int64_t wall = now - win_start_;
  const size_t k = size();
  std::vector<double>& c = cost_;
  c.assign(k, 0.0);
  bool measured = read_cpu_scans_ > 0;
  if (measured) c[0] = static_cast<double>(read_cpu_ns_) / static_cast<double>(read_cpu_scans_);
  double busy_a = static_cast<double>(read_wall_ns_), busy_b = 0;
  for (size_t i = 1; i < k; ++i) {
    const Counters& n = counters[i];
    if (n.cpu_scans > cpu_scans0_[i])
      c[i] = static_cast<double>(n.cpu_ns - cpu0_[i]) / static_cast<double>(n.cpu_scans - cpu_scans0_[i]) *
             per_driver_scan_[i];
    else
      measured = false;  // no block of it was sampled in the window
    (i < cut_ ? busy_a : busy_b) += static_cast<double>(n.busy_ns - busy0_[i]);
    cpu0_[i] = n.cpu_ns, cpu_scans0_[i] = n.cpu_scans, busy0_[i] = n.busy_ns;
  }
  const bool saturated_a = idle_reads_ == 0 && busy_a >= 0.85 * static_cast<double>(wall);
  const bool saturated_b = busy_b >= 0.85 * static_cast<double>(wall);
  sample_cpu_.store(std::max(busy_a, busy_b) >= 0.5 * static_cast<double>(wall), std::memory_order_relaxed);
  ++window_;
  win_start_ = now;
  idle_reads_ = blocks_ = read_cpu_ns_ = read_cpu_scans_ = read_wall_ns_ = 0;
  if (cooldown_ > 0) {
    --cooldown_;
    return Move::kNone;
  }
  if (!measured || stopping) return Move::kNone;
  double ca = 0, cb = 0;
  for (size_t i = 0; i < k; ++i) (i < cut_ ? ca : cb) += c[i];
  if (trial_) {
    trial_ = false;
    if (std::max(ca, cb) <= 0.98 * cost_before_) return Move::kNone;  // kept
    undoing_ = true;
    undo_until_ = window_ + (kBalanceRetryWindows << std::min(undone_count_, 6));
    return trial_pull_ ? Move::kPush : Move::kPull;
  }
  bool to_a = false, to_b = false;
  if (saturated_b && cb > ca && cut_ + 1 < k && window_ >= pull_refused_until_[cut_]) {
    const double h = c[cut_];
    to_a = std::max(ca + h, cb - h) < 0.95 * cb;
  } else if (saturated_a && ca > cb && cut_ > 1 && window_ >= push_refused_until_[cut_]) {
    const double t = c[cut_ - 1];
    to_b = std::max(ca - t, cb + t) < 0.95 * ca;
  }
  if (!to_a && !to_b) return Move::kNone;
  trial_ = true;
  trial_pull_ = to_a;
  cost_before_ = std::max(ca, cb);
  return to_a ? Move::kPull : Move::kPush;
}

void Balancer::moved(Move m) {
  if (m == Move::kNone) return;
  cut_ = m == Move::kPull ? cut_ + 1 : cut_ - 1;
  moves_.fetch_add(1, std::memory_order_relaxed);
  cooldown_ = kBalanceCooldown;
  if (!undoing_) return;
  // An undone move is refused from the cut it left, the one restored now.
  (m == Move::kPush ? pull_refused_until_ : push_refused_until_)[cut_] = undo_until_;
  undoing_ = false;
  ++undone_count_;
  undone_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace sf
