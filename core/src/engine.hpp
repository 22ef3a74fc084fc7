// SPDX-License-Identifier: Apache-2.0
// The engine: a block pool allocated at start, worker threads that run the
// nodes graph_schedule.cpp gave them (fused runs with no queue between
// their nodes), bounded lock-free SPSC queues between workers (one per
// consumer), the run behind the driver balanced while it runs (auto), and
// a clean drain on stop so nothing acquired is lost.
#pragma once

#include <strainflow/parker.hpp>

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "balancer.hpp"
#include "block_arena.hpp"
#include "channel.hpp"
#include "plan.hpp"
#include "stats.hpp"

namespace sf {

// Host-side block: the plugin-visible sf_block plus bookkeeping.
struct Block {
  sf_block b{};
  std::atomic<int32_t> refs{0};  // consumers still holding it; 0 = free
  uint64_t lost_first = 0;       // cumulative scans the driver lost, up to scan 0
  uint64_t lost_last = 0;        // ... up to scan n-1
  uint64_t run_first_seq = 0;    // sequence number of the run's first scan
  uint64_t seq_stride = 1;       // sequence step between kept scans (after decimation)
};

struct RunLimits {
  uint64_t max_scans = 0;  // 0 = unlimited
  // A reload's new driver: if its first sequence number is not past this
  // one, its numbers are moved on to continue after it (sinks carried over
  // see one sequence). < 0: no run before.
  int64_t continue_after_seq = -1;
};

enum class Outcome { kRunning, kCompleted, kStopped, kFailed };

// Channel: LockFreeChannel in production; MutexChannel for the benchmark's
// baseline. Both instantiations live in engine.cpp.
template <class Channel>
class BasicPipeline {
 public:
  BasicPipeline(GraphPlan& plan, RunLimits limits = {});
  ~BasicPipeline();
  BasicPipeline(const BasicPipeline&) = delete;
  BasicPipeline& operator=(const BasicPipeline&) = delete;

  void start();         // plugin start() for every node, then the threads; throws on failure
  void request_stop();  // the driver stops; every queue drains
  bool finished() const { return running_threads_.load(std::memory_order_acquire) == 0; }
  void join();

  Outcome outcome() const;
  std::string error() const;  // "node 'x' (plugin y): cause" when failed
  RunSnapshot snapshot() const;
  uint64_t driver_scans() const;
  // The driver's last sequence number after join() (-1: none).
  int64_t last_seq() const { return last_seq_; }

 private:
  struct Edge {
    explicit Edge(size_t depth) : ch(depth) {}
    Channel ch;
    EdgePolicy policy = EdgePolicy::kBlock;
  };
  struct Runtime {
    NodePlan* plan = nullptr;
    Edge* in = nullptr;
    std::vector<Edge*> outs;
    NodeStats stats;
    std::thread thread;
    size_t pool_cursor = 0;           // where this allocator's next pool search starts
    std::vector<uint32_t> keep;       // decimating stages: indices of the kept scans
    Runtime* next = nullptr;          // the node fused behind this one (same thread, no queue)
    std::vector<Runtime*> out_nodes;  // the consumer behind each of `outs`
    // The balanced run (plan.balance_run): its neighbours, the driver
    // before the first. Which worker runs the node now, and whether fused
    // (read by snapshot(); the cut moves at run time).
    Runtime* seg_prev = nullptr;
    Runtime* seg_next = nullptr;
    std::atomic<int> worker_now{0};
    std::atomic<bool> fused_now{false};
    // Its CPU time in process() (not wall time: a worker preempted by
    // another process costs nothing), sampled on one block in
    // kCpuSampleEvery, and the scans of those blocks: the balancer's costs.
    std::atomic<uint64_t> cpu_ns{0}, cpu_scans{0};
    uint32_t cpu_tick = 0;
    // The node's own state in handle(): only the worker running it touches
    // it (a move hands it over with release/acquire: engine.cpp).
    bool failed = false, seen = false;
    uint64_t last_seq = 0, last_lost = 0;
    char err[1024] = {};
  };

  // Any thread may allocate (the driver; decimating stages for their output).
  // `until_stop`: give up (nullptr) once a stop is requested; otherwise wait
  // for a block however long the drain takes.
  Block* acquire_block(size_t& cursor, bool until_stop);
  Block* decimate(Runtime& node, const Block& in);
  void release(Block* b);
  void emit(Runtime& node, Block* b);
  void close_outputs(Runtime& node);
  void fail(Runtime& node, const std::string& why);
  // The driver's sequence numbers across blocks: gaps it left, and the
  // offset a reload's new driver continues after.
  struct DriverSeq {
    uint64_t produced = 0, lost_total = 0, expected = 0, run_first = 0, seq_offset = 0;
    bool have_first = false;
  };
  void driver_loop(Runtime& node);
  bool fill_block(Runtime& node, sf_block& b, uint32_t limit);  // false: the driver ended or failed
  void number_block(Runtime& node, Block& blk, DriverSeq& s);
  void consumer_loop(Runtime& node);
  void handle(Runtime& node, Block* blk);  // one block through one node, then on (emit)
  void finish(Runtime& node);              // end of input: flush, stop, close; then the fused node behind
  void worker_main(const WorkerPlan& w);
  void account_sink(Runtime& node, const Block& b, uint64_t& last_seq, uint64_t& last_lost, bool& seen);

  // threads: auto's balancing of the run behind the driver (balancer.hpp
  // decides; rebalance(), pull() and push() move the cut). Only the
  // driver's worker (A) touches these: it runs seg_[0..cut-1], the run's
  // worker (B) seg_[cut..].
  void rebalance();
  void pull();  // B's first node onto A
  void push();  // A's last node onto B

  GraphPlan& plan_;
  RunLimits limits_;
  std::vector<std::unique_ptr<Edge>> edges_;
  std::vector<std::unique_ptr<Runtime>> nodes_;
  std::unique_ptr<BlockArena> arena_;
  std::unique_ptr<Block[]> blocks_;
  size_t n_blocks_ = 0;
  Parker pool_parker_;                  // allocators waiting for a free block
  std::unique_ptr<Balancer> balancer_;  // null: nothing to balance
  std::vector<Runtime*> seg_;           // the balanced run, the driver first
  int worker_a_ = 0, worker_b_ = 1;
  uint64_t acks_wanted_ = 0;
  std::vector<Balancer::Counters> counters_;  // rebalance()'s
  // Markers on a queue into the balanced run (never a real block): "give
  // your first node to the producer" and "your producer's last node is now
  // yours". B counts the first kind it has obeyed in moves_acked_.
  Block pull_marker_, push_marker_;
  std::atomic<uint64_t> moves_acked_{0};

  std::atomic<bool> stop_{false};
  std::atomic<int> running_threads_{0};
  std::atomic<bool> failed_{false};
  std::atomic<bool> driver_ended_{false};
  mutable std::mutex error_mutex_;  // only on the failure path
  std::string error_;
  // Atomic: snapshot() may run on a sink's own thread (ABI 1.4 host stats)
  // while join() sets the end.
  std::atomic<int64_t> start_ns_{0};
  std::atomic<int64_t> end_ns_{0};
  bool started_ = false;
  int64_t last_seq_ = -1;  // written by the driver's thread before it ends
};

using Pipeline = BasicPipeline<LockFreeChannel>;
using MutexPipeline = BasicPipeline<MutexChannel>;

int64_t now_ns();

}  // namespace sf
