// SPDX-License-Identifier: Apache-2.0
// An edge of the pipeline: a bounded queue of blocks between one producer
// and one consumer, with the waiting that goes with it. The engine is a
// template on this type so the benchmark can run the very same engine with
// a std::mutex + condition_variable channel for comparison.
#pragma once

#include <strainflow/parker.hpp>
#include <strainflow/spsc_queue.hpp>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <vector>

namespace sf {

struct Block;

// The production channel: lock-free SPSC queue; spin, then park.
class LockFreeChannel {
 public:
  explicit LockFreeChannel(size_t depth) : q_(depth) {}
  size_t capacity() const { return q_.capacity(); }
  size_t size() const { return q_.size_approx(); }

  // Producer, lossless: waits while the queue is full.
  void push(Block* b) {
    while (!q_.try_push(b)) not_full_.wait_until([&] { return q_.size_approx() < q_.capacity(); });
    not_empty_.wake();
  }
  // Producer, `drop` policy: evicts the oldest while full.
  template <class OnEvict>
  void push_evicting(Block* b, OnEvict&& on_evict) {
    while (!q_.try_push(b)) {
      Block* old = nullptr;
      if (q_.try_evict(old)) on_evict(old);
    }
    not_empty_.wake();
  }
  void close() {
    // Release: every push happens-before a consumer that sees closed_.
    closed_.store(true, std::memory_order_release);
    not_empty_.wake();
  }
  // Consumer: the next block, or false once closed and drained.
  bool pop(Block*& b) {
    for (;;) {
      if (q_.try_pop(b)) {
        not_full_.wake();
        return true;
      }
      if (closed_.load(std::memory_order_acquire)) {
        if (!q_.try_pop(b)) return false;
        not_full_.wake();
        return true;
      }
      not_empty_.wait_until([&] { return !q_.empty_approx() || closed_.load(std::memory_order_acquire); });
    }
  }

 private:
  SpscQueue<Block*> q_;
  Parker not_empty_, not_full_;
  std::atomic<bool> closed_{false};
};

// The baseline: the textbook bounded queue with a mutex and two condition
// variables. Same capacity rounding as the lock-free one, for a fair ratio.
class MutexChannel {
 public:
  explicit MutexChannel(size_t depth) { ring_.resize(queue_capacity(depth)); }
  size_t capacity() const { return ring_.size(); }
  size_t size() const {
    std::lock_guard<std::mutex> g(m_);
    return count_;
  }
  void push(Block* b) {
    std::unique_lock<std::mutex> lk(m_);
    not_full_.wait(lk, [&] { return count_ < ring_.size(); });
    put(b);
    lk.unlock();
    not_empty_.notify_one();
  }
  template <class OnEvict>
  void push_evicting(Block* b, OnEvict&& on_evict) {
    std::unique_lock<std::mutex> lk(m_);
    while (count_ == ring_.size()) on_evict(take());
    put(b);
    lk.unlock();
    not_empty_.notify_one();
  }
  void close() {
    {
      std::lock_guard<std::mutex> g(m_);
      closed_ = true;
    }
    not_empty_.notify_all();
  }
  bool pop(Block*& b) {
    std::unique_lock<std::mutex> lk(m_);
    not_empty_.wait(lk, [&] { return count_ > 0 || closed_; });
    if (count_ == 0) return false;
    b = take();
    lk.unlock();
    not_full_.notify_one();
    return true;
  }

 private:
  void put(Block* b) {
    ring_[(head_ + count_) % ring_.size()] = b;
    ++count_;
  }
  Block* take() {
    Block* b = ring_[head_];
    head_ = (head_ + 1) % ring_.size();
    --count_;
    return b;
  }
  mutable std::mutex m_;
  std::condition_variable not_empty_, not_full_;
  std::vector<Block*> ring_;
  size_t head_ = 0, count_ = 0;
  bool closed_ = false;
};

}  // namespace sf
