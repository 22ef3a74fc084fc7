// SPDX-License-Identifier: Apache-2.0
// A board's clock placed on the host's (CLOCK_MONOTONIC). Each frame
// carries the board's microseconds (a u32 that wraps every 71.6 min);
// the host knows when the bytes arrived, which is the board's time plus
// an offset plus a transfer delay that is never negative and often
// large (USB polls, the kernel's timer, this process's scheduling). So
// the offset is the lower envelope of arrival minus board time: its
// minimum over each second of board time, and a least-squares line
// through the last minute of minima. The line's slope is the drift of
// the two clocks; a scan is stamped at its board time on that line. As in
// NTP's and PTP's filters, the minimum is what the delay cannot inflate.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace sf::serial {

class BoardClock {
 public:
  // The host time of a scan the board stamped `device_us`, whose bytes
  // arrived at `rx_ns`. Strictly increasing from one call to the next.
  int64_t stamp(uint32_t device_us, int64_t rx_ns) {
    const uint32_t step = device_us - last_us_;  // modulo 2^32
    if (!have_ || step >= 0x80000000u) {
      // The first frame, or a board clock that went backwards (the board
      // restarted): a new line from here.
      have_ = true;
      dev_ns_ = 0;
      n_ = head_ = 0;
      win_start_ = 0;
      win_min_ = rx_ns;
      win_min_at_ = 0;
      min_all_ = rx_ns;
      base_ = rx_ns;
    } else {
      dev_ns_ += static_cast<int64_t>(step) * 1000;
    }
    last_us_ = device_us;
    const int64_t d = rx_ns - dev_ns_;
    if (d < win_min_) {
      win_min_ = d;
      win_min_at_ = dev_ns_;
    }
    min_all_ = std::min(min_all_, d);
    if (dev_ns_ - win_start_ >= kWindowNs) {
      points_[head_] = {static_cast<double>(win_min_at_), static_cast<double>(win_min_ - base_)};
      head_ = (head_ + 1) % kPoints;
      n_ = std::min(n_ + 1, kPoints);
      fit();
      win_start_ = dev_ns_;
      win_min_ = d;
      win_min_at_ = dev_ns_;
    }
    const double off =
        n_ >= 2 ? intercept_ + slope_ * static_cast<double>(dev_ns_) : static_cast<double>(min_all_ - base_);
    int64_t t = dev_ns_ + base_ + static_cast<int64_t>(off);
    if (t <= last_t_) t = last_t_ + 1;
    last_t_ = t;
    return t;
  }

  // The board's clock against the host's, in parts per million: +100 is a
  // board whose second is 100 us short (it runs fast). 0 until two
  // seconds of board time have passed.
  double drift_ppm() const { return n_ >= 2 ? -slope_ / (1 + slope_) * 1e6 : 0.0; }

 private:
  static constexpr int64_t kWindowNs = 1'000'000'000;
  static constexpr int kPoints = 60;

  void fit() {
    double sx = 0, sy = 0;
    for (int k = 0; k < n_; ++k) sx += points_[k][0], sy += points_[k][1];
    const double mx = sx / n_, my = sy / n_;
    double sxx = 0, sxy = 0;
    for (int k = 0; k < n_; ++k) {
      const double dx = points_[k][0] - mx;
      sxx += dx * dx;
      sxy += dx * (points_[k][1] - my);
    }
    if (n_ < 2 || sxx <= 0) return;
    slope_ = sxy / sxx;
    intercept_ = my - slope_ * mx;
  }

  bool have_ = false;
  uint32_t last_us_ = 0;
  int64_t dev_ns_ = 0, base_ = 0;  // board time since the line's first frame; that frame's arrival
  int64_t win_start_ = 0, win_min_ = 0, win_min_at_ = 0, min_all_ = 0;
  std::array<std::array<double, 2>, kPoints> points_{};  // (board time, minimum offset - base_)
  int n_ = 0, head_ = 0;
  double slope_ = 0, intercept_ = 0;
  int64_t last_t_ = INT64_MIN;
};

}  // namespace sf::serial
