// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate's pieces below the command: the poses read from the
// references and the recording (calibrate_input.cpp), the parameters and
// the fit (calibrate_fit.cpp). calibrate_model.hpp is the model they fit.
#pragma once

#include <Eigen/Dense>
#include <set>
#include <string>
#include <vector>

#include "calibrate_model.hpp"

namespace sf::calib {

// Each pose of the references (CSV) with its mean readings over its range
// of the recording. Throws ConfigError naming the file, line and column.
std::vector<Pose> read_calibration_poses(const std::string& references, const std::string& recording,
                                         const sf_robot& robot, bool quiet);

// Each group's prior standard deviation where nothing better is known:
// the drawing's and the data sheets' tolerances (--tolerance sets them).
struct Tolerances {
  double gain = 0.05;         // a gage factor and a board's gain, uncalibrated
  double offset = 5e-5;       // a bridge's zero, m/m
  double station = 5e-3;      // where a gage set was bonded, m
  double lever_arm = 5e-3;    // the torsion lever arm, m
  double encoder = 0.01;      // a joint encoder's zero, rad (m for a prismatic joint: a tenth of it)
  double zero_floor = 1e-7;   // what a zero recording leaves unknown of an offset beyond its noise (drift), m/m
  double gage_factor = 0.01;  // what a shunt calibration leaves unknown of a gain: the gage factor's tolerance
  double zero_axial = 5e-6;   // the axial strain of the arm's own weight at the zero pose, m/m
};

// The parameters of the chosen groups, at their nominal values, each with
// its prior (nominal +- the group's tolerance).
std::vector<Param> make_params(const sf_robot& robot, const std::set<Group>& fit, const Tolerances& tol);
std::string param_label(const Param& q);
// What would determine a parameter the poses leave open (calibrate_fit.cpp).
std::string advice(const Param& q, bool has_strain_ref, double effect_mm, double sigma_mm, const std::string& with);

// A zero recording: the arm held where its links carry no bending, each
// strain channel's mean reading (its offset) and that mean's standard error.
struct Zero {
  std::string path;
  size_t scans = 0;
  std::vector<double> mean, se;  // all_strains(robot) order, m/m
  std::vector<double> q;         // the joints' mean readings (the channelled joints', chain order)
};
// `what`: "zero" or "shunt" (read alike), for its messages.
Zero read_zero(const std::string& path, const sf_robot& robot, bool quiet, const char* what);
// The offsets' priors from it: its mean +- its standard error and the
// floor, less the axial strain of the arm's weight at each station (new
// kZeroAxial parameters: the strain the URDF's masses give there in the
// zero pose, sim_arm's statics, +- axial; a set's four gages read it
// alike, a rosette's elements 1, (1 - nu) / 2 and -nu times it; the
// estimators do not see it, reference strains do).
void apply_zero(std::vector<Param>& params, const Zero& z, double floor, double axial, const sf_robot& robot);
// A shunt recording at the zero pose, a shunt across every gage standing
// for `strain`: each channel's gain as the shunt sees it, (shunt - zero) /
// strain; the gains' priors its reciprocal, +- its standard error and the
// gage factor's tolerance (what no shunt sees). `names`: the strain
// channels. Refuses (ConfigError) a step no channel's gain explains.
void apply_shunt(std::vector<Param>& params, const Zero& zero, const Zero& shunt, double strain, double gage_factor,
                 const std::vector<std::string>& names);

struct Problem {
  const Model* model;
  const std::vector<Pose>* poses;
  std::vector<Param> all;    // every parameter of the chosen groups
  std::vector<int> free;     // indices into all that the solver moves
  std::vector<int> use;      // poses in the fit
  std::vector<double> base;  // every parameter's value when not free

  std::vector<double> values(const Eigen::VectorXd& z) const;
  // The poses' residuals, then each free parameter's against its prior.
  void residuals(const Eigen::VectorXd& z, std::vector<double>& r) const;
  size_t count() const;
  Eigen::VectorXd at_prior() const;  // z of every free parameter's prior
  // The priors' residuals are prior_rows() z - at_prior(): the identity but
  // for an offset from a zero recording, which takes its station's axial
  // strain too.
  Eigen::MatrixXd prior_rows() const;
};

struct FitResult {
  Eigen::VectorXd z;
  int status = 0, iterations = 0;
  double cost = 0;  // sum of squared normalized residuals, the priors' included
  size_t m = 0;     // residuals, the priors' included
};

// Levenberg-Marquardt from z0 (in units of each parameter's scale).
FitResult solve(const Problem& p, Eigen::VectorXd z0);
Eigen::MatrixXd jacobian(const Problem& p, const Eigen::VectorXd& z);
// Covariance of z, (J^T J)^-1 (the priors' rows keep it regular).
Eigen::MatrixXd covariance(const Eigen::MatrixXd& j);

// A parameter the poses leave near its prior: its posterior standard error
// above 0.9 of its prior's. j: the Jacobian the covariance came from.
struct Uninformed {
  int param;
  double se;         // its posterior standard error
  std::string with;  // the parameters whose effect at these poses is nearly its own
};
std::vector<Uninformed> uninformed(const Problem& p, const Eigen::MatrixXd& cov, const Eigen::MatrixXd& j);

// Each used pose's EECP (or deflection, where the references give that)
// against the free parameters, m per unit of z, at values v.
std::vector<Eigen::MatrixXd> eecp_jacobians(const Problem& p, const std::vector<double>& v);

}  // namespace sf::calib
