// SPDX-License-Identifier: Apache-2.0
// Strain-gage conditioning math: bridge conversion (the NI-DAQmx formulas),
// Butterworth low-pass and notch biquads (RBJ forms via the bilinear
// transform). Header-only; the condition stage and its tests share it.
#pragma once

#include <strainflow/plugin.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf::cond {

enum class Bridge { kQuarter, kHalf, kFull };

inline Bridge parse_bridge(const std::string& s) {
  if (s == "quarter") return Bridge::kQuarter;
  if (s == "half") return Bridge::kHalf;
  if (s == "full") return Bridge::kFull;
  throw sf::ParamError("bridge", "expected quarter, half or full, found '" + s + "'");
}

// Strain from the change of the bridge ratio vr = (Vout/Vex) - (Vout/Vex at
// rest), as NI-DAQmx documents it: quarter bridge type I, half bridge type
// II (two active gages in bending), full bridge type I (four active gages
// in bending); lead wires of resistance rl against gages of rg desensitize
// quarter and half bridges by rl/rg.
inline double bridge_strain(Bridge b, double vr, double gage_factor, double rl_over_rg) {
  switch (b) {
    case Bridge::kQuarter:
      return -4 * vr / (gage_factor * (1 + 2 * vr)) * (1 + rl_over_rg);
    case Bridge::kHalf:
      return -2 * vr / gage_factor * (1 + rl_over_rg);
    case Bridge::kFull:
      return -vr / gage_factor;
  }
  return NAN;
}

// One second-order section, transposed direct form II.
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;  // a0 normalised to 1
  double z1 = 0, z2 = 0;

  double step(double x) {
    const double y = b0 * x + z1;
    z1 = b1 * x - a1 * y + z2;
    z2 = b2 * x - a2 * y;
    return y;
  }
  // Magnitude of the response at f (Hz) for sample rate fs.
  double gain(double f, double fs) const {
    const double w = 2 * M_PI * f / fs;
    const double cr = std::cos(w), ci = -std::sin(w), c2r = std::cos(2 * w), c2i = -std::sin(2 * w);
    const double nr = b0 + b1 * cr + b2 * c2r, ni = b1 * ci + b2 * c2i;
    const double dr = 1 + a1 * cr + a2 * c2r, di = a1 * ci + a2 * c2i;
    return std::sqrt((nr * nr + ni * ni) / (dr * dr + di * di));
  }
};

// One section over `n` samples of `lanes` channels at once (their own
// columns, the same coefficients). Independent channels interleaved keep
// the multipliers busy; one channel alone would wait on the recurrence's
// latency at every sample. States live in `state`, z1 then z2 per lane.
template <int Lanes>
inline void biquad_lanes(const Biquad& q, double* const* x, double* state, uint32_t n) {
  double z1[Lanes], z2[Lanes];
  for (int l = 0; l < Lanes; ++l) z1[l] = state[2 * l], z2[l] = state[2 * l + 1];
  const double b0 = q.b0, b1 = q.b1, b2 = q.b2, a1 = q.a1, a2 = q.a2;
  for (uint32_t i = 0; i < n; ++i) {
    for (int l = 0; l < Lanes; ++l) {
      const double in = x[l][i];
      const double y = b0 * in + z1[l];
      z1[l] = b1 * in - a1 * y + z2[l];
      z2[l] = b2 * in - a2 * y;
      x[l][i] = y;
    }
  }
  for (int l = 0; l < Lanes; ++l) state[2 * l] = z1[l], state[2 * l + 1] = z2[l];
}

inline Biquad rbj_lowpass(double fc, double fs, double q) {
  const double w0 = 2 * M_PI * fc / fs, c = std::cos(w0), alpha = std::sin(w0) / (2 * q), a0 = 1 + alpha;
  Biquad s;
  s.b0 = (1 - c) / 2 / a0;
  s.b1 = (1 - c) / a0;
  s.b2 = (1 - c) / 2 / a0;
  s.a1 = -2 * c / a0;
  s.a2 = (1 - alpha) / a0;
  return s;
}

inline Biquad rbj_notch(double f0, double fs, double q) {
  const double w0 = 2 * M_PI * f0 / fs, c = std::cos(w0), alpha = std::sin(w0) / (2 * q), a0 = 1 + alpha;
  Biquad s;
  s.b0 = 1 / a0;
  s.b1 = -2 * c / a0;
  s.b2 = 1 / a0;
  s.a1 = -2 * c / a0;
  s.a2 = (1 - alpha) / a0;
  return s;
}

// An even-order Butterworth low-pass as order/2 sections: each section's
// Q is that of a conjugate pole pair of the analog prototype,
// Q_k = 1 / (2 cos((2k - 1) pi / (2 N))); the bilinear transform is
// prewarped at fc, so the response is -3.01 dB at fc exactly.
inline std::vector<Biquad> butterworth_lowpass(int order, double fc, double fs) {
  if (order < 2 || order % 2 || order > 12) throw sf::ParamError("lowpass_order", "expected 2, 4, ..., 12");
  if (!(fc > 0 && fc < fs / 2)) throw sf::ParamError("lowpass_hz", "must lie between 0 and half the sample rate");
  std::vector<Biquad> out;
  for (int k = 1; k <= order / 2; ++k)
    out.push_back(rbj_lowpass(fc, fs, 1 / (2 * std::cos((2 * k - 1) * M_PI / (2 * order)))));
  return out;
}

}  // namespace sf::cond
