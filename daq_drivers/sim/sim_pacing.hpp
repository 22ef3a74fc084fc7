// SPDX-License-Identifier: Apache-2.0
// A simulated board's clock, shared by sim and sim_arm: scans at `rate`
// per second from the first read, or as fast as asked (rate 0: max).
#pragma once

#include <strainflow/abi.h>
#include <sys/prctl.h>
#include <strainflow/clock.hpp>

#include <algorithm>
#include <cstdint>

namespace sf::sim {

class Pacer {
 public:
  explicit Pacer(double rate = 0) : rate_(rate) {}
  void restart() { t0_ns_ = 0; }
  // How many scans are due now (at most `max`), `produced` having been
  // given already; when none is, sleeps until the next is (at most
  // `timeout_ns`) and returns 0.
  uint64_t due(uint64_t produced, uint32_t max, int64_t timeout_ns) {
    const int64_t now = sf::mono_ns();
    if (t0_ns_ == 0) {
      prctl(PR_SET_TIMERSLACK, 1UL);  // sub-100 us sleeps at 10 kHz
      t0_ns_ = now;
    }
    if (rate_ <= 0) return max;
    const uint64_t total = static_cast<uint64_t>(static_cast<double>(now - t0_ns_) * 1e-9 * rate_) + 1;
    const uint64_t due = total > produced ? std::min<uint64_t>(total - produced, max) : 0;
    if (due == 0) {
      const int64_t next = t0_ns_ + static_cast<int64_t>(static_cast<double>(produced) / rate_ * 1e9);
      const int64_t until = std::min(next, now + timeout_ns);
      if (until > now) sf::sleep_until_ns(until);
    }
    return due;
  }

 private:
  double rate_;
  int64_t t0_ns_ = 0;
};

// The `due` scans written into `b` from `first` on, handed over: sequence
// numbers from `produced` on, all stamped `taken` (when they were taken
// from the board, as a real driver stamps them); advances `produced` and
// the block's count.
inline void hand_over(sf_block& b, uint32_t first, uint64_t due, uint64_t& produced, int64_t taken) {
  for (uint64_t k = 0; k < due; ++k) {
    b.seq[first + k] = produced + k;
    b.t_ns[first + k] = taken;
  }
  produced += due;
  b.n = first + static_cast<uint32_t>(due);
}

}  // namespace sf::sim
