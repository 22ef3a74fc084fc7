// Shape integration, whatever the strain fit (shared/MODEL.md sections 3-4).
//
// Every estimator here fits a field through values at the gage stations and
// integrates it from the clamped root. Because the fit is linear in the
// station values, it reduces to two weight vectors per evaluation point x:
//   i1[k]: the weight of station k in  the single integral  (0..x) of the field
//   i2[k]: the weight of station k in  the double integral
// Slopes and axial displacement are single integrals (of curvature, of axial
// strain), deflections double integrals of curvature. tip_matrix() turns the
// weights into the map from a link's strains to (u, v, w, thx, thy, thz).
#pragma once

#include <strainflow/abi.h>

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf::est {

// Rows of a tip vector: local displacements and rotations.
enum TipRow { kU = 0, kV = 1, kW = 2, kTx = 3, kTy = 4, kTz = 5 };

struct StationWeights {
  std::vector<double> i1, i2;  // one per gage station
};

using TipMatrixX = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Tip = Eigen::Matrix<double, 6, 1>;

inline int strain_count(const sf_link_geometry& g) { return 4 * static_cast<int>(g.n_sets) + 6; }
// Columns of a link's strain vector: set j (0-based), gage g (1..4) at
// 4 j + g - 1; the rosettes after the sets.
inline int rosette_col(const sf_link_geometry& g, int k /*0..5: rp e0 e45 e90, rn e0 e45 e90*/) {
  return 4 * static_cast<int>(g.n_sets) + k;
}

inline std::vector<double> stations(const sf_link_geometry& g) {
  return std::vector<double>(g.gage_x, g.gage_x + g.n_sets);
}

// The strain-to-(u, v, w, thx, thy, thz) map at x, with `bending` weights
// for curvature and `axial` weights for axial strain:
//   ea = (g1+g2+g3+g4)/4, curvature 2 ev / h with ev = (g3-g1)/2 (in plane),
//   2 ew / b with ew = (g4-g2)/2 (out of plane), thy = -dw/dx,
//   thx = 2 x gt / td, gt = (gam_p - gam_n)/2, gam = 2 e45 - (e0 + e90).
inline TipMatrixX tip_matrix(const sf_link_geometry& g, const StationWeights& bending, const StationWeights& axial,
                             double x) {
  TipMatrixX m = TipMatrixX::Zero(6, strain_count(g));
  for (int k = 0; k < static_cast<int>(g.n_sets); ++k) {
    const int g1 = 4 * k, g2 = g1 + 1, g3 = g1 + 2, g4 = g1 + 3;
    for (int c = g1; c <= g4; ++c) m(kU, c) = axial.i1[k] / 4;
    // (2/h) * (g3 - g1)/2 = (g3 - g1)/h
    m(kV, g3) = bending.i2[k] / g.h;
    m(kV, g1) = -bending.i2[k] / g.h;
    m(kTz, g3) = bending.i1[k] / g.h;
    m(kTz, g1) = -bending.i1[k] / g.h;
    m(kW, g4) = bending.i2[k] / g.b;
    m(kW, g2) = -bending.i2[k] / g.b;
    m(kTy, g4) = -bending.i1[k] / g.b;
    m(kTy, g2) = bending.i1[k] / g.b;
  }
  const double t = x / g.torsion_depth;
  const double tw[6] = {-t, 2 * t, -t, t, -2 * t, t};
  for (int k = 0; k < 6; ++k) m(kTx, rosette_col(g, k)) = tw[k];
  return m;
}

}  // namespace sf::est
