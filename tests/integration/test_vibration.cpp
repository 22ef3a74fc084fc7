// SPDX-License-Identifier: Apache-2.0
// A link ringing in its first two modes after point-to-point moves (the
// sim's `moves` motion): the paper's quadratic fit misses part of the
// vibration, the modal estimator follows it, both against the sim's truth.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "test_support.hpp"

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

}  // namespace
