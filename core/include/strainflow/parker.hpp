// SPDX-License-Identifier: Apache-2.0
// Spin briefly, then park: how a pipeline thread waits for work without
// burning a core of a 2-core machine while idle.
//
// Every wake() bumps epoch_ with a seq_cst read-modify-write and then reads
// parked_; a waiter reads epoch_, announces itself in parked_ (a seq_cst
// increment: several threads may wait on one parker, as allocators wait on
// the block pool), checks its condition once more and sleeps only while
// epoch_ is unchanged (the futex compares atomically). In the single seq_cst order either the
// waker sees parked_ and notifies, or its bump precedes the waiter's
// announcement and the futex wait returns at once. No standalone fences, so
// ThreadSanitizer understands every edge.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace sf {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

class Parker {
 public:
  // Spin iterations before parking (10-40 us, by the CPU's pause): long enough
  // to catch a block that is already on its way, short enough not to starve
  // the other stages sharing the core.
  static constexpr int kSpin = 256;

  template <class Ready>
  void wait_until(Ready&& ready) {
    for (int i = 0; i < kSpin; ++i) {
      if (ready()) return;
      cpu_relax();
    }
    for (int i = 0; i < 16; ++i) {
      if (ready()) return;
      std::this_thread::yield();
    }
    for (;;) {
      const uint32_t e = epoch_.load(std::memory_order_seq_cst);
      parked_.fetch_add(1, std::memory_order_seq_cst);
      if (ready()) {
        parked_.fetch_sub(1, std::memory_order_relaxed);
        return;
      }
      epoch_.wait(e, std::memory_order_seq_cst);
      parked_.fetch_sub(1, std::memory_order_relaxed);
      if (ready()) return;
    }
  }

  // Called after making the condition true (for example after a push).
  void wake() {
    epoch_.fetch_add(1, std::memory_order_seq_cst);
    if (parked_.load(std::memory_order_seq_cst) != 0) epoch_.notify_all();
  }

 private:
  alignas(64) std::atomic<uint32_t> epoch_{0};
  std::atomic<uint32_t> parked_{0};  // threads waiting
};

}  // namespace sf
