// SPDX-License-Identifier: Apache-2.0
// sin and cos together, inline and branch-free so that a loop over a block
// of joint angles vectorizes (glibc's sin and cos are calls, ~20 ns each).
// fdlibm's method: Cody-Waite reduction by pi/2 in three parts, then its
// kernel polynomials on [-pi/4, pi/4]. Error below 2e-16 absolute for
// |x| < 1e5 rad (tested against std::sin and std::cos); joint angles are
// within a few turns.
#pragma once

#include <cstdint>
#include <cstring>

namespace sf::est {

inline void sincos_fast(double x, double& s_out, double& c_out) {
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2_1 = 1.57079632673412561417e+00;  // first 33 bits of pi/2
  constexpr double kPio2_2 = 6.07710050630396597660e-11;  // next 33 bits
  constexpr double kPio2_3 = 2.02226624879595063154e-21;  // the rest
  constexpr double kRound = 6755399441055744.0;           // 1.5 * 2^52: adding it rounds to an integer
  const double t = x * kTwoOverPi + kRound;
  const double q = t - kRound;  // nearest integer to x / (pi/2)
  uint64_t bits;
  std::memcpy(&bits, &t, sizeof bits);  // the low bits of t are q modulo 2^k
  const double r = ((x - q * kPio2_1) - q * kPio2_2) - q * kPio2_3;
  const double z = r * r;
  // fdlibm __kernel_sin and __kernel_cos coefficients.
  const double sp =
      -1.66666666666666324348e-01 +
      z * (8.33333333332248946124e-03 +
           z * (-1.98412698298579493134e-04 +
                z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10))));
  const double cp =
      4.16666666666666019037e-02 +
      z * (-1.38888888888741095749e-03 +
           z * (2.48015872894767294178e-05 + z * (-2.75573143513906633035e-07 +
                                                  z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))));
  const double s = r + r * z * sp;
  const double hz = 0.5 * z;
  const double w = 1.0 - hz;
  const double c = w + (((1.0 - w) - hz) + z * z * cp);  // fdlibm's compensated 1 - z/2 + z^2 p(z)
  // Quadrant n = q mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
  const uint64_t n = bits & 3;
  const bool swap = (n & 1) != 0;
  const double sv = swap ? c : s, cv = swap ? s : c;
  s_out = (n & 2) ? -sv : sv;
  c_out = ((n + 1) & 2) ? -cv : cv;
}

}  // namespace sf::est
