// SPDX-License-Identifier: Apache-2.0
// A section's torsion (<strainflow/section.hpp>) against sources of its
// own: Saint-Venant's solid rectangle against the coefficients Timoshenko
// and Goodier tabulate (Theory of Elasticity, section 109), and against a
// finite-difference solution of Prandtl's stress function worked out here;
// Bredt's tube against its closed form; the lever the shape stages use.
#include <gtest/gtest.h>
#include <strainflow/section.hpp>

#include <cmath>
#include <vector>

namespace {

// Timoshenko and Goodier's table for a rectangle of sides a (short) and b:
// tau_max = k G theta a, M_t = k1 G theta a^3 b, tau_max = M_t / (k2 a^2 b).
struct Row {
  double ratio, k, k1, k2;
};
constexpr Row kTable[] = {{1.0, 0.675, 0.1406, 0.208}, {1.5, 0.848, 0.196, 0.231}, {2.0, 0.930, 0.229, 0.246},
                          {3.0, 0.985, 0.263, 0.267},  {4.0, 0.997, 0.281, 0.282}, {5.0, 0.999, 0.291, 0.291},
                          {10.0, 1.000, 0.312, 0.312}};

TEST(Section, SaintVenantRectangleIsTimoshenkoAndGoodiersTable) {
  const double a = 0.012;  // the short side along y: the +-y faces are the long sides, where tau_max is
  for (const Row& r : kTable) {
    const double b = r.ratio * a;
    const sf::section::Torsion t = sf::section::solid_rectangle(a, b);
    const double k = t.lever / 2 / a;  // lever = 2 tau / (G theta')
    const double k1 = t.j / (a * a * a * b);
    // The table's last digit, rounded.
    EXPECT_NEAR(k, r.k, 0.0006) << "b/a " << r.ratio;
    EXPECT_NEAR(k1, r.k1, r.ratio == 1.0 ? 0.00006 : 0.0006) << "b/a " << r.ratio;
    EXPECT_NEAR(k1 / k, r.k2, 0.0006) << "b/a " << r.ratio;
    // tau per unit torque at the faces: k G theta a over G J.
    EXPECT_NEAR(t.face_shear * t.j, k * a, 1e-15);
  }
  // A thin strip: J -> a^3 b / 3, tau_max -> G theta a.
  const sf::section::Torsion strip = sf::section::solid_rectangle(0.001, 1.0);
  EXPECT_NEAR(strip.j / (1e-9 * 1.0), (1 - 0.630 * 0.001) / 3, 2e-6);  // (1 - 0.630 a/b) / 3, its next term
  EXPECT_NEAR(strip.lever, 2 * 0.001, 1e-12);
}

// Prandtl's stress function on a grid: laplacian(phi) = -2 (G theta' = 1),
// phi = 0 on the boundary, by successive over-relaxation. Then J = 2 int
// phi, and the shear at a face's middle is phi's slope there.
struct Prandtl {
  double j, tau_y_face, tau_z_face;  // the +-y faces (normal y) and the +-z faces
};
Prandtl prandtl(double h, double b, int ny) {
  const double d = h / ny;
  const int nz = static_cast<int>(std::lround(b / d));
  std::vector<double> phi(static_cast<size_t>((ny + 1) * (nz + 1)), 0.0);
  auto at = [&](int i, int k) -> double& { return phi[static_cast<size_t>(i * (nz + 1) + k)]; };
  const double w = 2 / (1 + std::sin(M_PI / std::max(ny, nz)));
  for (int sweep = 0; sweep < 20000; ++sweep) {
    double change = 0;
    for (int i = 1; i < ny; ++i)
      for (int k = 1; k < nz; ++k) {
        const double gs = (at(i - 1, k) + at(i + 1, k) + at(i, k - 1) + at(i, k + 1) + 2 * d * d) / 4;
        const double next = at(i, k) + w * (gs - at(i, k));
        change = std::max(change, std::fabs(next - at(i, k)));
        at(i, k) = next;
      }
    if (change < 1e-15) break;
  }
  double sum = 0;  // the trapezoid rule (phi is 0 on the boundary)
  for (int i = 1; i < ny; ++i)
    for (int k = 1; k < nz; ++k) sum += at(i, k);
  Prandtl p;
  p.j = 2 * sum * d * d;
  // One-sided, second order: phi'(0) = (-3 phi0 + 4 phi1 - phi2) / 2d, phi0 = 0.
  p.tau_y_face = (4 * at(1, nz / 2) - at(2, nz / 2)) / (2 * d);
  p.tau_z_face = (4 * at(ny / 2, 1) - at(ny / 2, 2)) / (2 * d);
  return p;
}

TEST(Section, SaintVenantRectangleIsPrandtlsStressFunctionOnAGrid) {
  // A 30 x 12 mm bar both ways up: the +-y faces long (h = 12 mm) or short (h = 30 mm).
  const double s = 0.012, l = 0.030;
  const Prandtl p = prandtl(s, l, 48);  // h along y = 12 mm: 48 x 120 cells
  for (const bool y_short : {true, false}) {
    const double h = y_short ? s : l, b = y_short ? l : s;
    const sf::section::Torsion t = sf::section::solid_rectangle(h, b);
    EXPECT_NEAR(t.j, p.j, 2e-3 * p.j);
    // tau / (G theta') at the +-y faces: the long sides' where h is short.
    const double tau = y_short ? p.tau_y_face : p.tau_z_face;
    EXPECT_NEAR(t.lever / 2, tau, 2e-3 * tau) << (y_short ? "long" : "short") << " sides at +-y";
  }
  // The short side's shear is 0.795 of the long side's at b/h = 2.5: not h's.
  EXPECT_LT(p.tau_z_face, 0.8 * p.tau_y_face);
}

// Bredt: a closed tube of wall t with mean line (h - t) x (b - t) carries
// torque T as the shear flow q = T / (2 A_m); J = 4 A_m^2 t / p_m. The
// twist rate T / (G J) from the faces' shear gamma = q / (t G) is
// gamma p_m / (2 A_m) = 2 gamma / lever: lever = 4 A_m / p_m.
TEST(Section, BredtTubeIsItsClosedForm) {
  const double h = 0.040, b = 0.030, t = 0.003;
  const double am = (h - t) * (b - t), pm = 2 * ((h - t) + (b - t));
  const sf::section::Torsion tube = sf::section::tube(h, b, t);
  EXPECT_NEAR(tube.j, 4 * am * am * t / pm, 1e-20);
  EXPECT_NEAR(tube.face_shear, 1 / (2 * am * t), 1e-6);
  EXPECT_NEAR(tube.lever, 2 * (h - t) * (b - t) / ((h - t) + (b - t)), 1e-15);
  // Neither h (the paper's default) nor h - t: 31.2 mm against 40 and 37.
  EXPECT_NEAR(tube.lever, 0.0312188, 1e-7);
  // A square tube's lever is its mean side, h - t.
  EXPECT_NEAR(sf::section::tube(0.0508, 0.0508, 0.003175).lever, 0.0508 - 0.003175, 1e-15);
  // The link's section: a tube where it has a wall.
  EXPECT_EQ(sf::section::rectangle(h, b, t).lever, tube.lever);
  EXPECT_EQ(sf::section::rectangle(h, b, 0).lever, sf::section::solid_rectangle(h, b).lever);
}

}  // namespace
