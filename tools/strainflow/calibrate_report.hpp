// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate's command pieces: its options, the inputs as read,
// the fit's outcome (cmd_calibrate.cpp fills them), and what it reports:
// the table, the parameters the poses leave near their priors, the
// predictions, the calibration file and the report's JSON
// (calibrate_report.cpp).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "calibrate_fit.hpp"
#include "model/src/robot_abi.hpp"

namespace sf::calib {

struct Args {
  std::string robot, recording, references, zero, shunt, out = "calibration.yaml", report_json, plot;
  double shunt_strain = std::numeric_limits<double>::quiet_NaN();
  std::set<Group> fit = {Group::kGain, Group::kOffset};
  std::string fit_text = "gains,offsets";
  Tolerances tol;
  size_t folds = 0;  // --cross-validate K; 0: leave one pose out
  bool exact = true, quiet = false;
};

// The inputs as they were read: the fit's, and the provenance's.
struct Inputs {
  std::shared_ptr<const RobotAbi> abi;  // owns what `robot` points into
  sf_robot robot{};
  std::string robot_text, rec_sha, ref_sha, zero_sha, shunt_sha;
  std::vector<Pose> poses;
  std::vector<Param> params;
  std::vector<bool> strain_ref;  // by strain channel: a pose gives a reference strain for it
};

struct PoseReport {
  std::string name;
  double before_mm, after_mm, cv_mm, deflection_mm, payload;
};

// What the covariance predicts for the EECP against the truth at poses like
// the fitted ones: the worst of the poses (those deflected at least a
// quarter of the most) as a fraction of its deflection, over draws of the
// parameters' error.
struct Spread {
  double median = 0, p90 = 0;
};

// The fit and what it says of itself.
struct Outcome {
  std::vector<Uninformed> open;  // what the poses leave near its prior
  FitResult fit;
  std::vector<double> fitted, se;  // by parameter
  Eigen::MatrixXd cov;             // of the free parameters, in z
  double chi2 = std::numeric_limits<double>::quiet_NaN();
  std::vector<PoseReport> report;
  double rms_before = std::numeric_limits<double>::quiet_NaN(), rms_after = rms_before, rms_cv = rms_before;
  double worst_cv_mm = 0, worst_cv_frac = 0;  // the cross-validation's worst pose
  double predicted = 0;                       // RMS held-out error against the references, mm
  Spread spread;                              // against the truth
  Spread with_zero;                           // the same had a zero recording given the offsets (no --zero)
  Spread with_shunt;                          // the same had a shunt calibration given the gains (no --shunt)
  Spread with_both;                           // the same with both (neither given)
  std::vector<Eigen::MatrixXd> jp;            // each used pose's EECP against z, at the fitted values
  std::vector<double> deflection_m;           // each used pose's deflection, as fitted
};

// The prediction's spread for covariance `cov` (z units) over the poses.
Spread predicted_spread(const Outcome& o, const Eigen::MatrixXd& cov);
// The covariance had the priors of some parameters been `sigma` (by
// parameter; NaN: as they are) instead.
Eigen::MatrixXd covariance_with(const Problem& p, const Eigen::MatrixXd& j, const std::vector<double>& sigma);

std::string num(double v);  // %.10g
void print_report(const Args& a, const Problem& p, const Outcome& o, const Inputs& in);
std::string calibration_yaml(const Args& a, const Inputs& in, const Outcome& o);
std::string report_json(const Args& a, const std::vector<Param>& params, const Outcome& o);

}  // namespace sf::calib
