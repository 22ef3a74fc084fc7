// SPDX-License-Identifier: Apache-2.0
// Estimators beyond the paper's quadratic Lagrange fit, each as station
// weights (see shape.hpp): the field through the gage stations, integrated
// from the clamped root to x.
//
//   ko     Ko displacement theory (NASA TP-2007-214612): strain linear
//          between stations (the first and last segments extended to the
//          root and to x), integrated exactly. Exact for linear moment
//          (tip force, tip moment); for a uniform load over n equal
//          intervals from the root to the tip it overestimates the tip
//          deflection by 1/(3 n^2) (the chord of a convex quadratic lies
//          above it: error q h^2 L^2 / 24EI against q L^4 / 8EI).
//   poly   least-squares polynomial of a chosen degree (<= stations - 1)
//          through the stations, integrated exactly. Exact for moment of
//          that degree; with more stations than coefficients it averages
//          out gage noise.
//   modal  least-squares fit of the curvatures of the clamped-free
//          Euler-Bernoulli modes plus a constant-curvature static term,
//          evaluated as displacement and slope. Exact for motion in the
//          fitted modes (a vibrating link) and for a tip moment; other
//          static loads within 0.3% (accuracy table in docs/estimators.md).
#pragma once

#include <strainflow/estimation/shape.hpp>

#include <Eigen/Dense>
#include <cmath>

namespace sf::est {

// --- ko ------------------------------------------------------------------

inline StationWeights ko_weights(const std::vector<double>& xs, double x) {
  const int n = static_cast<int>(xs.size());
  if (n < 2) throw std::invalid_argument("ko needs at least 2 gage stations");
  StationWeights w{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  // Breakpoints of the piecewise-linear field on [0, x].
  std::vector<double> bp{0.0};
  for (double s : xs)
    if (s > 0 && s < x) bp.push_back(s);
  bp.push_back(x);
  for (int k = 0; k < n; ++k) {
    // Station k's hat function, extended linearly beyond the end stations.
    auto f = [&](double t) {
      int seg = 0;  // segment [xs[seg], xs[seg+1]] used at t
      while (seg < n - 2 && t > xs[seg + 1]) ++seg;
      const double a = xs[seg], b = xs[seg + 1];
      const double fa = k == seg ? 1.0 : 0.0, fb = k == seg + 1 ? 1.0 : 0.0;
      return fa + (fb - fa) * (t - a) / (b - a);
    };
    for (size_t s = 0; s + 1 < bp.size(); ++s) {
      const double a = bp[s], b = bp[s + 1], m = (a + b) / 2;
      if (b <= a) continue;
      // Linear on [a, b]: trapezoid is exact for the single integral and
      // Simpson for the double one (integrand linear times linear).
      w.i1[k] += (b - a) * (f(a) + f(b)) / 2;
      w.i2[k] += (b - a) / 6 * (f(a) * (x - a) + 4 * f(m) * (x - m) + f(b) * (x - b));
    }
  }
  return w;
}

// --- poly ----------------------------------------------------------------

inline StationWeights poly_weights(const std::vector<double>& xs, double length, int degree, double x) {
  const int n = static_cast<int>(xs.size());
  if (degree < 0 || degree > n - 1)
    throw std::invalid_argument("poly degree " + std::to_string(degree) + " needs at least " +
                                std::to_string(degree + 1) + " gage sets, the link has " + std::to_string(n));
  // Scaled abscissa xi = x / L keeps the Vandermonde matrix well conditioned.
  Eigen::MatrixXd v(n, degree + 1);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j <= degree; ++j) v(k, j) = std::pow(xs[k] / length, j);
  const Eigen::MatrixXd p = v.completeOrthogonalDecomposition().pseudoInverse();  // coefficients = p * values
  StationWeights w{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  for (int j = 0; j <= degree; ++j) {
    // int_0^x (t/L)^j dt and int_0^x (t/L)^j (x - t) dt
    const double s1 = std::pow(x / length, j) * x / (j + 1);
    const double s2 = std::pow(x / length, j) * x * x / ((j + 1) * (j + 2));
    for (int k = 0; k < n; ++k) {
      w.i1[k] += p(j, k) * s1;
      w.i2[k] += p(j, k) * s2;
    }
  }
  return w;
}

// --- modal ---------------------------------------------------------------

// beta_r L of the clamped-free beam: roots of 1 + cos(bL) cosh(bL) = 0.
inline constexpr double kClampedFreeBetaL[8] = {1.875104068711961, 4.694091132974175, 7.854757438237613,
                                                10.99554073487547, 14.13716839104647, 17.27875953208824,
                                                20.42035225104125, 23.56194490180644};

// Mode r (0-based) of a clamped-free beam of length L: phi, phi', phi''
// at x, in the stable form (no cancellation of large cosh and sinh).
struct ModeValue {
  double phi, dphi, ddphi;
};
inline ModeValue clamped_free_mode(int r, double length, double x) {
  const double bl = kClampedFreeBetaL[r], beta = bl / length, z = beta * x;
  // sigma = (cosh bL + cos bL) / (sinh bL + sin bL); 1 - sigma accurately:
  const double den = std::sinh(bl) + std::sin(bl);
  const double one_minus = (std::sin(bl) - std::cos(bl) - std::exp(-bl)) / den;
  const double one_plus = 2 - one_minus;
  const double ez = std::exp(z - bl), emz = std::exp(-z);
  // cosh z - sigma sinh z and sinh z - sigma cosh z, scaled back by e^bL.
  const double ch = (one_minus * std::exp(bl) * ez + one_plus * emz) / 2;
  const double sh = (one_minus * std::exp(bl) * ez - one_plus * emz) / 2;
  const double sigma = 1 - one_minus;
  const double c = std::cos(z), s = std::sin(z);
  return {ch - (c - sigma * s), beta * (sh + (s + sigma * c)), beta * beta * (ch + (c - sigma * s))};
}

// Basis: the first `modes` clamped-free modes and, with `static_term`, a
// constant curvature. Every mode's curvature vanishes at the free tip
// (phi''(L) = 0), so modes alone cannot represent a link whose tip carries
// a moment (an offset payload, the end-effector link): fitted with modes 1-3
// a tip moment comes out 2.5% short. Spending one station on a constant
// curvature (the static correction of structural dynamics, for the
// quasi-static part of the load) keeps modes 1 and 2 exact and every static
// case of the accuracy table within 0.3%.
inline StationWeights modal_weights(const std::vector<double>& xs, double length, int modes, bool static_term,
                                    double x) {
  const int n = static_cast<int>(xs.size());
  const int cols = modes + (static_term ? 1 : 0);
  if (modes < 1 || modes > 8 || cols > n)
    throw std::invalid_argument("modal fits 1 to 8 modes" + std::string(static_term ? " plus a static term" : "") +
                                ", at most as many terms as gage sets; the link has " + std::to_string(n) +
                                " gage sets, asked for " + std::to_string(modes) + " modes");
  Eigen::MatrixXd a(n, cols);  // curvature of each basis function at each station
  for (int k = 0; k < n; ++k) {
    for (int r = 0; r < modes; ++r) a(k, r) = clamped_free_mode(r, length, xs[k]).ddphi;
    if (static_term) a(k, modes) = 1.0;
  }
  const Eigen::MatrixXd p = a.completeOrthogonalDecomposition().pseudoInverse();  // amplitudes = p * curvatures
  StationWeights w{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  for (int r = 0; r < cols; ++r) {
    double slope, defl;  // of basis function r at x
    if (r < modes) {
      const ModeValue m = clamped_free_mode(r, length, x);
      slope = m.dphi, defl = m.phi;
    } else {
      slope = x, defl = x * x / 2;  // constant unit curvature from the clamped root
    }
    for (int k = 0; k < n; ++k) {
      w.i1[k] += p(r, k) * slope;
      w.i2[k] += p(r, k) * defl;
    }
  }
  return w;
}

}  // namespace sf::est
