// Shape integration by quadratic Lagrange strain fit (shared/MODEL.md
// sections 3 and 4): every tip value is linear in a link's 18 strains, so
// at fixed geometry it is one 6x18 matrix, computed once.
#pragma once

#include <strainflow/abi.h>

#include <Eigen/Core>

namespace sf::est {

// Rows of a tip vector: local tip displacements and rotations at x = L.
enum TipRow { kU = 0, kV = 1, kW = 2, kTx = 3, kTy = 4, kTz = 5 };
// Columns of a link's strain vector (order of sf::channels::link_strains).
inline constexpr int kSet = 4;  // set j, gage g: column 4 j + (g - 1)
enum RosetteCol { kRpE0 = 12, kRpE45 = 13, kRpE90 = 14, kRnE0 = 15, kRnE45 = 16, kRnE90 = 17 };

using TipMatrix = Eigen::Matrix<double, 6, 18>;
using LinkStrains = Eigen::Matrix<double, 18, 1>;
using Tip = Eigen::Matrix<double, 6, 1>;

// Single and double integrals from 0 to x of the quadratic Lagrange basis
// function k on nodes n[0..2] (MODEL.md section 4, eqs. 20 and 28 corrected).
inline double lagrange_i1(const double n[3], int k, double x) {
  const double a = n[(k + 1) % 3], b = n[(k + 2) % 3];
  const double d = (n[k] - a) * (n[k] - b);
  return (x * x * x / 3 - (a + b) * x * x / 2 + a * b * x) / d;
}
inline double lagrange_i2(const double n[3], int k, double x) {
  const double a = n[(k + 1) % 3], b = n[(k + 2) % 3];
  const double d = (n[k] - a) * (n[k] - b);
  return (x * x * x * x / 12 - (a + b) * x * x * x / 6 + a * b * x * x / 2) / d;
}

// The map from a link's 18 strains to (u, v, w, thx, thy, thz) at distance x
// from the clamped end; x = L gives the tip matrix.
inline TipMatrix lagrange_matrix_at(const sf_link_geometry& g, double x) {
  TipMatrix m = TipMatrix::Zero();
  for (int k = 0; k < 3; ++k) {
    const double i1 = lagrange_i1(g.gage_x, k, x);
    const double i2 = lagrange_i2(g.gage_x, k, x);
    const int g1 = kSet * k, g2 = g1 + 1, g3 = g1 + 2, g4 = g1 + 3;
    // u = sum I1 ea, ea = (g1+g2+g3+g4)/4
    for (int c = g1; c <= g4; ++c) m(kU, c) = i1 / 4;
    // v = (2/h) sum I2 ev, ev = (g3-g1)/2; thz = dv/dx
    m(kV, g3) = i2 / g.h;
    m(kV, g1) = -i2 / g.h;
    m(kTz, g3) = i1 / g.h;
    m(kTz, g1) = -i1 / g.h;
    // w = (2/b) sum I2 ew, ew = (g4-g2)/2; thy = -dw/dx
    m(kW, g4) = i2 / g.b;
    m(kW, g2) = -i2 / g.b;
    m(kTy, g4) = -i1 / g.b;
    m(kTy, g2) = i1 / g.b;
  }
  // thx = 2 x gt / td, gt = (gam_p - gam_n)/2, gam = 2 e45 - (e0 + e90)
  const double t = x / g.torsion_depth;
  m(kTx, kRpE0) = -t;
  m(kTx, kRpE45) = 2 * t;
  m(kTx, kRpE90) = -t;
  m(kTx, kRnE0) = t;
  m(kTx, kRnE45) = -2 * t;
  m(kTx, kRnE90) = t;
  return m;
}

inline TipMatrix lagrange_tip_matrix(const sf_link_geometry& g) { return lagrange_matrix_at(g, g.length); }

}  // namespace sf::est
