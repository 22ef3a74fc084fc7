// SPDX-License-Identifier: Apache-2.0
#include "engine.hpp"

#include <pthread.h>

#include <strainflow/plugin.hpp>

#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <thread>

#include "machine.hpp"

namespace sf {

// Below this, a driver asked to wait would sleep past the flush deadline
// (timer wake-up latency on a loaded machine is tens of microseconds).
constexpr int64_t kMinDriverWaitNs = 30'000;

int64_t now_ns() { return sf::mono_ns(); }

namespace {
// The calling thread's CPU time (a system call: the balancer samples it).
int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

template <class Channel>
BasicPipeline<Channel>::BasicPipeline(GraphPlan& plan, RunLimits limits) : plan_(plan), limits_(limits) {
  const size_t nn = plan_.nodes.size();
  for (size_t i = 0; i < nn; ++i) {
    auto rt = std::make_unique<Runtime>();
    rt->plan = &plan_.nodes[i];
    if (rt->plan->decimation > 1) rt->keep.resize(plan_.block_size);
    const bool balanced =
        std::find(plan_.balance_run.begin(), plan_.balance_run.end(), static_cast<int>(i)) != plan_.balance_run.end();
    // (A node of the balanced run keeps a queue while fused: the cut may
    // move to it.)
    if (rt->plan->input >= 0 && (!rt->plan->fused || balanced)) {
      auto e = std::make_unique<Edge>(rt->plan->in_depth);
      e->policy = rt->plan->in_policy;
      rt->in = e.get();
      edges_.push_back(std::move(e));
    }
    nodes_.push_back(std::move(rt));
  }
  for (size_t i = 0; i < nn; ++i) {
    for (int c : plan_.nodes[i].consumers) {
      if (plan_.nodes[c].fused) nodes_[i]->next = nodes_[c].get();  // (a fused node is its producer's only consumer)
      // A fused node's queue (the balanced run's) is used only once the
      // cut moves there: emit() calls `next` while it is set.
      if (nodes_[c]->in) {
        nodes_[i]->outs.push_back(nodes_[c]->in);
        nodes_[i]->out_nodes.push_back(nodes_[c].get());
      }
    }
    nodes_[i]->worker_now.store(std::max(0, plan_.nodes[i].worker), std::memory_order_relaxed);
    nodes_[i]->fused_now.store(plan_.nodes[i].fused, std::memory_order_relaxed);
  }
  if (!plan_.balance_run.empty()) {
    seg_.push_back(nodes_[0].get());
    for (int k : plan_.balance_run) seg_.push_back(nodes_[k].get());
    std::vector<uint32_t> decimations;
    for (size_t i = 1; i < seg_.size(); ++i) seg_[i]->seg_prev = seg_[i - 1], seg_[i - 1]->seg_next = seg_[i];
    for (const Runtime* r : seg_) decimations.push_back(r->plan->decimation);
    worker_a_ = plan_.nodes[0].worker;
    worker_b_ = plan_.nodes[plan_.balance_run[0]].worker;
    balancer_ = std::make_unique<Balancer>(decimations);
    counters_.resize(seg_.size());
  }
  // A plan not scheduled (built by hand): a worker per node.
  if (plan_.workers.empty())
    for (size_t i = 0; i < nn; ++i) plan_.workers.push_back(WorkerPlan{{static_cast<int>(i)}, {}, 0});

  n_blocks_ = plan_.pool_blocks;  // sized by the graph loader
  arena_ = std::make_unique<BlockArena>(n_blocks_, plan_.block_size, plan_.column_names.size(), plan_.n_flag_columns);
  blocks_ = std::make_unique<Block[]>(n_blocks_);
  for (size_t i = 0; i < n_blocks_; ++i) blocks_[i].b = arena_->block(i);
}

template <class Channel>
BasicPipeline<Channel>::~BasicPipeline() {
  if (started_) {
    request_stop();
    join();
  }
}

template <class Channel>
void BasicPipeline<Channel>::start() {
  char buf[1024];
  sf_error_sink err{buf, sizeof buf};
  // A start that fails stops the nodes already started (nodes_[from..]),
  // their own errors set aside for the one that caused it.
  const auto stop_started = [this](size_t from) {
    for (size_t j = 0; j < nodes_.size(); ++j) {
      if (j < from && !nodes_[j]->plan->carried_in) continue;  // (a carried node was started before)
      char b2[256];
      sf_error_sink e2{b2, sizeof b2};
      nodes_[j]->plan->lib->desc().stop(nodes_[j]->plan->inst.get(), &e2);
    }
  };
  // Sinks first, the driver last, so nothing is produced before it can land.
  for (size_t k = nodes_.size(); k-- > 0;) {
    Runtime& n = *nodes_[k];
    buf[0] = '\0';
    if (n.plan->carried_in) continue;  // started by the run before a reload
    if (n.plan->lib->desc().start(n.plan->inst.get(), &err) != SF_OK) {
      stop_started(k + 1);
      throw std::runtime_error("node '" + n.plan->name + "' (plugin " + n.plan->plugin + ") failed to start: " + buf);
    }
  }
  // lock_memory: every page of the process, the block pool among them,
  // resident and locked before the first scan (mlockall faults them in).
  if (plan_.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int e = errno;
    stop_started(0);
    throw std::runtime_error(std::string("lock_memory: mlockall failed: ") + std::strerror(e));
  }
  start_ns_ = now_ns();
  started_ = true;
  plan_.host->attach([this] { return snapshot(); });
  running_threads_.store(static_cast<int>(plan_.workers.size()), std::memory_order_release);
  for (const WorkerPlan& w : plan_.workers) {
    Runtime* head = nodes_[w.nodes[0]].get();
    head->thread = std::thread([this, &w] {
      worker_main(w);
      running_threads_.fetch_sub(1, std::memory_order_acq_rel);
    });
  }
}

// A worker: its CPUs and priority, then its head node's loop (which runs
// the nodes fused behind it).
template <class Channel>
void BasicPipeline<Channel>::worker_main(const WorkerPlan& w) {
  Runtime& head = *nodes_[w.nodes[0]];
  // Named by its first node ("sf:acquire"), so top -H and ps -L tell the
  // workers apart (the kernel keeps 15 bytes).
  pthread_setname_np(pthread_self(), ("sf:" + head.plan->name).substr(0, 15).c_str());
  const std::string why = apply_thread_settings(w.cpus, w.fifo_priority);
  // Refused by the system after validation allowed it (limits changed):
  // the run stops rather than running without what the graph asked for. The
  // loop below then sees the stop at once and stops, flushes and closes as
  // at any end.
  if (!why.empty()) fail(head, why);
  if (head.plan->kind == SF_KIND_DRIVER)
    driver_loop(head);
  else
    consumer_loop(head);
}

template <class Channel>
void BasicPipeline<Channel>::request_stop() {
  stop_.store(true, std::memory_order_release);
  pool_parker_.wake();
}

template <class Channel>
void BasicPipeline<Channel>::join() {
  for (auto& n : nodes_)
    if (n->thread.joinable()) n->thread.join();
  if (!end_ns_.load()) end_ns_.store(now_ns());
  if (started_) plan_.host->detach(snapshot());
  started_ = false;
}

template <class Channel>
void BasicPipeline<Channel>::fail(Runtime& node, const std::string& why) {
  {
    std::lock_guard<std::mutex> g(error_mutex_);
    if (error_.empty()) error_ = "node '" + node.plan->name + "' (plugin " + node.plan->plugin + "): " + why;
  }
  failed_.store(true, std::memory_order_release);
  request_stop();
}

// A round-robin scan of the refcounts from the caller's own cursor; a free
// block is claimed by CAS 0 -> 1, so several allocators never share one.
template <class Channel>
Block* BasicPipeline<Channel>::acquire_block(size_t& cursor, bool until_stop) {
  Block* found = nullptr;
  auto try_find = [&] {
    for (size_t k = 0; k < n_blocks_; ++k) {
      const size_t at = (cursor + k) % n_blocks_;
      Block& b = blocks_[at];
      int32_t free = 0;
      // Acquire pairs with the last consumer's release in release(): its
      // reads of the block are complete before we overwrite it.
      if (b.refs.load(std::memory_order_relaxed) == 0 &&
          b.refs.compare_exchange_strong(free, 1, std::memory_order_acquire, std::memory_order_relaxed)) {
        cursor = (at + 1) % n_blocks_;
        found = &b;
        return true;
      }
    }
    return false;
  };
  if (try_find()) return found;
  pool_parker_.wait_until([&] { return try_find() || (until_stop && stop_.load(std::memory_order_acquire)); });
  return found;
}

template <class Channel>
void BasicPipeline<Channel>::release(Block* b) {
  // acq_rel: the release orders this consumer's reads before the driver's
  // reuse; the acquire makes the last holder see the others' releases.
  if (b->refs.fetch_sub(1, std::memory_order_acq_rel) == 1) pool_parker_.wake();
}

template <class Channel>
void BasicPipeline<Channel>::emit(Runtime& node, Block* b) {
  if (node.next) {
    handle(*node.next, b);  // fused: the same thread, no queue
    return;
  }
  if (node.outs.empty()) {
    release(b);
    return;
  }
  // We hold one reference; hand one to each consumer.
  if (node.outs.size() > 1) b->refs.fetch_add(static_cast<int32_t>(node.outs.size() - 1), std::memory_order_relaxed);
  for (size_t k = 0; k < node.outs.size(); ++k) {
    Edge& e = *node.outs[k];
    Runtime& consumer = *node.out_nodes[k];
    if (e.policy == EdgePolicy::kDrop) {
      e.ch.push_evicting(b, [&](Block* old) {
        bump(consumer.stats.dropped_scans, old->b.n);
        bump(consumer.stats.dropped_blocks);
        release(old);
      });
    } else {
      e.ch.push(b);
    }
    const uint64_t depth = e.ch.size();
    if (depth > consumer.stats.queue_hwm.load(std::memory_order_relaxed))
      consumer.stats.queue_hwm.store(depth, std::memory_order_relaxed);
  }
}

template <class Channel>
void BasicPipeline<Channel>::close_outputs(Runtime& node) {
  for (Edge* e : node.outs) e->ch.close();
}

// Reads into `b` until it holds `limit` scans, its first scan is
// max_latency old, the driver ends or a stop is requested.
template <class Channel>
bool BasicPipeline<Channel>::fill_block(Runtime& node, sf_block& b, uint32_t limit) {
  const sf_plugin_descriptor& d = node.plan->lib->desc();
  char buf[1024];
  sf_error_sink err{buf, sizeof buf};
  int64_t first_host_ns = 0;
  while (b.n < limit) {
    const int64_t now = now_ns();
    int64_t timeout = 5'000'000;  // bound the wait so a stop is seen promptly
    if (b.n > 0) timeout = std::min<int64_t>(timeout, first_host_ns + plan_.max_latency_ns - now);
    // A wait shorter than the OS can sleep would overshoot the deadline:
    // pass the partial block on now instead.
    if (b.n > 0 && timeout < kMinDriverWaitNs) break;
    if (timeout < 0) timeout = 0;
    buf[0] = '\0';
    const uint32_t before = b.n;
    const int rc = d.read(node.plan->inst.get(), &b, limit - b.n, timeout, &err);
    if (balancer_) balancer_->read_done(b.n != before, now_ns() - now);
    if (rc < 0) {
      fail(node, buf[0] ? buf : "read failed");
      return false;
    }
    if (b.n > limit) b.n = limit;  // a driver that overfills is clamped
    if (before == 0 && b.n > 0) first_host_ns = now_ns();
    if (rc == SF_END) {
      driver_ended_.store(true, std::memory_order_release);
      return false;
    }
    if (stop_.load(std::memory_order_acquire)) break;
    if (b.n > 0 && now_ns() - first_host_ns >= plan_.max_latency_ns) break;
  }
  return true;
}

// Sequence bookkeeping: gaps the driver left are counted here, once, and
// carried in the block so every sink can tell them from our drops.
template <class Channel>
void BasicPipeline<Channel>::number_block(Runtime& node, Block& blk, DriverSeq& s) {
  sf_block& b = blk.b;
  uint32_t* flags = b.flags + static_cast<size_t>(node.plan->flag_col) * b.capacity;
  if (!s.have_first && b.n > 0 && limits_.continue_after_seq >= 0 &&
      b.seq[0] <= static_cast<uint64_t>(limits_.continue_after_seq))
    s.seq_offset = static_cast<uint64_t>(limits_.continue_after_seq) + 1 - b.seq[0];
  if (s.seq_offset)
    for (uint32_t i = 0; i < b.n; ++i) b.seq[i] += s.seq_offset;
  for (uint32_t i = 0; i < b.n; ++i) {
    if (!s.have_first) {
      s.have_first = true;
      s.run_first = s.expected = b.seq[i];
    }
    if (b.seq[i] > s.expected) {
      s.lost_total += b.seq[i] - s.expected;
      flags[i] |= SF_FLAG_GAP_BEFORE;
    } else if (b.seq[i] < s.expected) {
      bump(node.stats.disorder, 1);  // backwards or repeated: counted per scan, at the source
    }
    if (i == 0) blk.lost_first = s.lost_total;
    if (b.seq[i] >= s.expected) s.expected = b.seq[i] + 1;
  }
  blk.lost_last = s.lost_total;
  blk.run_first_seq = s.run_first;
}

template <class Channel>
void BasicPipeline<Channel>::driver_loop(Runtime& node) {
  DriverSeq seq;
  bool ended = false;
  const uint32_t cap = plan_.block_size;
  const size_t stride = blocks_[0].b.capacity;
  while (!ended && !stop_.load(std::memory_order_acquire)) {
    Block* blk = acquire_block(node.pool_cursor, true);
    if (!blk) break;  // stop requested while the pool was empty
    blk->seq_stride = 1;
    sf_block& b = blk->b;
    b.n = 0;
    std::fill(b.flags, b.flags + std::max<size_t>(1, plan_.n_flag_columns) * stride, 0u);
    uint32_t limit = cap;
    const bool sample_cpu = balancer_ && balancer_->sample_cpu() && (++node.cpu_tick % kCpuSampleEvery) == 0;
    const int64_t cpu_start = sample_cpu ? thread_cpu_ns() : 0;
    if (limits_.max_scans) limit = static_cast<uint32_t>(std::min<uint64_t>(cap, limits_.max_scans - seq.produced));
    ended = !fill_block(node, b, limit);
    number_block(node, *blk, seq);
    if (sample_cpu) balancer_->read_cpu(static_cast<uint64_t>(thread_cpu_ns() - cpu_start), b.n);
    seq.produced += b.n;
    if (limits_.max_scans && seq.produced >= limits_.max_scans) {
      ended = true;
      driver_ended_.store(true, std::memory_order_release);
    }
    if (b.n == 0) {
      release(blk);
      continue;
    }
    bump(node.stats.scans_out, b.n);
    bump(node.stats.blocks);
    node.stats.latency.record(now_ns() - b.t_ns[0]);
    emit(node, blk);
    if (balancer_ && !ended) rebalance();  // (after a block of scans: an empty one is released above)
  }
  last_seq_ = seq.have_first ? static_cast<int64_t>(seq.expected) - 1 : limits_.continue_after_seq;
  char buf[1024] = "";
  sf_error_sink err{buf, sizeof buf};
  if (!node.plan->carry_out && node.plan->lib->desc().stop(node.plan->inst.get(), &err) != SF_OK)
    fail(node, std::string("stop failed: ") + buf);
  close_outputs(node);
  if (node.next) finish(*node.next);
}

template <class Channel>
void BasicPipeline<Channel>::account_sink(Runtime& node, const Block& blk, uint64_t& last_seq, uint64_t& last_lost,
                                          bool& seen) {
  const sf_block& b = blk.b;
  if (b.n == 0) return;
  const uint64_t first = b.seq[0];
  // After decimation by D the kept scans are D sequence numbers apart; gaps
  // are counted in the board's scans, drops in this sink's. (When the board
  // and a drop both lose scans between two blocks, the board is credited
  // first: at stride 1 the split is exact.)
  const uint64_t stride = blk.seq_stride;
  uint64_t expected = seen ? last_seq + stride : blk.run_first_seq;
  if (first < expected) {
    bump(node.stats.disorder, 1);
  } else {
    const uint64_t missing = (first - expected) / stride;      // scans this sink would have had
    const uint64_t lost_between = blk.lost_first - last_lost;  // what the driver itself lost in the jump
    bump(node.stats.gap_scans, lost_between);
    if (missing > lost_between) bump(node.stats.drop_seen, missing - lost_between);
  }
  bump(node.stats.gap_scans, blk.lost_last - blk.lost_first);  // gaps inside the block
  last_seq = b.seq[b.n - 1];
  last_lost = blk.lost_last;
  seen = true;
}

template <class Channel>
void BasicPipeline<Channel>::handle(Runtime& node, Block* blk) {
  // pop() acquired the producer's push (or the producer is this thread):
  // every column written upstream is visible now.
  const sf_plugin_descriptor& d = node.plan->lib->desc();
  sf_error_sink err{node.err, sizeof node.err};
  const uint32_t n = blk->b.n;
  bump(node.stats.scans_in, n);
  if (node.failed) {
    release(blk);  // keep draining so upstream never blocks on us
    return;
  }
  if (node.plan->kind == SF_KIND_SINK) account_sink(node, *blk, node.last_seq, node.last_lost, node.seen);
  const bool sample_cpu =
      node.seg_prev && balancer_->sample_cpu() && (++node.cpu_tick % kCpuSampleEvery) == 0;  // (the balanced run's)
  const int64_t c0 = sample_cpu ? thread_cpu_ns() : 0;
  const int64_t t0 = now_ns();
  node.err[0] = '\0';
  const int rc = d.process(node.plan->inst.get(), &blk->b, &err);
  const int64_t t1 = now_ns();
  bump(node.stats.busy_ns, static_cast<uint64_t>(t1 - t0));
  if (sample_cpu) {
    bump(node.cpu_ns, static_cast<uint64_t>(thread_cpu_ns() - c0));
    bump(node.cpu_scans, n);
  }
  if (rc < 0) {
    node.failed = true;
    fail(node, node.err[0] ? node.err : "process failed");
    release(blk);
    return;
  }
  bump(node.stats.blocks);
  node.stats.latency.record(t1 - blk->b.t_ns[0]);
  if (node.plan->decimation > 1) {
    Block* out = decimate(node, *blk);
    release(blk);
    if (!out) return;  // no kept scan in this block
    bump(node.stats.scans_out, out->b.n);
    emit(node, out);
    return;
  }
  bump(node.stats.scans_out, n);
  emit(node, blk);
}

template <class Channel>
void BasicPipeline<Channel>::finish(Runtime& node) {
  const sf_plugin_descriptor& d = node.plan->lib->desc();
  sf_instance* inst = node.plan->inst.get();
  sf_error_sink err{node.err, sizeof node.err};
  if (node.plan->kind == SF_KIND_SINK && d.flush) {
    node.err[0] = '\0';
    if (d.flush(inst, &err) != SF_OK) fail(node, std::string("flush failed: ") + node.err);
  }
  node.err[0] = '\0';
  if (!node.plan->carry_out && d.stop(inst, &err) != SF_OK) fail(node, std::string("stop failed: ") + node.err);
  close_outputs(node);
  if (node.next) finish(*node.next);
}

// A worker's loop over its head's queue. In the balanced run the head
// changes when a marker arrives (balance() below): the producer takes the
// head (this worker lets go of it, then goes on from the node behind it)
// or gives this worker its own last node (whose queue comes next).
template <class Channel>
void BasicPipeline<Channel>::consumer_loop(Runtime& first) {
  Runtime* head = &first;
  for (Block* blk = nullptr; head->in->ch.pop(blk);) {
    if (blk == &pull_marker_) {
      Runtime* h = head;
      h->next = nullptr;  // on the producer's worker it emits into the queue of the node behind it
      head = h->seg_next;
      // Release: every write this worker made to h's state (and its plugin
      // instance) happens-before the producer runs h.
      moves_acked_.fetch_add(1, std::memory_order_release);
      continue;
    }
    if (blk == &push_marker_) {
      head = head->seg_prev;  // its state came with the marker (the queue's release/acquire)
      continue;
    }
    handle(*head, blk);
  }
  finish(*head);
}

// At a block boundary, on A: at a window's end the balanced run's
// counters go to the balancer, and the move it decides is made.
template <class Channel>
void BasicPipeline<Channel>::rebalance() {
  Balancer& z = *balancer_;
  const int64_t now = now_ns();
  if (!z.window_due(now)) return;
  for (size_t i = 1; i < seg_.size(); ++i) {
    const Runtime& r = *seg_[i];
    counters_[i] =
        Balancer::Counters{r.cpu_ns.load(std::memory_order_relaxed), r.cpu_scans.load(std::memory_order_relaxed),
                           r.stats.busy_ns.load(std::memory_order_relaxed)};
  }
  const Balancer::Move m = z.decide(now, counters_, stop_.load(std::memory_order_acquire));
  if (m == Balancer::Move::kPull)
    pull();
  else if (m == Balancer::Move::kPush)
    push();
  z.moved(m);
}

// B's head onto A: a marker into its queue, then wait until B has run
// every block before it and let go (moves_acked_); from then on A runs it
// fused and it emits into the queue of the node behind it, B's new head.
template <class Channel>
void BasicPipeline<Channel>::pull() {
  const size_t cut = balancer_->cut();
  Runtime& h = *seg_[cut];
  h.in->ch.push(&pull_marker_);
  ++acks_wanted_;
  // Acquire: pairs with B's release; h's state is ours from here. B drains
  // at most a queue's worth of blocks first.
  for (int spins = 0; moves_acked_.load(std::memory_order_acquire) < acks_wanted_; ++spins) {
    if (spins < 64)
      std::this_thread::yield();
    else
      std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
  seg_[cut - 1]->next = &h;
  h.worker_now.store(worker_a_, std::memory_order_relaxed);
  h.fused_now.store(true, std::memory_order_relaxed);
  seg_[cut + 1]->fused_now.store(false, std::memory_order_relaxed);
}

// A's last node onto B: it is set to run fused before B's head, then a
// marker into B's head's queue, behind the node's last output, hands it
// over (the push releases its state); A's new last node emits into its
// queue. No wait: B takes the node when it reaches the marker.
template <class Channel>
void BasicPipeline<Channel>::push() {
  const size_t cut = balancer_->cut();
  Runtime& t = *seg_[cut - 1];
  Runtime& h = *seg_[cut];
  t.next = &h;
  t.worker_now.store(worker_b_, std::memory_order_relaxed);
  t.fused_now.store(false, std::memory_order_relaxed);
  h.fused_now.store(true, std::memory_order_relaxed);
  h.in->ch.push(&push_marker_);
  seg_[cut - 2]->next = nullptr;
}

// The kept scans of `in` (sequence numbers on the grid run_first + k *
// stride * D) in a block of their own: the channels and flag columns this
// node sees and writes, sequence numbers and timestamps. Other branches may
// still be reading (or writing their own columns of) `in`, so it is never
// shortened in place; a shared block stays whole for everyone else.
template <class Channel>
Block* BasicPipeline<Channel>::decimate(Runtime& node, const Block& in) {
  const NodePlan& p = *node.plan;
  const uint64_t step = in.seq_stride * p.decimation;
  const sf_block& b = in.b;
  uint32_t* keep = node.keep.data();  // sized to block_size at construction
  uint32_t kept = 0;
  for (uint32_t i = 0; i < b.n; ++i)
    if (b.seq[i] >= in.run_first_seq && (b.seq[i] - in.run_first_seq) % step == 0) keep[kept++] = i;
  if (kept == 0) return nullptr;
  Block* out = acquire_block(node.pool_cursor, false);
  sf_block& o = out->b;
  auto copy = [&](const auto* src, auto* dst) {
    for (uint32_t k = 0; k < kept; ++k) dst[k] = src[keep[k]];
  };
  for (int32_t c : p.visible_cols) copy(sf::column(b, c), sf::column(o, c));
  for (int32_t c : p.out_cols) copy(sf::column(b, c), sf::column(o, c));
  const size_t stride = b.capacity;
  // Nodes downstream OR into their flag columns: clear them all, as the
  // driver does for a fresh block.
  for (size_t f = 0; f < std::max<size_t>(1, plan_.n_flag_columns); ++f) std::fill_n(o.flags + f * stride, kept, 0u);
  for (int32_t f : p.visible_flag_cols) copy(b.flags + f * stride, o.flags + f * stride);
  if (p.flag_col >= 0) copy(b.flags + p.flag_col * stride, o.flags + p.flag_col * stride);
  copy(b.seq, o.seq);
  copy(b.t_ns, o.t_ns);
  o.n = kept;
  out->lost_first = in.lost_first;
  out->lost_last = in.lost_last;
  out->run_first_seq = in.run_first_seq;
  out->seq_stride = step;
  return out;
}

}  // namespace sf

namespace sf {
template class BasicPipeline<LockFreeChannel>;
template class BasicPipeline<MutexChannel>;
}  // namespace sf
