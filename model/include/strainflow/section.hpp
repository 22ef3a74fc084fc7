// SPDX-License-Identifier: Apache-2.0
// A flexible link's rectangular section in torsion (docs/model.md section
// 1, "Twist"): a closed thin-walled tube by Bredt's formulas, a solid
// rectangle by Saint-Venant's series. Both give the torsion constant J
// (twist rate = T / (G J)), the surface shear strain at the centre of the
// +-y faces (where the rosettes sit) per unit torque, times G, and the
// lever arm that turns that shear into twist rate, twist' = 2 gamma /
// lever, which the shape stages use as `torsion_depth`.
//
// Bredt (a closed tube of uniform wall t, mean line (h - t) x (b - t)):
//   A_m = (h - t)(b - t), p_m = 2 ((h - t) + (b - t)),
//   J = 4 A_m^2 t / p_m, tau = T / (2 A_m t), lever = 4 A_m / p_m
//   = 2 (h - t)(b - t) / ((h - t) + (b - t)).
// Saint-Venant (a solid rectangle, long side a, short side c), from the
// Prandtl stress function's series (Timoshenko and Goodier, Theory of
// Elasticity, section 109), over odd n:
//   J = beta a c^3, beta = (1 - (192 / pi^5) (c / a) sum tanh(n pi a / 2c) / n^5) / 3,
//   tau at the middle of a long side  = G theta' c (1 - (8 / pi^2) sum 1 / (n^2 cosh(n pi a / 2c))),
//   tau at the middle of a short side = G theta' c (8 / pi^2) sum (-1)^((n-1)/2) tanh(n pi a / 2c) / n^2.
// The +-y faces are the sides of width b: long sides when b >= h.
#pragma once

#include <cmath>

namespace sf::section {

struct Torsion {
  double j = 0;           // torsion constant, m^4
  double face_shear = 0;  // G x surface shear strain at the +-y faces' centre, per N m of torque (1/m^3)
  double lever = 0;       // twist rate = 2 gamma / lever, m
};

namespace detail {

inline constexpr double kPi = 3.14159265358979323846;
// sum over odd n of (-1)^((n-1)/2) / n^2 (Catalan's constant) and of 1 / n^5 ((31/32) zeta(5)).
inline constexpr double kCatalan = 0.91596559417721901505;
inline constexpr double kOddZeta5 = 1.00452376279424085205;

// 1 - tanh(z) for z >= 0, without the cancellation: 2 / (e^(2z) + 1).
inline double one_minus_tanh(double z) { return 2 / (std::exp(2 * z) + 1); }

// The series' terms fall as e^(-n pi a / c) or faster (a >= c): sixty odd
// terms leave less than 1e-80 of the first. Summed from the smallest term.
inline constexpr int kTerms = 121;

}  // namespace detail

// A solid rectangle, side h along y and b along z (m).
inline Torsion solid_rectangle(double h, double b) {
  using namespace detail;
  const double a = h > b ? h : b, c = h > b ? b : h, r = a / c;
  double s5 = 0, sl = 0, ss = 0;
  for (int n = kTerms; n >= 1; n -= 2) {
    const double z = n * kPi * r / 2, n2 = static_cast<double>(n) * n;
    const double sign = ((n - 1) / 2) % 2 == 0 ? 1.0 : -1.0;
    s5 += one_minus_tanh(z) / (n2 * n2 * n);
    sl += 1 / (n2 * std::cosh(z));
    ss += sign * one_minus_tanh(z) / n2;
  }
  const double beta = (1 - 192 / (kPi * kPi * kPi * kPi * kPi) / r * (kOddZeta5 - s5)) / 3;
  const double long_side = c * (1 - 8 / (kPi * kPi) * sl);          // tau / (G theta')
  const double short_side = c * 8 / (kPi * kPi) * (kCatalan - ss);  // tau / (G theta')
  Torsion t;
  t.j = beta * a * c * c * c;
  const double at_y_faces = b >= h ? long_side : short_side;
  t.face_shear = at_y_faces / t.j;
  t.lever = 2 * at_y_faces;
  return t;
}

// A closed rectangular tube, outside h along y and b along z, wall t (m).
inline Torsion tube(double h, double b, double t) {
  const double hm = h - t, bm = b - t, am = hm * bm, pm = 2 * (hm + bm);
  Torsion s;
  s.j = 4 * am * am * t / pm;
  s.face_shear = 1 / (2 * am * t);
  s.lever = 4 * am / pm;
  return s;
}

// Area and second moments of a rectangle (a tube when wall > 0): iz about
// the beam's z (bending in its x-y plane: side h along y), iy about its y.
struct Bending {
  double area = 0, iz = 0, iy = 0;  // m^2, m^4
};
inline Bending bending(double h, double b, double wall) {
  const double bi = wall > 0 ? b - 2 * wall : 0, hi = wall > 0 ? h - 2 * wall : 0;
  Bending s;
  s.area = b * h - bi * hi;
  s.iz = (b * h * h * h - bi * hi * hi * hi) / 12;
  s.iy = (h * b * b * b - hi * bi * bi * bi) / 12;
  return s;
}

// The link's section: a tube when wall > 0, else solid.
inline Torsion rectangle(double h, double b, double wall) {
  return wall > 0 ? tube(h, b, wall) : solid_rectangle(h, b);
}

}  // namespace sf::section
