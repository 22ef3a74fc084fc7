// SPDX-License-Identifier: Apache-2.0
// Bounded lock-free single-producer/single-consumer queue (after
// rigtorp/SPSCQueue), with one addition: the producer may evict the oldest
// element (the `drop` edge policy of a live board).
//
// Indices grow without bound (64 bits do not wrap in practice) and are
// reduced modulo the capacity, a power of two. Each index sits on its own
// cache line, and each side keeps a cached copy of the other side's index so
// that the shared line is only read when the cached value says full/empty.
//
// Because the producer can also advance the read index (evict), the consumer
// claims an element with a compare-exchange on read_ instead of a plain store;
// slots are atomics so that a consumer's speculative read of a slot the
// producer is about to evict is not a data race.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <type_traits>

namespace sf {

inline constexpr size_t kCacheLine = 64;

// The slots a queue asked for `depth` really has: the next power of two, at
// least 2. The pool is sized from this, so it is one rule for every channel.
inline constexpr size_t queue_capacity(size_t depth) {
  size_t cap = 2;
  while (cap < depth) cap <<= 1;
  return cap;
}

template <class T>
class SpscQueue {
  static_assert(std::is_trivially_copyable_v<T>, "slots are std::atomic<T>");

 public:
  explicit SpscQueue(size_t capacity) {
    const size_t cap = queue_capacity(capacity);
    mask_ = cap - 1;
    slots_ = std::make_unique<std::atomic<T>[]>(cap);
  }
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  size_t capacity() const { return mask_ + 1; }

  // Producer. False when full.
  bool try_push(T v) {
    // Own index: only this thread writes it, relaxed is enough.
    const uint64_t w = write_.load(std::memory_order_relaxed);
    if (w - read_cache_ > mask_) {
      // Acquire pairs with the consumer's release (CAS) of read_, so the
      // consumer is done with the slot we are about to overwrite.
      read_cache_ = read_.load(std::memory_order_acquire);
      if (w - read_cache_ > mask_) return false;
    }
    slots_[w & mask_].store(v, std::memory_order_relaxed);
    // Release publishes the slot contents (and everything the producer wrote
    // into the block it points to) to the consumer's acquire of write_.
    write_.store(w + 1, std::memory_order_release);
    return true;
  }

  // Producer. Removes the oldest element, if any, into `out`. Used when the
  // queue is full on a `drop` edge. Races with the consumer's try_pop for the
  // same element; exactly one of them wins the compare-exchange.
  bool try_evict(T& out) {
    const uint64_t w = write_.load(std::memory_order_relaxed);
    uint64_t r = read_.load(std::memory_order_acquire);
    while (r != w) {
      T v = slots_[r & mask_].load(std::memory_order_relaxed);
      // acq_rel: acquire so we see the consumer's prior claims, release so the
      // consumer's next CAS sees that this slot is gone.
      if (read_.compare_exchange_weak(r, r + 1, std::memory_order_acq_rel, std::memory_order_acquire)) {
        read_cache_ = r + 1;
        out = v;
        return true;
      }
    }
    return false;
  }

  // Consumer. False when empty.
  bool try_pop(T& out) {
    uint64_t r = read_.load(std::memory_order_relaxed);
    for (;;) {
      // >=, not ==: an eviction can move read_ past our stale cached copy
      // of write_ (r <= write_ always holds for the real value).
      if (r >= write_cache_) {
        // Acquire pairs with the producer's release store of write_: the slot
        // and the block behind it are visible after this.
        write_cache_ = write_.load(std::memory_order_acquire);
        if (r >= write_cache_) return false;
      }
      T v = slots_[r & mask_].load(std::memory_order_relaxed);
      // The producer may have evicted slot r meanwhile; then the CAS fails,
      // r is reloaded and we try the next one. acq_rel: release tells the
      // producer the slot is free; acquire observes an eviction's update.
      if (read_.compare_exchange_weak(r, r + 1, std::memory_order_acq_rel, std::memory_order_relaxed)) {
        out = v;
        return true;
      }
    }
  }

  // Either side; a snapshot for statistics.
  size_t size_approx() const {
    const uint64_t w = write_.load(std::memory_order_relaxed);
    const uint64_t r = read_.load(std::memory_order_relaxed);
    return w >= r ? static_cast<size_t>(w - r) : 0;
  }
  bool empty_approx() const { return size_approx() == 0; }

 private:
  size_t mask_ = 0;
  std::unique_ptr<std::atomic<T>[]> slots_;
  alignas(kCacheLine) std::atomic<uint64_t> write_{0};
  uint64_t read_cache_ = 0;  // producer's copy of read_
  alignas(kCacheLine) std::atomic<uint64_t> read_{0};
  uint64_t write_cache_ = 0;  // consumer's copy of write_
  char pad_[kCacheLine - sizeof(uint64_t)] = {};
};

}  // namespace sf
