// SPDX-License-Identifier: Apache-2.0
// Shape integration, whatever the strain fit (docs/model.md sections 3-4).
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
#include <strainflow/channels.hpp>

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

// Columns of a link's strain vector: channels.hpp's link order.
inline int strain_count(const sf_link_geometry& g) { return channels::strains_per_link(g); }

inline std::vector<double> stations(const sf_link_geometry& g) {
  return std::vector<double>(g.gage_x, g.gage_x + g.n_sets);
}

// The strain-to-(u, v, w, thx, thy, thz) map at x (docs/model.md eqs.
// 3.1-3.5 and 4.4-4.10), with `bending` weights for curvature and `axial`
// weights for axial strain:
//   ea = (g1+g2+g3+g4)/4, curvature 2 ev / h with ev = (g3-g1)/2 (in plane),
//   2 ew / b with ew = (g4-g2)/2 (out of plane), thy = -dw/dx,
//   thx = 2 x gt / td, gt = (gam_p - gam_n)/2, gam = 2 e45 - (e0 + e90).
inline TipMatrixX tip_matrix(const sf_link_geometry& g, const StationWeights& bending, const StationWeights& axial,
                             double x) {
  TipMatrixX m = TipMatrixX::Zero(6, strain_count(g));
  namespace ch = channels;
  for (int k = 0; k < static_cast<int>(g.n_sets); ++k) {
    const int g1 = ch::gage_index(k, ch::kFacePlusY), g2 = ch::gage_index(k, ch::kFacePlusZ);
    const int g3 = ch::gage_index(k, ch::kFaceMinusY), g4 = ch::gage_index(k, ch::kFaceMinusZ);
    for (int f = 0; f < ch::kGagesPerSet; ++f)
      m(kU, ch::gage_index(k, f)) = axial.i1[k] / static_cast<double>(ch::kGagesPerSet);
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
  // thx = 2 x gt / td with gt = (gam_p - gam_n) / 2: +gam_p x / td, -gam_n x / td.
  const double t = x / g.torsion_depth;
  const double per_element[ch::kRosetteElements] = {-t, 2 * t, -t};  // gam = 2 e45 - (e0 + e90)
  const int n = static_cast<int>(g.n_sets);
  for (int e = 0; e < ch::kRosetteElements; ++e) {
    m(kTx, ch::rosette_index(n, ch::kRosettePlusY, e)) = per_element[e];
    m(kTx, ch::rosette_index(n, ch::kRosetteMinusY, e)) = -per_element[e];
  }
  return m;
}

}  // namespace sf::est
