// SPDX-License-Identifier: Apache-2.0
// Arms other than the paper's, from their URDFs, through the real binary:
// sim_arm -> lagrange or poly -> chain -> csv. The planar two-link arm
// under its payload and its own weight against the frame's closed form,
// worked out here from beam theory; both example arms' estimates against
// the simulator's truth with gage noise.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kConfigs = fs::path(STRAINFLOW_SOURCE_DIR) / "pipeline_configs";

using ArmTest = sf::test::TempDirTest;

// The planar arm straight out along +x, gravity -z: both links bend down,
// out of the arm's plane, about their y axes (EI = E h b^3 / 12, b the
// side along z). Fore (L2 = 0.45 m) carries the payload P at e = 0.05 m
// beyond its tip (the gripper) and its own weight q2; upper (L1 = 0.6 m)
// carries all of that at its tip and its own weight q1. Cantilever
// formulas: w = -(F L^3/3 + M L^2/2 + q L^4/8) / EI, slope
// th = -(F L^2/2 + M L + q L^3/6) / EI; to first order the EECP drops by
// w1 + th1 (L2 + e) + w2 + th2 e.
TEST_F(ArmTest, PlanarTwoLinkSagsAsTheFramesClosedFormSays) {
  const double E = 69.0e9, rho = 2700, P = 2, g = 9.81;
  const double L1 = 0.60, L2 = 0.45, e = 0.05;
  const double h1 = 0.030, b1 = 0.012, h2 = 0.025, b2 = 0.010;
  const double EI1 = E * h1 * b1 * b1 * b1 / 12, EI2 = E * h2 * b2 * b2 * b2 / 12;
  const double q1 = rho * h1 * b1 * g, q2 = rho * h2 * b2 * g;
  const double F2 = P * g, M2 = P * g * e;
  const double w2 = -(F2 * L2 * L2 * L2 / 3 + M2 * L2 * L2 / 2 + q2 * L2 * L2 * L2 * L2 / 8) / EI2;
  const double th2 = -(F2 * L2 * L2 / 2 + M2 * L2 + q2 * L2 * L2 * L2 / 6) / EI2;
  const double F1 = F2 + q2 * L2, M1 = F2 * (L2 + e) + q2 * L2 * L2 / 2;
  const double w1 = -(F1 * L1 * L1 * L1 / 3 + M1 * L1 * L1 / 2 + q1 * L1 * L1 * L1 * L1 / 8) / EI1;
  const double th1 = -(F1 * L1 * L1 / 2 + M1 * L1 + q1 * L1 * L1 * L1 / 6) / EI1;
  const double dz = w1 + th1 * (L2 + e) + w2 + th2 * e;
  const std::string csv = (dir_ / "planar.csv").string();
  std::string out;
  ASSERT_EQ(
      cli({"run", (kConfigs / "planar_two_link.yaml").string(), "--set", "nodes.acquire.motion=hold", "--set",
           "nodes.acquire.rate_hz=max", "--set", "nodes.rbme.variant=superposition", "--set", "nodes.csv.path=" + csv,
           "--set", "nodes.csv.extra=[true_upper_w, true_upper_ty, true_fore_w, true_dz]", "--scans", "100"},
          &out),
      0)
      << out;
  const sf::test::Table t = sf::test::read_table(csv);
  ASSERT_EQ(t.rows.size(), 100u);
  // The simulator's tips are the cantilever formulas (ty = -dw/dx).
  EXPECT_NEAR(t.at(0, "true_upper_w"), w1, 1e-12 * std::abs(w1));
  EXPECT_NEAR(t.at(0, "true_upper_ty"), -th1, 1e-12 * std::abs(th1));
  EXPECT_NEAR(t.at(0, "true_fore_w"), w2, 1e-12 * std::abs(w2));
  // lagrange recovers them (the moments are quadratic along each link),
  // and the first-order chain adds them up as the closed form does.
  EXPECT_NEAR(t.at(0, "upper_w"), w1, 1e-9 * std::abs(w1));
  EXPECT_NEAR(t.at(0, "dz"), dz, 1e-9 * std::abs(dz));
  EXPECT_NEAR(t.at(0, "dx"), 0, 1e-9 * std::abs(dz));
  // The simulator's EECP composes rotations exactly: the same to first
  // order (|th| ~ 0.05 here, the rest within th^2 (L1 + L2)).
  EXPECT_NEAR(t.at(0, "true_dz"), dz, th1 * th1 * (L1 + L2 + e));
  EXPECT_GT(std::abs(dz), 0.02);  // a deflection worth measuring: 3.6 cm
}

// The end effector's mass (ee_mass) halfway from its joint to the EECP:
// on the planar arm straight out, m at e/2 = 0.025 m beyond fore's tip (the
// tool's joint sits there), so fore's tip carries F = m g and M = m g e/2
// and drops by w2 = -(F L2^3/3 + M L2^2/2 + q2 L2^4/8) / EI2 (no payload).
TEST_F(ArmTest, TheEndEffectorsMassHangsHalfwayToTheEecp) {
  const double E = 69.0e9, rho = 2700, m = 3, g = 9.81, L2 = 0.45, e = 0.05, h2 = 0.025, b2 = 0.010;
  const double EI2 = E * h2 * b2 * b2 * b2 / 12, q2 = rho * h2 * b2 * g;
  const double F = m * g, M = m * g * e / 2;
  const double w2 = -(F * L2 * L2 * L2 / 3 + M * L2 * L2 / 2 + q2 * L2 * L2 * L2 * L2 / 8) / EI2;
  const std::string csv = (dir_ / "ee.csv").string();
  std::string out;
  ASSERT_EQ(cli({"run", (kConfigs / "planar_two_link.yaml").string(), "--set",
                 "nodes.acquire={plugin: sim_arm, rate_hz: max, ee_mass: 3}", "--set", "nodes.csv.path=" + csv, "--set",
                 "nodes.csv.extra=[true_fore_w]", "--scans", "10"},
                &out),
            0)
      << out;
  EXPECT_NEAR(sf::test::read_table(csv).at(0, "true_fore_w"), w2, 1e-12 * std::abs(w2));
}

// Both example arms, swinging, with gage noise: the EECP estimate against
// the simulator's truth, as the paper's arm's accuracy tests do. Without
// noise the static loads' moments are polynomials the fits take exactly;
// with it the error grows with the lever arms over the strains: the
// excavator's stiff boom (3.5 m of reach, a few tens of microstrain) needs
// a quieter board than the bench arm for the same 2.5%.
TEST_F(ArmTest, ExampleArmsTrackTheirTruthThroughNoise) {
  for (const auto& [arm, noise] : {std::pair{"planar_two_link", "2e-6"}, std::pair{"excavator_boom", "1e-7"}}) {
    for (const char* n : {"0", noise}) {
      const std::string csv = (dir_ / (std::string(arm) + ".csv")).string();
      std::string out;
      ASSERT_EQ(cli({"run", (kConfigs / (std::string(arm) + ".yaml")).string(), "--set", "nodes.acquire.rate_hz=max",
                     "--set", std::string("nodes.acquire.noise=") + n, "--set", "nodes.acquire.signal_rate_hz=100",
                     "--set", "nodes.csv.path=" + csv, "--scans", "2000"},
                    &out),
                0)
          << arm << ": " << out;
      const sf::test::Table t = sf::test::read_table(csv);
      ASSERT_EQ(t.rows.size(), 2000u) << arm;
      double worst = 0, biggest = 0, moved = 0;
      for (size_t r = 0; r < t.rows.size(); ++r) {
        double err2 = 0, d2 = 0;
        for (const char* c : {"x", "y", "z"}) {
          const double d = t.at(r, c) - t.at(r, std::string("true_") + c);
          err2 += d * d;
        }
        d2 = t.at(r, "true_dz") * t.at(r, "true_dz");
        worst = std::max(worst, std::sqrt(err2));
        biggest = std::max(biggest, std::sqrt(d2));
        moved = std::max(moved, std::abs(t.at(r, "x") - t.at(0, "x")));
      }
      EXPECT_GT(moved, 0.05) << arm << ": the arm swings";
      EXPECT_GT(biggest, 1e-3) << arm << ": it sags measurably";
      EXPECT_LT(worst, std::string(n) == "0" ? 1e-12 : 0.025 * biggest)
          << arm << " with noise " << n << ": worst EECP error " << worst << " m of a sag of " << biggest << " m";
    }
  }
}

// sim_arm's own parameters, refused before the run (exit 2) at the key.
// sim_arm reads its gages through the board (sim_board.hpp), as sim does:
// the same hold pose as above, once as strain and once as quarter-bridge
// ratios with lead wires, a gain, a zero offset and a gage set moved. By
// hand: NI's quarter bridge reads vr = -GF es / (4 + 2 GF es), es = e' /
// (1 + RL/Rg); e' = 1.03 e for the gained gage, e + 2e-6 for the offset
// one; set 2 of upper moved to x = 0.26 m reads the bending of the moment
// there, M = M1 + F1 a + q1 a^2 / 2 (a = L1 - x), over EI on its +-z faces.
TEST_F(ArmTest, SimArmReadsItsGagesThroughTheBoard) {
  const double E = 69.0e9, rho = 2700, P = 2, g = 9.81, L1 = 0.60, L2 = 0.45, e = 0.05;
  const double h1 = 0.030, b1 = 0.012, h2 = 0.025, b2 = 0.010;
  const double q1 = rho * h1 * b1 * g, q2 = rho * h2 * b2 * g;
  const double F1 = P * g + q2 * L2, M1 = P * g * (L2 + e) + q2 * L2 * L2 / 2;
  const double EI1 = E * h1 * b1 * b1 * b1 / 12;
  const auto run = [&](const std::string& name, const std::string& acquire_extra) {
    const std::string csv = (dir_ / (name + ".csv")).string();
    std::string out;
    EXPECT_EQ(cli({"run", (kConfigs / "planar_two_link.yaml").string(), "--set",
                   "nodes.csv.path=" + (dir_ / (name + "_e.csv")).string(), "--set",
                   "nodes.scan={plugin: csv, input: acquire, format: scan, path: " + csv + "}", "--scans", "10",
                   "--set", "nodes.acquire={plugin: sim_arm, rate_hz: max, payload: 2" + acquire_extra + "}"},
                  &out),
              0)
        << out;
    return sf::test::read_table(csv);
  };
  const sf::test::Table ideal = run("ideal", "");
  const sf::test::Table board =
      run("board",
          ", output: bridge, gage_factor: 2.1, lead_resistance: 7, gage_gain: {upper_s1_g2: 1.03}, "
          "gage_offset: {fore_s2_g4: 2.0e-6}, station_x: {upper_s2: 0.26}");
  const auto bridge = [](double strain) {
    const double es = strain / (1 + 7.0 / 350);
    return -2.1 * es / (4 + 2 * 2.1 * es);
  };
  for (const char* c : {"upper_s1_g1", "upper_s3_g2", "fore_s1_g2", "fore_rp_e45"})
    EXPECT_NEAR(board.at(0, c), bridge(ideal.at(0, c)), 1e-18) << c;
  EXPECT_NEAR(board.at(0, "upper_s1_g2"), bridge(1.03 * ideal.at(0, "upper_s1_g2")), 1e-18);
  EXPECT_NEAR(board.at(0, "fore_s2_g4"), bridge(ideal.at(0, "fore_s2_g4") + 2.0e-6), 1e-18);
  const double a = L1 - 0.26, moved = (M1 + F1 * a + q1 * a * a / 2) * (b1 / 2) / EI1;
  const double es = -board.at(0, "upper_s2_g2") * 4 / (2.1 + 2 * 2.1 * board.at(0, "upper_s2_g2"));
  EXPECT_NEAR(std::abs(es * (1 + 7.0 / 350)), moved, 1e-12 * moved);
  EXPECT_GT(std::abs(std::abs(ideal.at(0, "upper_s2_g2")) - moved), 1e-7);  // the drawn station reads otherwise
}

// The UR-style arm (robots/ur_style_arm.urdf, UR5's published numbers) at
// zero joint angles stands straight out along the base's +x; its beams run
// along their links' +z, which the shoulder's rpy (0, pi/2, 0) turns onto
// the base's +x, and their faces +y, +z onto the base's +y, +z. By hand
// from the URDF's origins: the upper arm's axis is y = 0.13585, z =
// 0.089159, from x = 0 to 0.425; the forearm's y = 0.13585 - 0.1197 =
// 0.01615, to x = 0.81725; beyond it wrist 1 (1.219 kg) on its axis, wrist
// 2 (1.219 kg) 0.093 m to +y, wrist 3 (0.1879 kg) there and 0.09465 m
// down, the EECP (the payload) 0.0823 + 0.05 m further to +y. Each link's
// URDF mass spreads along it (8.393 kg, 2.275 kg). Gravity -z bends both
// links about y (EI_y = E (h b^3 - h_i b_i^3) / 12, b the side along z):
// the moment at a station x is sum m g (x_i - x) + q (L - x)^2 / 2, read as
// g2 - g4 = M b / (E I_y) (tension on top). The masses off the axis twist
// each tube by T = -g sum m (y_i - y_axis), which Bredt's shear flow
// T / (2 A_m) puts on the rosettes as gamma = T / (2 A_m t G), and turns
// its tip by T L / (G J), J = 4 A_m^2 t / p_m. To first order the EECP
// moves by each tip's d + r x (p_eecp - p_tip).
TEST_F(ArmTest, UrStyleArmBendsAndTwistsAsItsUrdfMassesSayByHand) {
  const double E = 69.0e9, G = 26.0e9, g = 9.81, P = 2;
  // The URDF writes pi/2 as 1.570796325, 1.8e-9 rad short: the links are
  // that far off horizontal, which moves the strains by parts in 1e10.
  const double kRel = 1e-8;
  struct Mass {
    double m, x, y, z;
  };
  const double xw = 0.425 + 0.39225, zw = 0.089159, zw3 = zw - 0.09465;
  const std::vector<Mass> wrist = {{1.219, xw, 0.01615, zw},
                                   {1.219, xw, 0.01615 + 0.093, zw},
                                   {0.1879, xw, 0.01615 + 0.093, zw3},
                                   {P, xw, 0.01615 + 0.093 + 0.0823 + 0.05, zw3}};
  struct Link {
    std::string name;
    double x0, L, y_axis, kg, h, b, t;
    std::vector<Mass> beyond;
    double stations[3];
  };
  std::vector<Mass> beyond_upper = wrist;
  beyond_upper.push_back({2.275, 0.425 + 0.39225 / 2, 0.01615, zw});
  const Link links[] = {{"upper", 0, 0.425, 0.13585, 8.393, 0.030, 0.050, 0.002, beyond_upper, {0.06, 0.20, 0.34}},
                        {"fore", 0.425, 0.39225, 0.01615, 2.275, 0.025, 0.040, 0.002, wrist, {0.05, 0.18, 0.31}}};
  const std::string scan = (dir_ / "scan.csv").string(), est = (dir_ / "est.csv").string();
  std::string out;
  ASSERT_EQ(cli({"run", (kConfigs / "ur_style_arm.yaml").string(), "--set",
                 "nodes.acquire={plugin: sim_arm, rate_hz: max, payload: 2}", "--set",
                 "nodes.scan={plugin: csv, input: acquire, format: scan, path: " + scan + "}", "--set",
                 "nodes.csv.path=" + est, "--set",
                 "nodes.csv.extra=[true_upper_w, true_upper_ty, true_upper_tx, true_fore_w, true_fore_tx, true_dx, "
                 "true_dy, true_dz]",
                 "--scans", "10"},
                &out),
            0)
      << out;
  const sf::test::Table sc = sf::test::read_table(scan), t = sf::test::read_table(est);
  double eecp[3] = {0, 0, 0}, turn2 = 0;
  const double pe[3] = {xw, 0.01615 + 0.093 + 0.0823 + 0.05, zw3};
  for (const Link& l : links) {
    const double hi = l.h - 2 * l.t, bi = l.b - 2 * l.t;
    const double EI = E * (l.h * l.b * l.b * l.b - hi * bi * bi * bi) / 12, q = l.kg / l.L * g;
    double F = 0, M = 0, T = 0;  // at the tip, from everything beyond it
    for (const Mass& m : l.beyond) {
      F += m.m * g;
      M += m.m * g * (m.x - (l.x0 + l.L));
      T -= m.m * g * (m.y - l.y_axis);
    }
    for (int k = 0; k < 3; ++k) {
      const double a = l.L - l.stations[k], moment = M + F * a + q * a * a / 2;
      const std::string set = l.name + "_s" + std::to_string(k + 1);
      const double read = sc.at(0, set + "_g2") - sc.at(0, set + "_g4");
      EXPECT_NEAR(read, moment * l.b / EI, kRel * moment * l.b / EI) << set;
      EXPECT_GT(read, 1e-5) << set << ": tension on top, a strain worth reading";
    }
    const double am = (l.h - l.t) * (l.b - l.t), pm = 2 * ((l.h - l.t) + (l.b - l.t)), J = 4 * am * am * l.t / pm;
    const auto gam = [&](const char* face) {
      const std::string r = l.name + "_" + face + "_e";
      return 2 * sc.at(0, r + "45") - (sc.at(0, r + "0") + sc.at(0, r + "90"));
    };
    EXPECT_NEAR((gam("rp") - gam("rn")) / 2, T / (2 * am * l.t * G), kRel * std::abs(T / (2 * am * l.t * G)));
    const double w = -(F * l.L * l.L * l.L / 3 + M * l.L * l.L / 2 + q * l.L * l.L * l.L * l.L / 8) / EI;
    const double ty = (F * l.L * l.L / 2 + M * l.L + q * l.L * l.L * l.L / 6) / EI, tx = T * l.L / (G * J);
    EXPECT_NEAR(t.at(0, "true_" + l.name + "_w"), w, kRel * std::abs(w)) << l.name;
    EXPECT_NEAR(t.at(0, "true_" + l.name + "_tx"), tx, kRel * std::abs(tx)) << l.name;
    // d + r x (p_eecp - p_tip), d = (0, 0, w), r = (tx, ty, 0).
    const double rel[3] = {pe[0] - (l.x0 + l.L), pe[1] - l.y_axis, pe[2] - zw};
    eecp[0] += ty * rel[2];
    eecp[1] += -tx * rel[2];
    eecp[2] += w + tx * rel[1] - ty * rel[0];
    turn2 += tx * tx + ty * ty;
  }
  // The simulator composes the tips' turns exactly: the same to first
  // order, within |r|^2 times the reach.
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(t.at(0, std::string("true_d") + "xyz"[c]), eecp[c], turn2 * 1.0) << "xyz"[c];
  EXPECT_GT(std::abs(eecp[2]), 1e-3);  // 2.4 mm down
  // The estimate from the gages is the simulator's truth (the loads'
  // moments are quadratic along each link: the Lagrange fit's exact).
  for (const char* c : {"dx", "dy", "dz"})
    EXPECT_NEAR(t.at(0, c), t.at(0, std::string("true_") + c), 1e-9 * std::abs(eecp[2])) << c;
}

// The bench arm of solid bars (robots/bench_solid_arm.urdf) at zero joint
// angles reaches out along the base's -y; its beams run along their links'
// -y, their +z faces up. By hand from the URDF: bar 1 (0.5 m, its URDF
// 0.9 kg along it) carries at its tip bar 2 (0.4 m of a 10 x 25 mm bar,
// 2700 kg/m^3: 0.27 kg, its centre 0.2 m beyond), the hand (1.2 kg, 0.45 m
// beyond) and the payload at the EECP (0.5 m beyond); bar 2 carries the
// hand 0.05 m and the payload 0.1 m beyond its tip. Gravity bends each
// about its beam's y (EI_y = E y z^3 / 12, z the deep side): at a station
// x the moment is sum m g (beyond + L - x) + q (L - x)^2 / 2, read as g2 -
// g4 = M z / (E I_y); to first order the EECP drops by each tip's w plus
// its slope times the reach beyond it.
TEST_F(ArmTest, BenchArmOfSolidBarsSagsAsItsUrdfMassesSayByHand) {
  const double E = 69.0e9, g = 9.81, P = 1.5, rho = 2700;
  struct Load {
    double m, beyond;  // kg, m beyond the tip along the beam
  };
  struct Bar {
    std::string name;
    double L, kg_per_m, y, z, reach;  // reach: from its tip to the EECP
    std::vector<Load> loads;
    double stations[3];
  };
  const double q2 = rho * 0.010 * 0.025;
  const Bar bars[] = {
      {"bar_1", 0.5, 0.9 / 0.5, 0.012, 0.030, 0.5, {{q2 * 0.4, 0.2}, {1.2, 0.45}, {P, 0.5}}, {0.08, 0.25, 0.42}},
      {"bar_2", 0.4, q2, 0.010, 0.025, 0.1, {{1.2, 0.05}, {P, 0.1}}, {0.06, 0.20, 0.34}}};
  const std::string scan = (dir_ / "scan.csv").string(), est = (dir_ / "est.csv").string();
  std::string out;
  ASSERT_EQ(
      cli({"run", (kConfigs / "bench_solid_arm.yaml").string(), "--set",
           "nodes.acquire={plugin: sim_arm, rate_hz: max, payload: 1.5}", "--set",
           "nodes.scan={plugin: csv, input: acquire, format: scan, path: " + scan + "}", "--set",
           "nodes.csv.path=" + est, "--set", "nodes.csv.extra=[true_bar_1_w, true_bar_2_w, true_dz]", "--scans", "10"},
          &out),
      0)
      << out;
  const sf::test::Table sc = sf::test::read_table(scan), t = sf::test::read_table(est);
  double dz = 0, turn2 = 0;
  for (const Bar& b : bars) {
    const double EI = E * b.y * b.z * b.z * b.z / 12, q = b.kg_per_m * g;
    double F = 0, M = 0;
    for (const Load& l : b.loads) F += l.m * g, M += l.m * g * l.beyond;
    for (int k = 0; k < 3; ++k) {
      const double a = b.L - b.stations[k], moment = M + F * a + q * a * a / 2;
      const std::string set = b.name + "_s" + std::to_string(k + 1);
      EXPECT_NEAR(sc.at(0, set + "_g2") - sc.at(0, set + "_g4"), moment * b.z / EI, 1e-12 * moment * b.z / EI) << set;
    }
    const double w = -(F * b.L * b.L * b.L / 3 + M * b.L * b.L / 2 + q * b.L * b.L * b.L * b.L / 8) / EI;
    const double slope = -(F * b.L * b.L / 2 + M * b.L + q * b.L * b.L * b.L / 6) / EI;
    EXPECT_NEAR(t.at(0, "true_" + b.name + "_w"), w, 1e-12 * std::abs(w)) << b.name;
    dz += w + slope * b.reach;
    turn2 += slope * slope;
  }
  EXPECT_NEAR(t.at(0, "true_dz"), dz, turn2 * 1.0);
  EXPECT_GT(std::abs(dz), 3e-3);
  EXPECT_NEAR(t.at(0, "dz"), t.at(0, "true_dz"), 1e-9 * std::abs(dz));
}

// The two arms written the way published URDFs are, through their own
// graphs (bent poses, payloads held off the gripper's centre, no length,
// axis or torsion_depth in either sidecar): the estimate is the truth to
// a millionth of the deflection. On a rectangular tube the twist's lever
// is Bredt's, 2 (h - t)(b - t) / ((h - t) + (b - t)); the paper's h in
// its place is off by percents.
TEST_F(ArmTest, ArmsWrittenAsPublishedUrdfsEstimateTheirTruth) {
  const auto worst = [&](const std::string& graph, const std::vector<std::string>& sets) {
    const std::string csv = (dir_ / "est.csv").string();
    std::vector<std::string> args = {"run",     graph,
                                     "--set",   "nodes.acquire.rate_hz=max",
                                     "--set",   "nodes.acquire.signal_rate_hz=1000",
                                     "--set",   "nodes.csv.path=" + csv,
                                     "--set",   "nodes.csv.extra=[true_x, true_y, true_z, true_dx, true_dy, true_dz]",
                                     "--scans", "2000"};
    for (const auto& s : sets) args.insert(args.end(), {"--set", s});
    std::string out;
    EXPECT_EQ(cli(args, &out), 0) << out;
    const sf::test::Table t = sf::test::read_table(csv);
    EXPECT_EQ(t.rows.size(), 2000u);
    double err = 0, defl = 0, lo = 1e9, hi = -1e9;
    for (size_t r = 0; r < t.rows.size(); ++r) {
      double e2 = 0, d2 = 0;
      for (const char* c : {"x", "y", "z"}) {
        const double e = t.at(r, c) - t.at(r, std::string("true_") + c), d = t.at(r, std::string("true_d") + c);
        e2 += e * e, d2 += d * d;
      }
      err = std::max(err, std::sqrt(e2)), defl = std::max(defl, std::sqrt(d2));
      lo = std::min(lo, t.at(r, "x")), hi = std::max(hi, t.at(r, "x"));
    }
    EXPECT_GT(hi - lo, 0.05) << graph << ": the poses differ";
    EXPECT_GT(defl, 1e-3) << graph;
    return err / defl;
  };
  for (const char* arm : {"ur_style_arm.yaml", "bench_solid_arm.yaml"})
    EXPECT_LT(worst((kConfigs / arm).string(), {}), 1e-6) << arm;
  // The planar arm's links as 40 x 30 x 3 mm tubes, the elbow bent, 2 kg
  // held 5 cm to the side of the gripper.
  const std::string robot = (dir_ / "tube.yaml").string();
  fs::copy_file(kConfigs / "robots" / "planar_two_link.urdf", dir_ / "planar_two_link.urdf");
  std::string text = sf::test::read_file((kConfigs / "robots" / "planar_two_link.yaml").string());
  for (const char* from : {"{y: 0.030, z: 0.012}", "{y: 0.025, z: 0.010}"})
    text.replace(text.find(from), std::string(from).size(), "{y: 0.040, z: 0.030, wall: 0.003}");
  std::ofstream(robot) << text;
  const std::vector<std::string> bent = {
      "robot=" + robot, "nodes.acquire.motion=poses", "nodes.acquire.pose_time=0.5",
      "nodes.acquire.poses=[\"0 -0.7 2\", \"0.5 1.0 2\", \"-0.3 0.4 2\", \"1.0 -1.2 2\"]",
      "nodes.acquire.payload_offset=[0, 0.05, 0]"};
  EXPECT_LT(worst((kConfigs / "planar_two_link.yaml").string(), bent), 1e-6);
  std::ofstream(robot) << std::string(text).replace(text.find("wall: 0.003}"), 12,
                                                    "wall: 0.003, torsion_depth: 0.040}");
  EXPECT_GT(worst((kConfigs / "planar_two_link.yaml").string(), bent), 0.01) << "the paper's h as the lever";
}

TEST_F(ArmTest, SimArmRefusesWhatMeansNothing) {
  const std::string graph = (kConfigs / "planar_two_link.yaml").string();
  struct Case {
    std::string set, key, why;
  };
  const std::vector<Case> cases = {
      {"nodes.acquire.joints={wrist: 0.1}", "nodes.acquire.joints.wrist", "not a moving joint of the robot"},
      {"nodes.acquire.joints={elbow: nan}", "nodes.acquire.joints.elbow", "expected a number (rad or m), found 'nan'"},
      {"nodes.acquire.gravity=[0, 0]", "nodes.acquire.gravity", "expected three numbers [x, y, z], found 2"},
      {"nodes.acquire.gravity=[0, 0, 1e9]", "nodes.acquire.gravity", "a finite number of at most 1000, found '1e9'"},
      {"nodes.acquire.payload_offset=[a, 0, 0]", "nodes.acquire.payload_offset", "a finite number of at most 1000"},
      {"nodes.acquire.poses=['0.1']", "nodes.acquire.poses.0", "expected 2 joint values (then a payload), found '0.1'"},
      {"nodes.acquire.poses=['0.1 0.2 -3']", "nodes.acquire.poses.0", "a payload is a mass >= 0 kg"},
      {"nodes.acquire.poses=['0.1 x']", "nodes.acquire.poses.0", "'x' is not a number"},
      {"nodes.acquire.poses=['0.1 2e3']", "nodes.acquire.poses.0", "a value out of range: '0.1 2e3'"},
      {"nodes.acquire.motion=poses", "poses", "motion: poses needs at least one pose"},
      {"nodes.acquire.swing={wrist: 1}", "nodes.acquire.swing.wrist", "not a moving joint of the robot"},
      {"nodes.acquire.swing={elbow: x}", "nodes.acquire.swing.elbow", "expected a number (rad or m), found 'x'"},
      {"nodes.acquire.ring=0.001", "nodes.acquire.ring", "motion: moves or poses"},
      {"nodes.acquire.gage_gain={upper_s9_g1: 1.1}", "nodes.acquire.gage_gain.upper_s9_g1",
       "'upper_s9_g1' is not a strain channel of the robot (upper_s1_g1 ... fore_rn_e90)"},
      {"nodes.acquire.gage_gain={upper_s1_g1: 3}", "nodes.acquire.gage_gain.upper_s1_g1", "between 0.5 and 2"},
      {"nodes.acquire.station_x={upper_s4: 0.3}", "nodes.acquire.station_x.upper_s4",
       "'upper_s4' is no gage set or rosette of the robot"},
      {"nodes.acquire.station_x={fore_r: 0.9}", "nodes.acquire.station_x.fore_r", "must lie on the link"},
      {"nodes.rbme.actuators=true", "nodes.rbme.actuators", "true needs actuators in the robot file"},
      {"nodes.g={plugin: global, input: rbme, pitch: 9}", "nodes.g.pitch", "9"},
      // The URDF's limits (shoulder +-2.9, elbow +-2.6 rad).
      {"nodes.acquire.joints={elbow: 2.7}", "nodes.acquire.joints.elbow",
       "joint 'elbow' would reach 2.7, outside its URDF limits -2.6 .. 2.6"},
      {"nodes.acquire.amplitude=3", "nodes.acquire.amplitude",
       "joint 'shoulder' would reach 3, outside its URDF limits -2.9 .. 2.9"},
      {"nodes.acquire={plugin: sim_arm, motion: poses, poses: ['0 0', '0 -2.65']}", "nodes.acquire.poses.1",
       "joint 'elbow' would reach -2.65"},
  };
  for (const auto& c : cases) {
    std::string out;
    EXPECT_EQ(cli({"validate", graph, "--set", c.set}, &out), 2) << c.set << "\n" << out;
    EXPECT_NE(out.find(c.key + ": "), std::string::npos) << c.set << "\n" << out;
    EXPECT_NE(out.find(c.why), std::string::npos) << c.set << "\n" << out;
  }
}

// A scan whose joint reads outside its URDF limits carries flag 16
// (docs/model.md section 6.1): the planar arm's swing recorded, then
// replayed against the same arm with the elbow's limits narrowed to
// +-0.3 rad.
TEST_F(ArmTest, AJointOutsideItsLimitsFlagsTheScan) {
  const std::string scan = (dir_ / "scan.csv").string(), est = (dir_ / "est.csv").string();
  std::string out;
  ASSERT_EQ(cli({"run", (kConfigs / "planar_two_link.yaml").string(), "--set", "nodes.acquire.rate_hz=max", "--set",
                 "nodes.acquire.signal_rate_hz=1000", "--set",
                 "nodes.scan={plugin: csv, input: acquire, format: scan, path: " + scan + "}", "--set",
                 "nodes.csv.path=" + (dir_ / "first.csv").string(), "--scans", "4000"},
                &out),
            0)
      << out;
  std::string urdf = sf::test::read_file((kConfigs / "robots" / "planar_two_link.urdf").string());
  const std::string wide = "<limit lower=\"-2.6\" upper=\"2.6\"";
  urdf.replace(urdf.find(wide), wide.size(), "<limit lower=\"-0.3\" upper=\"0.3\"");
  std::ofstream(dir_ / "planar_two_link.urdf") << urdf;
  fs::copy_file(kConfigs / "robots" / "planar_two_link.yaml", dir_ / "narrow.yaml");
  ASSERT_EQ(
      cli({"run", (kConfigs / "planar_two_link.yaml").string(), "--set", "robot=" + (dir_ / "narrow.yaml").string(),
           "--set", "nodes.acquire={plugin: replay, path: " + scan + ", progress: false}", "--set",
           "nodes.csv.path=" + est, "--set", "nodes.csv.extra=[elbow]"},
          &out),
      0)
      << out;
  const sf::test::Table t = sf::test::read_table(est);
  ASSERT_EQ(t.rows.size(), 4000u);
  size_t outside = 0;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const bool beyond = std::abs(t.at(r, "elbow")) > 0.3;
    outside += beyond;
    EXPECT_EQ(static_cast<uint32_t>(t.at(r, "flags")) & 16u, beyond ? 16u : 0u) << "scan " << r;
  }
  EXPECT_GT(outside, 100u);
  EXPECT_LT(outside, 3900u);
}

// ros2_joints takes one JointState name per moving joint of the robot:
// by default the URDF's; a list of another length, an empty name or
// nothing to replace is refused by validate at the key.
TEST_F(ArmTest, JointStateNamesFollowTheRobot) {
  const std::string graph = (kConfigs / "planar_two_link.yaml").string();
  const std::string node = "nodes.js={plugin: ros2_joints, input: acquire, domain: 7";
  std::string out;
  EXPECT_EQ(cli({"validate", graph, "--set", node + "}", "--set", "nodes.shape.input=js"}, &out), 0) << out;
  const std::vector<std::pair<std::string, std::string>> bad = {
      {", names: [a, b, c]}", "expected 2 names (shoulder, elbow), found 3"},
      {", names: [a, '']}", "an empty joint name"},
      {", names: ['-', '-']}", "every joint is '-': nothing to replace"},
  };
  for (const auto& [names, why] : bad) {
    EXPECT_EQ(cli({"validate", graph, "--set", node + names, "--set", "nodes.shape.input=js"}, &out), 2) << names;
    EXPECT_NE(out.find("nodes.js.names: "), std::string::npos) << names << "\n" << out;
    EXPECT_NE(out.find(why), std::string::npos) << names << "\n" << out;
  }
}

}  // namespace
