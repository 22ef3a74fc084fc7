// SPDX-License-Identifier: Apache-2.0
// What a thread of this machine is given: the CPUs and real-time priority a
// worker asks for, and how late the machine wakes a sleeping thread (the
// floor under any latency a run can have; `strainflow doctor` and
// bench_engine measure it the same way).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sf {

// Pins the calling thread to `cpus` (none: left as it is) and gives it
// SCHED_FIFO at `fifo_priority` (0: left as it is). "" when done, else what
// the system refused ("cpu: ...", "priority fifo:N: ...").
std::string apply_thread_settings(const std::vector<int>& cpus, int fifo_priority);

struct WakeupLateness {
  uint64_t samples = 0;
  // As a run's latency reports them (LatencyHistogram: a quantile is the
  // upper edge of its bucket, 1/16 of an octave wide, never above the max).
  uint64_t p50_ns = 0, p99_ns = 0, max_ns = 0;
  std::string refused;  // what apply_thread_settings refused (measured without it)
};

// A thread of its own, with `cpus` and `fifo_priority` as a worker would
// have them and a timer slack of 1 ns (as the sim board sets), sleeps to
// deadlines `period_ns` apart for `seconds` and records how late each wake
// came: the scheduling and timer jitter of this machine, with no pipeline.
WakeupLateness measure_wakeup_lateness(double seconds, int64_t period_ns, const std::vector<int>& cpus = {},
                                       int fifo_priority = 0);

}  // namespace sf
