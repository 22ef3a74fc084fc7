// Spin briefly, then park: how a pipeline thread waits for work without
// burning a core of a 2-core machine while idle.
//
// The waiter announces itself in parked_ before its final check of the
// condition; the waker makes its change visible before it reads parked_.
// Both sides separate their store from their load with a seq_cst fence
// (the Dekker pattern), so either the waiter sees the change or the waker
// sees the waiter and bumps epoch_, which makes epoch_.wait() return.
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
  // Spin iterations before parking. About 20 us on current x86: long enough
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
      const uint32_t e = epoch_.load(std::memory_order_acquire);
      parked_.store(true, std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_seq_cst);
      if (ready()) {
        parked_.store(false, std::memory_order_relaxed);
        return;
      }
      epoch_.wait(e, std::memory_order_acquire);
      parked_.store(false, std::memory_order_relaxed);
      if (ready()) return;
    }
  }

  // Called after making the condition true (for example after a push).
  void wake() {
    std::atomic_thread_fence(std::memory_order_seq_cst);
    if (parked_.load(std::memory_order_relaxed)) {
      epoch_.fetch_add(1, std::memory_order_release);
      epoch_.notify_all();
    }
  }

 private:
  alignas(64) std::atomic<uint32_t> epoch_{0};
  std::atomic<bool> parked_{false};
};

}  // namespace sf
