// SPDX-License-Identifier: Apache-2.0
#include "machine.hpp"

#include <strainflow/plugin.hpp>

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cstring>
#include <thread>

#include "stats.hpp"

namespace sf {

std::string apply_thread_settings(const std::vector<int>& cpus, int fifo_priority) {
  if (!cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : cpus)
      if (c >= 0 && c < CPU_SETSIZE) CPU_SET(c, &set);
    if (const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set); e != 0)
      return std::string("cpu: pthread_setaffinity_np: ") + std::strerror(e);
  }
  if (fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = fifo_priority;
    if (const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); e != 0)
      return "priority fifo:" + std::to_string(fifo_priority) + ": pthread_setschedparam: " + std::strerror(e);
  }
  return "";
}

WakeupLateness measure_wakeup_lateness(double seconds, int64_t period_ns, const std::vector<int>& cpus,
                                       int fifo_priority) {
  WakeupLateness out;
  if (period_ns <= 0 || !(seconds > 0)) return out;
  const uint64_t n = static_cast<uint64_t>(std::min(seconds * 1e9 / static_cast<double>(period_ns), 1e8));
  // The histogram a run's latency goes into, so the quantiles read alike.
  LatencyHistogram late;
  // A thread of its own, so the caller's scheduling is never changed.
  std::thread t([&] {
    out.refused = apply_thread_settings(cpus, fifo_priority);  // measured with what was allowed, and said so
    prctl(PR_SET_TIMERSLACK, 1UL);
    int64_t due = mono_ns();
    for (uint64_t i = 0; i < n; ++i) {
      due += period_ns;
      sleep_until_ns(due);
      const int64_t now = mono_ns();
      late.record(now - due);
      // Behind by more than a period (a stall): the next deadline is from
      // now, as a driver paced by the clock would carry on.
      if (now - due > period_ns) due = now;
    }
  });
  t.join();
  out.samples = late.count();
  out.p50_ns = late.percentile(0.50);
  out.p99_ns = late.percentile(0.99);
  out.max_ns = late.max();
  return out;
}

}  // namespace sf
