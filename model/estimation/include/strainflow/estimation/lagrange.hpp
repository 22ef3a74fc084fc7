// SPDX-License-Identifier: Apache-2.0
// The paper's fit: quadratic Lagrange interpolation through three gage
// stations, integrated in closed form (docs/model.md eqs. 4.1-4.3; the
// paper's printed integrals are corrected there, section 8).
#pragma once

#include <strainflow/estimation/shape.hpp>

namespace sf::est {

inline constexpr int kLagrangeStrains = channels::strains_per_link(3);  // three sets: 12 gages + 6 rosette elements
using TipMatrix = Eigen::Matrix<double, 6, kLagrangeStrains>;
using LinkStrains = Eigen::Matrix<double, kLagrangeStrains, 1>;
// A three-set link's rosette columns (channels.hpp's order).
enum RosetteCol {
  kRpE0 = channels::rosette_index(3, channels::kRosettePlusY, channels::kE0),
  kRpE45 = kRpE0 + 1,
  kRpE90 = kRpE0 + 2,
  kRnE0 = channels::rosette_index(3, channels::kRosetteMinusY, channels::kE0),
  kRnE45 = kRnE0 + 1,
  kRnE90 = kRnE0 + 2
};

// Single and double integrals from 0 to x of basis function k on nodes n.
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

inline StationWeights lagrange_weights(const sf_link_geometry& g, double x) {
  if (g.n_sets != 3)
    throw std::invalid_argument("the quadratic Lagrange fit takes exactly 3 gage sets per link, found " +
                                std::to_string(g.n_sets) + " (use the poly or ko estimator)");
  StationWeights w;
  for (int k = 0; k < 3; ++k) {
    w.i1.push_back(lagrange_i1(g.gage_x, k, x));
    w.i2.push_back(lagrange_i2(g.gage_x, k, x));
  }
  return w;
}

inline TipMatrix lagrange_matrix_at(const sf_link_geometry& g, double x) {
  const StationWeights w = lagrange_weights(g, x);
  return tip_matrix(g, w, w, x);
}
inline TipMatrix lagrange_tip_matrix(const sf_link_geometry& g) { return lagrange_matrix_at(g, g.length); }

}  // namespace sf::est
