// SPDX-License-Identifier: Apache-2.0
// strainflow plugin SDK: the acquisition clock (CLOCK_MONOTONIC, ns).
#pragma once

#include <time.h>

#include <cstdint>

namespace sf {

// CLOCK_MONOTONIC in ns: the clock of every acquisition timestamp.
inline int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Sleeps until CLOCK_MONOTONIC reaches t_ns (returns at once if it has).
inline void sleep_until_ns(int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

}  // namespace sf
