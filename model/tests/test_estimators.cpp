// SPDX-License-Identifier: Apache-2.0
// ko, poly and modal against closed forms computed here: cantilever load
// cases (M/EI integrated by hand) and textbook clamped-free mode shapes.
#include <gtest/gtest.h>
#include <strainflow/estimation/estimators.hpp>
#include <strainflow/estimation/lagrange.hpp>

#include <cmath>
#include <functional>

#include "model/src/robot.hpp"
#include "tests/support/test_support.hpp"

using namespace sf::est;

namespace {

using sf::test::kRobot;

// Tip deflection and slope from station curvatures and weights.
double tip_v(const StationWeights& w, const std::vector<double>& xs, const std::function<double(double)>& k) {
  double v = 0;
  for (size_t i = 0; i < xs.size(); ++i) v += w.i2[i] * k(xs[i]);
  return v;
}
double tip_slope(const StationWeights& w, const std::vector<double>& xs, const std::function<double(double)>& k) {
  double v = 0;
  for (size_t i = 0; i < xs.size(); ++i) v += w.i1[i] * k(xs[i]);
  return v;
}

// The textbook clamped-free mode shape, written independently of the code's
// rearranged form: cosh - cos - sigma (sinh - sin).
double mode(int r, double L, double x, bool curvature) {
  const double bl = kClampedFreeBetaL[r], b = bl / L, z = b * x;
  const double sg = (std::cosh(bl) + std::cos(bl)) / (std::sinh(bl) + std::sin(bl));
  if (!curvature) return std::cosh(z) - std::cos(z) - sg * (std::sinh(z) - std::sin(z));
  return b * b * (std::cosh(z) + std::cos(z) - sg * (std::sinh(z) + std::sin(z)));
}

const double kL = 1.0, kEI = 2.0e4;

TEST(Ko, ExactForTipForceAndMomentOnTheDefaultLink) {
  const sf_paper_arm r = sf::load_paper_arm(kRobot);
  const auto xs = stations(r.link2);
  const StationWeights w = ko_weights(xs, kL);
  const double P = 120, M = -40;
  auto kf = [&](double x) { return P * (kL - x) / kEI; };
  auto km = [&](double) { return M / kEI; };
  EXPECT_NEAR(tip_v(w, xs, kf), P / (3 * kEI), 1e-9 * P / (3 * kEI));
  EXPECT_NEAR(tip_slope(w, xs, kf), P / (2 * kEI), 1e-9 * P / (2 * kEI));
  EXPECT_NEAR(tip_v(w, xs, km), M / (2 * kEI), 1e-9 * std::abs(M) / (2 * kEI));
}

TEST(Ko, UniformLoadOverestimatedByOneThirdNSquared) {
  for (int n : {2, 4, 7}) {
    std::vector<double> xs;
    for (int i = 0; i <= n; ++i) xs.push_back(kL * i / n);  // stations from root to tip
    const double q = 300;
    auto k = [&](double x) { return q * (kL - x) * (kL - x) / (2 * kEI); };
    const double exact = q / (8 * kEI);
    const double rel = (tip_v(ko_weights(xs, kL), xs, k) - exact) / exact;
    EXPECT_NEAR(rel, 1.0 / (3.0 * n * n), 1e-9) << n << " intervals";
  }
}

TEST(Poly, DegreeThreeIsExactForATriangularLoad) {
  // Five stations; load falling linearly from q at the root to 0 at the tip:
  // M(x) = q (L-x)^3 / 6L, v(L) = q L^4 / 30EI, slope q L^3 / 24EI.
  const std::vector<double> xs = {0.1, 0.3, 0.5, 0.7, 0.9};
  const double q = 500;
  auto k = [&](double x) { return q * std::pow(kL - x, 3) / (6 * kL * kEI); };
  const StationWeights w = poly_weights(xs, kL, 3, kL);
  EXPECT_NEAR(tip_v(w, xs, k), q / (30 * kEI), 1e-9 * q / (30 * kEI));
  EXPECT_NEAR(tip_slope(w, xs, k), q / (24 * kEI), 1e-9 * q / (24 * kEI));
  // Degree 2 cannot be exact for it.
  EXPECT_GT(std::abs(tip_v(poly_weights(xs, kL, 2, kL), xs, k) - q / (30 * kEI)), 1e-4 * q / (30 * kEI));
}

TEST(Poly, LeastSquaresAveragesNoise) {
  // Constant curvature with alternating +-noise at 6 stations: degree 0
  // averages it away exactly.
  const std::vector<double> xs = {0.1, 0.25, 0.4, 0.55, 0.7, 0.85};
  const double k0 = 1e-3, e = 1e-4;
  const StationWeights w = poly_weights(xs, kL, 0, kL);
  double v = 0;
  for (size_t s = 0; s < xs.size(); ++s) v += w.i2[s] * (k0 + (s % 2 ? e : -e));
  EXPECT_NEAR(v, k0 * kL * kL / 2, 1e-15);
}

TEST(Poly, DegreeTwoOnThreeSetsIsLagrange) {
  const sf_paper_arm r = sf::load_paper_arm(kRobot);
  const auto p = poly_weights(stations(r.link3), r.link3.length, 2, r.link3.length);
  const auto l = lagrange_weights(r.link3, r.link3.length);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(p.i1[k], l.i1[k], 1e-12);
    EXPECT_NEAR(p.i2[k], l.i2[k], 1e-12);
  }
}

TEST(Poly, RefusesDegreeTheStationsCannotCarry) {
  try {
    poly_weights({0.1, 0.4, 0.7}, 1.0, 3, 1.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("degree 3 needs at least 4 gage sets, the link has 3"), std::string::npos);
  }
}

TEST(Modal, ModeShapesAreTheTextbookOnes) {
  for (int r = 0; r < 8; ++r)
    for (double x : {0.0, 0.3, 0.77, 1.0}) {
      const ModeValue m = clamped_free_mode(r, kL, x);
      EXPECT_NEAR(m.phi, mode(r, kL, x, false), 1e-8) << r << " " << x;
      EXPECT_NEAR(m.ddphi, mode(r, kL, x, true), 1e-8 * std::pow(kClampedFreeBetaL[r], 2)) << r << " " << x;
    }
}

TEST(Modal, TwoModeVibrationExactWhereLagrangeIsOffByPercents) {
  const sf_paper_arm r = sf::load_paper_arm(kRobot);
  const sf_link_geometry& g = r.link2;
  const auto xs = stations(g);
  const StationWeights modal = modal_weights(xs, g.length, 2, true, g.length);
  const StationWeights lag = lagrange_weights(g, g.length);
  for (double a2 : {0.3, -0.3}) {
    auto k = [&](double x) { return 1e-3 * (mode(0, g.length, x, true) + a2 * mode(1, g.length, x, true)); };
    const double truth = 1e-3 * (mode(0, g.length, g.length, false) + a2 * mode(1, g.length, g.length, false));
    const double em = std::abs(tip_v(modal, xs, k) - truth) / std::abs(truth);
    const double el = std::abs(tip_v(lag, xs, k) - truth) / std::abs(truth);
    EXPECT_LT(em, 0.005) << a2;
    EXPECT_GT(el, 0.02) << a2;  // the paper's fit: 2.8% and 4.4% here
  }
}

TEST(Modal, StaticLoadsWithinOnePercent) {
  const sf_paper_arm r = sf::load_paper_arm(kRobot);
  const sf_link_geometry& g = r.link2;
  const auto xs = stations(g);
  const StationWeights w = modal_weights(xs, g.length, 2, true, g.length);
  const double L = g.length;
  struct C {
    std::function<double(double)> k;
    double v;
  };
  const std::vector<C> cases = {{[&](double x) { return (L - x) / kEI; }, L * L * L / (3 * kEI)},
                                {[&](double) { return 1 / kEI; }, L * L / (2 * kEI)},
                                {[&](double x) { return (L - x) * (L - x) / (2 * kEI); }, std::pow(L, 4) / (8 * kEI)}};
  for (const auto& c : cases) EXPECT_LT(std::abs(tip_v(w, xs, c.k) - c.v) / c.v, 0.01);
}

}  // namespace
