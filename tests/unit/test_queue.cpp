// SPDX-License-Identifier: Apache-2.0
// The SPSC queue and the parker, as rigtorp/SPSCQueue tests its queue: two
// threads, every item once, in order, with a sum check. Also built and run
// under ThreadSanitizer (label tsan).
#include <gtest/gtest.h>
#include <strainflow/parker.hpp>
#include <strainflow/spsc_queue.hpp>

#include <atomic>
#include <cstdint>
#include <thread>

namespace {

#if defined(__SANITIZE_THREAD__)
constexpr uint64_t kItems = 200'000;  // TSan is ~10x slower
#else
constexpr uint64_t kItems = 5'000'000;
#endif

TEST(SpscQueue, CapacityRoundsUpToPowerOfTwo) {
  EXPECT_EQ(sf::SpscQueue<int>(5).capacity(), 8u);
  EXPECT_EQ(sf::SpscQueue<int>(8).capacity(), 8u);
  EXPECT_EQ(sf::SpscQueue<int>(1).capacity(), 2u);
}

TEST(SpscQueue, FifoFullAndEmpty) {
  sf::SpscQueue<int> q(4);
  int v = 0;
  EXPECT_FALSE(q.try_pop(v));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.try_push(i));
  EXPECT_FALSE(q.try_push(99));
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.try_pop(v));
}

TEST(SpscQueue, EvictRemovesOldest) {
  sf::SpscQueue<int> q(4);
  for (int i = 0; i < 4; ++i) q.try_push(i);
  int old = -1;
  ASSERT_TRUE(q.try_evict(old));
  EXPECT_EQ(old, 0);
  EXPECT_TRUE(q.try_push(4));
  int v;
  for (int want : {1, 2, 3, 4}) {
    ASSERT_TRUE(q.try_pop(v));
    EXPECT_EQ(v, want);
  }
  EXPECT_FALSE(q.try_evict(old));
}

// Two threads: a sequence and sum check over millions of items.
TEST(SpscQueue, TwoThreadsSequenceAndSum) {
  sf::SpscQueue<uint64_t> q(1024);
  uint64_t sum = 0, errors = 0;
  std::thread consumer([&] {
    uint64_t expect = 0, v = 0;
    while (expect < kItems) {
      if (q.try_pop(v)) {
        if (v != expect) ++errors;
        sum += v;
        ++expect;
      }
    }
  });
  for (uint64_t i = 0; i < kItems; ++i)
    while (!q.try_push(i)) sf::cpu_relax();
  consumer.join();
  EXPECT_EQ(errors, 0u);
  EXPECT_EQ(sum, kItems * (kItems - 1) / 2);
}

// The producer evicts when full, as a `drop` edge does, while the consumer
// pops: every item is either consumed or evicted, exactly once, and what the
// consumer sees is increasing.
TEST(SpscQueue, EvictRacingPopLosesNothingTwice) {
  sf::SpscQueue<uint64_t> q(8);
  std::atomic<bool> done{false};
  uint64_t consumed_sum = 0, consumed = 0, disorder = 0;
  std::thread consumer([&] {
    uint64_t last = 0, v = 0;
    bool first = true;
    for (;;) {
      if (q.try_pop(v)) {
        if (!first && v <= last) ++disorder;
        first = false;
        last = v;
        consumed_sum += v;
        ++consumed;
      } else if (done.load(std::memory_order_acquire)) {
        if (!q.try_pop(v)) break;
        consumed_sum += v;
        ++consumed;
      }
    }
  });
  uint64_t evicted_sum = 0, evicted = 0;
  for (uint64_t i = 1; i <= kItems; ++i) {
    while (!q.try_push(i)) {
      uint64_t old;
      if (q.try_evict(old)) {
        evicted_sum += old;
        ++evicted;
      }
    }
  }
  done.store(true, std::memory_order_release);
  consumer.join();
  EXPECT_EQ(disorder, 0u);
  EXPECT_EQ(consumed + evicted, kItems);
  EXPECT_EQ(consumed_sum + evicted_sum, kItems * (kItems + 1) / 2);
}

// A parked consumer is woken by every push; no wake-up is lost.
TEST(Parker, NoLostWakeups) {
  sf::SpscQueue<uint64_t> q(2);
  sf::Parker not_empty, not_full;
  constexpr uint64_t n = 20'000;
  uint64_t sum = 0;
  std::thread consumer([&] {
    for (uint64_t got = 0; got < n;) {
      uint64_t v;
      if (q.try_pop(v)) {
        sum += v;
        ++got;
        not_full.wake();
      } else {
        not_empty.wait_until([&] { return !q.empty_approx(); });
      }
    }
  });
  for (uint64_t i = 0; i < n; ++i) {
    while (!q.try_push(i)) not_full.wait_until([&] { return q.size_approx() < q.capacity(); });
    not_empty.wake();
  }
  consumer.join();
  EXPECT_EQ(sum, n * (n - 1) / 2);
}

}  // namespace
