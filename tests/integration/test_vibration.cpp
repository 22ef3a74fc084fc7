// SPDX-License-Identifier: Apache-2.0
// A link ringing in its first two modes after point-to-point moves (the
// sim's `moves` motion): the paper's quadratic fit misses part of the
// vibration, the modal estimator follows it, both against the sim's truth.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "tests/support/test_support.hpp"

namespace {

struct Series {
  std::vector<double> est, truth;
};

Series read_series(const std::string& csv, const std::string& col, const std::string& truth_col) {
  Series s;
  std::stringstream ss(sf::test::read_file(csv));
  std::string line;
  std::getline(ss, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');) header.push_back(h);
  const size_t a = std::find(header.begin(), header.end(), col) - header.begin();
  const size_t b = std::find(header.begin(), header.end(), truth_col) - header.begin();
  while (std::getline(ss, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) v.push_back(std::stod(x));
    s.est.push_back(v.at(a));
    s.truth.push_back(v.at(b));
  }
  return s;
}

class Vibration : public sf::test::TempDirTest {};

TEST_F(Vibration, ModalFollowsTwoModeRingingWhereLagrangeIsOffByPercents) {
  const double ring = 2e-3;
  const std::string lag = (dir_ / "lag.csv").string(), mod = (dir_ / "modal.csv").string(),
                    g = (dir_ / "g.yaml").string();
  std::ofstream(g) << "robot: " << sf::test::kRobot << "\nnodes:\n"
                   << "  acquire: {plugin: sim, rate_hz: 5000, motion: moves, amplitude: 0.2, move_period: 0.6,"
                      " move_time: 0.2, ring: "
                   << ring << ", ring_ratio: 0.3, damping: 0.01}\n"
                   << "  filter: {plugin: condition, input: acquire}\n"
                   << "  lag: {plugin: lagrange, input: filter}\n"
                   << "  lag_csv: {plugin: csv, input: lag, format: scan, path: " << lag << "}\n"
                   << "  modal: {plugin: modal, input: filter}\n"
                   << "  modal_csv: {plugin: csv, input: modal, format: scan, path: " << mod << "}\n";
  const std::string log = (dir_ / "run.log").string();
  ASSERT_EQ(sf::test::wait_exit(sf::test::spawn(STRAINFLOW_CLI, {"run", g, "--scans", "6000", "--quiet"}, log)), 0)
      << sf::test::read_file(log);
  // The largest error over the run, against the vibration's amplitude (the
  // ring at the end of each move, when both modes are at full amplitude).
  auto max_error = [&](const std::string& csv) {
    const Series s = read_series(csv, "l2_v", "true_l2_v");
    double e = 0;
    for (size_t i = 0; i < s.est.size(); ++i) e = std::max(e, std::abs(s.est[i] - s.truth[i]));
    return e;
  };
  const double e_lag = max_error(lag), e_modal = max_error(mod);
  std::printf(
      "link 2 tip deflection, ringing %.0e m after moves: worst error lagrange %.3g m (%.2f%% of the ring),"
      " modal %.3g m (%.3f%%)\n",
      ring, e_lag, 100 * e_lag / ring, e_modal, 100 * e_modal / ring);
  EXPECT_GT(e_lag, 0.01 * ring);     // the paper's fit: percents of the vibration
  EXPECT_LT(e_modal, 0.005 * ring);  // the target for modal: under 0.5%
}

// Any arm: sim_arm's planar two-link arm rings after each pose change. Its
// upper link (robots/planar_two_link.yaml: 0.60 m of 6061 bar, 30 mm deep
// in the arm's plane, 12 mm wide, E 69 GPa, 2700 kg/m^3) by hand: the
// clamped-free modes' omega_r = (beta_r L)^2 sqrt(EI / (rho A)) / L^2 with
// I = b h^3 / 12, about 68 Hz and 426 Hz. The ringing the truth carries,
// less the same run without it, is the two damped modes; then as on the
// paper's arm, lagrange misses percents of it and modal follows it.
TEST_F(Vibration, AnyArmRingsAtItsLinksOwnModesAndModalFollows) {
  const double ring = 2e-3, ratio = 0.3, zeta = 0.01, pose_time = 0.6, rate = 5000;
  const std::string robot = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/planar_two_link.yaml";
  auto run = [&](const std::string& name, double r) {
    const std::string g = (dir_ / (name + ".yaml")).string();
    std::ofstream(g) << "robot: " << robot << "\nnodes:\n"
                     << "  acquire: {plugin: sim_arm, rate_hz: " << rate << ", motion: poses, pose_time: " << pose_time
                     << ", poses: ['0.3 -0.5 2', '-0.2 0.6 4'], ring: " << r << ", ring_ratio: " << ratio
                     << ", damping: " << zeta << "}\n"
                     << "  lag: {plugin: lagrange, input: acquire}\n"
                     << "  lag_csv: {plugin: csv, input: lag, format: scan, path: "
                     << (dir_ / (name + "_lag.csv")).string() << "}\n"
                     << "  modal: {plugin: modal, input: acquire}\n"
                     << "  modal_csv: {plugin: csv, input: modal, format: scan, path: "
                     << (dir_ / (name + "_modal.csv")).string() << "}\n";
    const std::string log = (dir_ / (name + ".log")).string();
    EXPECT_EQ(sf::test::wait_exit(sf::test::spawn(STRAINFLOW_CLI, {"run", g, "--scans", "6000", "--quiet"}, log)), 0)
        << sf::test::read_file(log);
  };
  run("still", 0);
  run("ring", ring);
  const Series still = read_series((dir_ / "still_lag.csv").string(), "upper_v", "true_upper_v");
  const Series rings = read_series((dir_ / "ring_lag.csv").string(), "upper_v", "true_upper_v");
  ASSERT_EQ(still.truth.size(), rings.truth.size());
  const double E = 69.0e9, rho = 2700, b = 0.012, h = 0.030, L = 0.60;
  const double ea = std::sqrt(E * (b * h * h * h / 12) / (rho * b * h)) / (L * L);
  const double beta[2] = {1.875104068711961, 4.694091132974175};
  double worst = 0;
  for (size_t i = 0; i < rings.truth.size(); ++i) {
    const double tau = std::fmod(static_cast<double>(i) / rate, pose_time);
    double want = 0;
    for (int r = 0; r < 2; ++r) {
      const double w = beta[r] * beta[r] * ea;
      want += ring * (r ? ratio : 1.0) * std::exp(-zeta * w * tau) * std::cos(w * std::sqrt(1 - zeta * zeta) * tau);
    }
    worst = std::max(worst, std::abs(rings.truth[i] - still.truth[i] - want));
  }
  EXPECT_LT(worst, 1e-12 + 1e-9 * ring) << "the truth's ringing is not the two modes of the upper link";
  auto max_error = [&](const std::string& csv) {
    const Series s = read_series(csv, "upper_v", "true_upper_v");
    double e = 0;
    for (size_t i = 0; i < s.est.size(); ++i) e = std::max(e, std::abs(s.est[i] - s.truth[i]));
    return e;
  };
  const double e_lag = max_error((dir_ / "ring_lag.csv").string()),
               e_modal = max_error((dir_ / "ring_modal.csv").string());
  std::printf(
      "planar arm's upper link ringing at %.1f and %.1f Hz (by hand), %.0e m: worst error lagrange %.3g m (%.2f%%),"
      " modal %.3g m (%.3f%%); truth's modes to %.2g m\n",
      beta[0] * beta[0] * ea / (2 * M_PI), beta[1] * beta[1] * ea / (2 * M_PI), ring, e_lag, 100 * e_lag / ring,
      e_modal, 100 * e_modal / ring, worst);
  EXPECT_GT(e_lag, 0.01 * ring);
  EXPECT_LT(e_modal, 0.005 * ring);
}

}  // namespace
