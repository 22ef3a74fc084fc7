// SPDX-License-Identifier: Apache-2.0
// The estimator math against closed-form beam theory and hand-worked
// geometry. Strains are generated here from internal forces (M/EI, N/EA,
// twist rate), never from the code under test.
#include <gtest/gtest.h>
#include <strainflow/estimation/chain.hpp>
#include <strainflow/estimation/fastmath.hpp>
#include <strainflow/estimation/lagrange.hpp>

#include <cmath>
#include <random>

#include "model/src/robot.hpp"
#include "tests/support/test_support.hpp"

using namespace sf::est;

namespace {

using sf::test::kRobot;

// Cantilever of the default robot's link 2 with a chosen stiffness.
struct Beam {
  sf_link_geometry g;
  double EI = 2.0e4, EA = 1.0e8;  // N m^2, N
  Beam() {
    sf_paper_arm r = sf::load_paper_arm(kRobot);
    g = r.link2;
  }
  double L() const { return g.length; }

  // Strains from an in-plane bending moment distribution M(x) (about +z,
  // positive bends toward +y), an out-of-plane one Mw(x) (positive bends
  // toward +z), an axial force N and a face shear gamma (twist).
  template <class Mv, class Mw>
  LinkStrains strains(Mv mv, Mw mw, double N = 0, double gamma = 0) const {
    LinkStrains s;
    for (int j = 0; j < 3; ++j) {
      const double x = g.gage_x[j];
      const double kv = mv(x) / EI, kw = mw(x) / EI, ea = N / EA;
      s(4 * j + 0) = ea - kv * g.h / 2;  // +y face is on the inside of a +y bend
      s(4 * j + 2) = ea + kv * g.h / 2;  // -y face
      s(4 * j + 1) = ea - kw * g.b / 2;  // +z face
      s(4 * j + 3) = ea + kw * g.b / 2;  // -z face
    }
    // Rosettes on +-y: pure shear gamma in the face plane gives e0 = e90 = 0,
    // e45 = gamma/2; the -y face is sheared the opposite way by a twist.
    s(kRpE0) = s(kRpE90) = s(kRnE0) = s(kRnE90) = 0;
    s(kRpE45) = gamma / 2;
    s(kRnE45) = -gamma / 2;
    return s;
  }
};

void expect_rel(double got, double want, double rel, const char* what) {
  EXPECT_NEAR(got, want, rel * std::abs(want)) << what;
}

TEST(Lagrange, TipForceInPlane) {
  Beam b;
  const double P = 150, L = b.L();
  const Tip t = lagrange_tip_matrix(b.g) * b.strains([&](double x) { return P * (L - x); }, [](double) { return 0.0; });
  expect_rel(t(kV), P * L * L * L / (3 * b.EI), 1e-9, "v = P L^3 / 3EI");
  expect_rel(t(kTz), P * L * L / (2 * b.EI), 1e-9, "thz = P L^2 / 2EI");
  EXPECT_NEAR(t(kW), 0, 1e-15);
  EXPECT_NEAR(t(kU), 0, 1e-15);
  EXPECT_NEAR(t(kTx), 0, 1e-15);
}

TEST(Lagrange, TipMoment) {
  Beam b;
  const double M = -80, L = b.L();
  const Tip t = lagrange_tip_matrix(b.g) * b.strains([&](double) { return M; }, [](double) { return 0.0; });
  expect_rel(t(kV), M * L * L / (2 * b.EI), 1e-9, "v = M L^2 / 2EI");
  expect_rel(t(kTz), M * L / b.EI, 1e-9, "thz = M L / EI");
}

TEST(Lagrange, UniformLoad) {
  Beam b;
  const double q = -420, L = b.L();  // N/m, downward in local y
  const Tip t = lagrange_tip_matrix(b.g) *
                b.strains([&](double x) { return q * (L - x) * (L - x) / 2; }, [](double) { return 0.0; });
  expect_rel(t(kV), q * L * L * L * L / (8 * b.EI), 1e-9, "v = q L^4 / 8EI");
  expect_rel(t(kTz), q * L * L * L / (6 * b.EI), 1e-9, "thz = q L^3 / 6EI");
}

TEST(Lagrange, UniformLoadDeflectionAlongTheLink) {
  // docs/model.md section 8 item 1: v(x) = q x^2 (6L^2 - 4Lx + x^2) / 24EI.
  Beam b;
  const double q = 300, L = b.L();
  const LinkStrains s = b.strains([&](double x) { return q * (L - x) * (L - x) / 2; }, [](double) { return 0.0; });
  for (double x : {0.2, 0.5, 0.85}) {
    const Tip t = lagrange_matrix_at(b.g, x) * s;
    expect_rel(t(kV), q * x * x * (6 * L * L - 4 * L * x + x * x) / (24 * b.EI), 1e-9, "v(x)");
  }
}

TEST(Lagrange, OutOfPlaneTipForce) {
  Beam b;
  const double P = 60, L = b.L();
  const Tip t = lagrange_tip_matrix(b.g) * b.strains([](double) { return 0.0; }, [&](double x) { return P * (L - x); });
  expect_rel(t(kW), P * L * L * L / (3 * b.EI), 1e-9, "w = P L^3 / 3EI");
  expect_rel(t(kTy), -P * L * L / (2 * b.EI), 1e-9, "thy = -dw/dx");
  EXPECT_NEAR(t(kV), 0, 1e-15);
}

TEST(Lagrange, AxialLoad) {
  Beam b;
  const double N = 5000, L = b.L();
  const Tip t = lagrange_tip_matrix(b.g) * b.strains([](double) { return 0.0; }, [](double) { return 0.0; }, N);
  expect_rel(t(kU), N * L / b.EA, 1e-9, "u = N L / EA");
  EXPECT_NEAR(t(kV), 0, 1e-15);
  EXPECT_NEAR(t(kW), 0, 1e-15);
}

TEST(Lagrange, PureTorque) {
  Beam b;
  const double T = 40, GJ = 9.0e3, L = b.L();
  const double rate = T / GJ;                         // twist per length
  const double gamma = rate * b.g.torsion_depth / 2;  // surface shear at the lever arm
  const Tip t = lagrange_tip_matrix(b.g) * b.strains([](double) { return 0.0; }, [](double) { return 0.0; }, 0, gamma);
  expect_rel(t(kTx), T * L / GJ, 1e-9, "thx = T L / GJ");
  EXPECT_NEAR(t(kV), 0, 1e-15);
}

TEST(Lagrange, RosettePairRejectsThermalOffsetAndTransverseShear) {
  Beam b;
  const double gamma = 2e-4;
  LinkStrains s = b.strains([](double) { return 0.0; }, [](double) { return 0.0; }, 0, gamma);
  const double clean = (lagrange_tip_matrix(b.g) * s)(kTx);
  // A uniform thermal output on every rosette element...
  for (int c = kRpE0; c <= kRnE90; ++c) s(c) += 3e-4;
  // ...and the same-sense shear of an out-of-plane shear force on both faces.
  s(kRpE45) += 5e-5;
  s(kRnE45) += 5e-5;
  expect_rel((lagrange_tip_matrix(b.g) * s)(kTx), clean, 1e-12, "twist unchanged");
}

// --- the chain, by hand -----------------------------------------------------

struct Robot {
  sf_paper_arm r = sf::load_paper_arm(kRobot);
  ChainGeometry g = ChainGeometry::from(r);
};

TEST(Chain, StraightOutLink2TipForcePinnedAndRigid) {
  Robot rb;
  const double v2 = 0.004, th2 = 0.006;  // local tip deflection and slope of link 2
  ChainInput in;
  in.d2 = Vec3(0, v2, 0);
  in.r2 = Vec3(0, 0, th2);
  // Pinned joint 2: link 3 hangs on at the moved joint, unrotated.
  ChainOutput o = chain_superposition(rb.g, in);
  EXPECT_NEAR(o.dp4.x(), 0, 1e-15);
  EXPECT_NEAR(o.dp4.y(), v2, 1e-15);
  EXPECT_NEAR(o.p4.x(), 1.0 + 0.9 + 0.15, 1e-12);
  EXPECT_NEAR(o.p4.y(), 0.60 + v2, 1e-12);
  EXPECT_NEAR(o.omega.z(), 0, 1e-15);
  // Rigid joint 2: the slope swings link 3 and the end effector (1.05 m).
  rb.g.m = Vec3(1, 1, 1);
  o = chain_superposition(rb.g, in);
  EXPECT_NEAR(o.dp4.y(), v2 + th2 * 1.05, 1e-15);
  EXPECT_NEAR(o.dp3.y(), v2 + th2 * 0.9, 1e-15);
  EXPECT_NEAR(o.omega.z(), th2, 1e-15);
}

TEST(Chain, ElbowAt90Link3TipForce) {
  Robot rb;
  // Link 3 points up (+Y); its local y is -X of P.
  const double v3 = 0.003, th3 = 0.005;
  ChainInput in;
  in.elbow = M_PI / 2;
  in.d3 = Vec3(0, v3, 0);
  in.r3 = Vec3(0, 0, th3);
  const ChainOutput o = chain_superposition(rb.g, in);
  // Joint 3 moves by v3 along -X; the 0.15 m end effector, pointing up,
  // swings by th3 about +Z, which also moves its tip along -X.
  EXPECT_NEAR(o.dp3.x(), -v3, 1e-15);
  EXPECT_NEAR(o.dp4.x(), -v3 - th3 * 0.15, 1e-15);
  EXPECT_NEAR(o.dp4.y(), 0, 1e-15);
  EXPECT_NEAR(o.p4.x(), 1.0 - v3 - th3 * 0.15, 1e-12);
  EXPECT_NEAR(o.p4.y(), 0.60 + 0.9 + 0.15, 1e-12);
}

TEST(Chain, Yaw90OutOfPlaneLoadOnLink2) {
  Robot rb;
  // Link 2 bent toward +Z of P: w2 at the tip, slope dw/dx = s2, so thy = -s2.
  const double w2 = 0.002, s2 = 0.003;
  ChainInput in;
  in.d2 = Vec3(0, 0, w2);
  in.r2 = Vec3(0, -s2, 0);  // thy passes a pinned joint 2 (it is out of the pin's plane)
  const ChainOutput o = chain_superposition(rb.g, in);
  EXPECT_NEAR(o.dp4.z(), w2 + s2 * 1.05, 1e-15);
  // Yaw 90 deg: Ry maps P's +Z onto G's +X and P's +X onto G's -Z.
  const Mat3 ry = rot_y(M_PI / 2);
  const Vec3 dG = ry * o.dp4, pG = ry * o.p4;
  EXPECT_NEAR(dG.x(), w2 + s2 * 1.05, 1e-15);
  EXPECT_NEAR(dG.z(), 0, 1e-15);
  EXPECT_NEAR(pG.z(), -2.05, 1e-12);
  EXPECT_NEAR(pG.x(), w2 + s2 * 1.05, 1e-12);
  EXPECT_NEAR(pG.y(), 0.60, 1e-12);
}

TEST(Chain, ActuatorStrokeRotatesEverythingBeyond) {
  Robot rb;
  // dphi = sign C dC / (A B sin psi), C^2 = A^2 + B^2 - 2AB cos psi: worked
  // here for ab at shoulder 0 (psi = psi0).
  const auto& a = rb.r.act_ab;
  const double C = std::sqrt(a.a * a.a + a.b * a.b - 2 * a.a * a.b * std::cos(a.psi0));
  const double dC = 0.001;
  const double want = a.sign * C * dC / (a.a * a.b * std::sin(a.psi0));
  EXPECT_NEAR(actuator_dphi(a, 0, dC), want, 1e-15);
  // The law of cosines, differentiated: dC/dpsi = A B sin psi / C.
  const double C2 = std::sqrt(a.a * a.a + a.b * a.b - 2 * a.a * a.b * std::cos(a.psi0 + want));
  EXPECT_NEAR(C2 - C, dC, 1e-3 * dC);  // first order in dC
  ChainInput in;
  in.dphi_ab = 1e-3;
  const ChainOutput o = chain_superposition(rb.g, in);
  EXPECT_NEAR(o.dp4.y(), 1e-3 * 2.05, 1e-15);  // straight arm: the EECP moves on a 2.05 m radius
}

// --- superposition against exact -------------------------------------------

ChainInput random_input(std::mt19937_64& rng, const Robot& rb, double strain) {
  std::uniform_real_distribution<double> u(-1, 1);
  LinkStrains s2, s3;
  for (int k = 0; k < 18; ++k) s2(k) = strain * u(rng), s3(k) = strain * u(rng);
  const Tip t2 = lagrange_tip_matrix(rb.r.link2) * s2, t3 = lagrange_tip_matrix(rb.r.link3) * s3;
  ChainInput in;
  in.shoulder = u(rng);
  in.elbow = 1.5 * u(rng);
  in.d2 = t2.head<3>();
  in.r2 = t2.tail<3>();
  in.d3 = t3.head<3>();
  in.r3 = t3.tail<3>();
  return in;
}

TEST(Chain, SuperpositionAgreesWithExactToSecondOrder) {
  Robot rb;
  std::mt19937_64 rng(7);
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const ChainInput in = random_input(rng, rb, 1e-4);
    const ChainOutput a = chain_superposition(rb.g, in), b = chain_exact(rb.g, in);
    const double rel = (a.dp4 - b.dp4).norm() / b.dp4.norm();
    worst = std::max(worst, rel);
    EXPECT_LT((a.omega - b.omega).norm(), 0.01 * b.omega.norm());
  }
  EXPECT_LT(worst, 0.01) << "worst relative difference of EECP deflection";
  EXPECT_GT(worst, 0) << "the variants should not be identical";
}

TEST(Chain, ExactMatchesIndependentRotationComposition) {
  Robot rb;
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    ChainInput in = random_input(rng, rb, 3e-3);
    in.dphi_ab = 2e-3;
    in.dphi_de = -1e-3;
    // Composition with Eigen's AngleAxis (not the code's Rodrigues).
    using AA = Eigen::AngleAxisd;
    auto rv = [](const Vec3& w) { return w.norm() > 0 ? AA(w.norm(), w.normalized()) : AA(0, Vec3::UnitZ()); };
    const Vec3 z = Vec3::UnitZ();
    const double phi1 = in.shoulder, phi2 = in.shoulder + in.elbow, phi3 = phi2 + rb.r.ee_angle;
    const Mat3 R2 = AA(phi1 + in.dphi_ab, z).toRotationMatrix();
    const Vec3 p2 = rb.g.base + R2 * (Vec3(1.0, 0, 0) + in.d2);
    const Vec3 m(1, 1, 0);
    const Mat3 R3 = R2 * rv(m.cwiseProduct(in.r2)).toRotationMatrix() * AA(in.elbow + in.dphi_de, z).toRotationMatrix();
    const Vec3 p3 = p2 + R3 * (Vec3(0.9, 0, 0) + in.d3);
    const Mat3 R4 = R3 * rv(in.r3).toRotationMatrix() * AA(rb.r.ee_angle, z).toRotationMatrix();
    const Vec3 p4 = p3 + R4 * Vec3(0.15, 0, 0);
    const ChainOutput o = chain_exact(rb.g, in);
    EXPECT_LT((o.p4 - p4).norm(), 1e-9 * p4.norm());
    EXPECT_LT((o.p3 - p3).norm(), 1e-9 * p3.norm());
    // Rotation vector: rotating by it reproduces R4 Rz(phi3)^T.
    const Mat3 rel = R4 * AA(phi3, z).toRotationMatrix().transpose();
    EXPECT_LT((rv(o.omega).toRotationMatrix() - rel).norm(), 1e-9);
  }
}

// Eq. 5.7 composed directly in long double with Eigen's quaternions (no
// conjugation identity, no series): the oracle for the two double versions.
struct LongExact {
  Eigen::Matrix<long double, 3, 1> p2, p3, p4, omega;
};
LongExact long_exact(const ChainGeometry& g, const ChainInput& in) {
  using L = long double;
  using V = Eigen::Matrix<L, 3, 1>;
  using Q = Eigen::Quaternion<L>;
  const auto qz = [](L a) { return Q(Eigen::AngleAxis<L>(a, V::UnitZ())); };
  const auto qexp = [](const Vec3& w) {
    const V v = w.cast<L>();
    return v.norm() > 0 ? Q(Eigen::AngleAxis<L>(v.norm(), v / v.norm())) : Q::Identity();
  };
  const L phi1 = in.shoulder, phi2 = L(in.shoulder) + in.elbow, phi3 = phi2 + g.ee_angle;
  const Q r2 = qz(phi1 + in.dphi_ab);
  const Q r3 = r2 * qexp(g.m.cwiseProduct(in.r2)) * qz(L(in.elbow) + in.dphi_de);
  const Q r4 = r3 * qexp(in.r3) * qz(L(g.ee_angle));
  LongExact o;
  o.p2 = g.base.cast<L>() + r2 * (V(g.l2, 0, 0) + in.d2.cast<L>());
  o.p3 = o.p2 + r3 * (V(g.l3, 0, 0) + in.d3.cast<L>());
  o.p4 = o.p3 + r4 * V(g.l4, 0, 0);
  Q rel = r4 * qz(phi3).conjugate();
  if (rel.w() < 0) rel.coeffs() = -rel.coeffs();
  const V v = rel.vec();
  const L n = v.norm();
  o.omega = n > 0 ? V(2 * std::atan2(n, rel.w()) / n * v) : V::Zero();
  return o;
}

TEST(Chain, FastExactMatchesLongDoubleAndTheMatrixForm) {
  // chain_exact (no matrices, series for small angles) and
  // chain_exact_reference (eq. 5.7 as 3x3 products, exp_so3, log_so3)
  // against the long-double oracle: strains from 1e-7 to 3e-2 (tip
  // rotations from below a microradian past the series' range), with and
  // without actuator turns, pinned and rigid.
  Robot rb;
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  double fast_p = 0, fast_d = 0, fast_o = 0, ref_d = 0, ref_o = 0, agree = 0;
  for (int rigid = 0; rigid < 2; ++rigid) {
    ChainGeometry g = rb.g;
    g.m = rigid ? Vec3(1, 1, 1) : Vec3(1, 1, 0);
    for (int trial = 0; trial < 4000; ++trial) {
      const double strain = std::pow(10.0, -7 + 5.5 * (trial % 100) / 99.0);
      ChainInput in = random_input(rng, rb, strain);
      if (trial % 3 == 0) in.dphi_ab = 0.02 * u(rng), in.dphi_de = 0.02 * u(rng);
      const ChainOutput f = chain_exact(g, in), r = chain_exact_reference(g, in);
      const LongExact x = long_exact(g, in);
      const Nominal nom = nominal(g, angles(g, in.shoulder, in.elbow));
      // Errors relative to the quantity, with a floor at rounding (1e-15 m,
      // 1e-15 rad): a deflection is a difference of positions of order 1 m.
      const auto err = [](const Vec3& a, const Eigen::Matrix<long double, 3, 1>& b) {
        return static_cast<double>((a.cast<long double>() - b).norm() / std::max<long double>(b.norm(), 1e-3L));
      };
      const auto derr = [&](const ChainOutput& o) {
        const auto d = [&](const Vec3& dp, const Vec3& p0, const Eigen::Matrix<long double, 3, 1>& pl) {
          const Eigen::Matrix<long double, 3, 1> dl = pl - p0.cast<long double>();
          return static_cast<double>((dp.cast<long double>() - dl).norm() / (dl.norm() + 1e-3L));
        };
        return std::max({d(o.dp2, nom.p2, x.p2), d(o.dp3, nom.p3, x.p3), d(o.dp4, nom.p4, x.p4)});
      };
      const auto oerr = [&](const ChainOutput& o) {
        return static_cast<double>((o.omega.cast<long double>() - x.omega).norm() / (x.omega.norm() + 1e-3L));
      };
      fast_p = std::max({fast_p, err(f.p2, x.p2), err(f.p3, x.p3), err(f.p4, x.p4)});
      fast_d = std::max(fast_d, derr(f));
      fast_o = std::max(fast_o, oerr(f));
      ref_d = std::max(ref_d, derr(r));
      ref_o = std::max(ref_o, oerr(r));
      // And against today's matrix form directly, where the quantities are
      // well above rounding (a deflection of 1 mm carries 1e-12 of it from
      // rounding the positions it is the difference of): over 1 cm, 1e-3 rad.
      if (r.dp4.norm() > 1e-2) agree = std::max(agree, (f.dp4 - r.dp4).norm() / r.dp4.norm());
      if (r.omega.norm() > 1e-3) agree = std::max(agree, (f.omega - r.omega).norm() / r.omega.norm());
    }
  }
  std::printf(
      "exact chain against long double (error / (|x| + 1e-3)): fast: positions %.1e, deflections %.1e, "
      "rotation %.1e; matrix form: deflections %.1e, rotation %.1e; fast vs matrix form %.1e relative\n",
      fast_p, fast_d, fast_o, ref_d, ref_o, agree);
  EXPECT_LT(fast_p, 1e-15);
  EXPECT_LT(fast_d, 1e-12);
  EXPECT_LT(fast_o, 1e-12);
  EXPECT_LE(fast_o, ref_o * 1.01) << "the fast form is no less accurate than the matrix form";
  EXPECT_LT(agree, 1e-12);
}

}  // namespace

namespace {

TEST(FastMath, SincosMatchesLibm) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-20, 20);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = i % 10 == 0 ? 4000 * u(rng) : u(rng);
    double s, c;
    sf::est::sincos_fast(x, s, c);
    worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
  }
  EXPECT_LT(worst, 4e-16);
  for (double x : {0.0, M_PI / 4, M_PI / 2, M_PI, -M_PI / 2, 3 * M_PI / 2}) {
    double s, c;
    sf::est::sincos_fast(x, s, c);
    EXPECT_NEAR(s, std::sin(x), 4e-16) << x;
    EXPECT_NEAR(c, std::cos(x), 4e-16) << x;
  }
}

}  // namespace
