// SPDX-License-Identifier: Apache-2.0
// What a run reports while it runs and after: its outcome, its error, and
// the snapshot the summary, --stats-json, DDS statistics and the view read
// (any thread; the counters are relaxed atomics).
#include "engine.hpp"

#include <mutex>

namespace sf {

template <class Channel>
Outcome BasicPipeline<Channel>::outcome() const {
  if (!finished()) return Outcome::kRunning;
  if (failed_.load(std::memory_order_acquire)) return Outcome::kFailed;
  if (driver_ended_.load(std::memory_order_acquire)) return Outcome::kCompleted;
  return Outcome::kStopped;
}

template <class Channel>
std::string BasicPipeline<Channel>::error() const {
  std::lock_guard<std::mutex> g(error_mutex_);
  return error_;
}

template <class Channel>
uint64_t BasicPipeline<Channel>::driver_scans() const {
  return nodes_.empty() ? 0 : nodes_[0]->stats.scans_out.load(std::memory_order_relaxed);
}

template <class Channel>
RunSnapshot BasicPipeline<Channel>::snapshot() const {
  RunSnapshot s;
  const int64_t start = start_ns_.load(), stop = end_ns_.load();
  const int64_t end = stop ? stop : now_ns();
  s.elapsed_s = start ? (end - start) / 1e9 : 0.0;
  for (const auto& rt : nodes_) {
    const NodeStats& st = rt->stats;
    NodeSnapshot n{};
    n.name = rt->plan->name;
    n.plugin = rt->plan->plugin;
    n.kind = kind_name(rt->plan->kind);
    n.scans_in = st.scans_in.load(std::memory_order_relaxed);
    n.scans_out = st.scans_out.load(std::memory_order_relaxed);
    n.blocks = st.blocks.load(std::memory_order_relaxed);
    n.dropped_scans = st.dropped_scans.load(std::memory_order_relaxed);
    n.dropped_blocks = st.dropped_blocks.load(std::memory_order_relaxed);
    n.queue_hwm = st.queue_hwm.load(std::memory_order_relaxed);
    n.worker = rt->worker_now.load(std::memory_order_relaxed);
    n.fused = rt->fused_now.load(std::memory_order_relaxed);
    const bool queued = rt->in && !n.fused;  // (a fused node of the balanced run keeps an idle queue)
    n.queue_capacity = queued ? rt->in->ch.capacity() : 0;
    n.queue_depth = queued ? rt->in->ch.size() : 0;
    n.gap_scans = st.gap_scans.load(std::memory_order_relaxed);
    n.drop_seen = st.drop_seen.load(std::memory_order_relaxed);
    n.disorder = st.disorder.load(std::memory_order_relaxed);
    n.busy_ns = st.busy_ns.load(std::memory_order_relaxed);
    n.busy_fraction = s.elapsed_s > 0 ? n.busy_ns / 1e9 / s.elapsed_s : 0;
    n.lat_p50_ns = st.latency.percentile(0.50);
    n.lat_p99_ns = st.latency.percentile(0.99);
    n.lat_max_ns = st.latency.max();
    n.lat_count = st.latency.count();
    n.lat_sum_ns = st.latency.sum();
    st.latency.below_pow2(NodeSnapshot::kLatFirstPow2, n.lat_below, NodeSnapshot::kLatBuckets);
    if (rt->plan->lib) n.counters = rt->plan->lib->counters(rt->plan->inst.get());
    s.nodes.push_back(n);
  }
  s.threads = plan_.threads.text();
  s.balance_moves = balancer_ ? balancer_->moves() : -1;
  s.balance_undone = balancer_ ? balancer_->undone() : 0;
  if (!plan_.calibration.file.empty())
    s.calibration = plan_.calibration.file + " (sha256 " + plan_.calibration.sha256 + ")";
  for (const auto& w : plan_.workers) s.workers.push_back(WorkerSnapshot{w.cpus, w.fifo_priority});
  return s;
}

template Outcome BasicPipeline<LockFreeChannel>::outcome() const;
template std::string BasicPipeline<LockFreeChannel>::error() const;
template uint64_t BasicPipeline<LockFreeChannel>::driver_scans() const;
template RunSnapshot BasicPipeline<LockFreeChannel>::snapshot() const;
template Outcome BasicPipeline<MutexChannel>::outcome() const;
template std::string BasicPipeline<MutexChannel>::error() const;
template uint64_t BasicPipeline<MutexChannel>::driver_scans() const;
template RunSnapshot BasicPipeline<MutexChannel>::snapshot() const;

}  // namespace sf
