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

// The parameters of the chosen groups, at their nominal values.
std::vector<Param> make_params(const sf_robot& robot, const std::set<Group>& fit);
std::string param_label(const Param& q);
// What would determine a parameter the poses leave open (calibrate_fit.cpp).
std::string advice(const Param& q, bool has_strain_ref, double effect_mm, double sigma_mm, const std::string& with);

struct Problem {
  const Model* model;
  const std::vector<Pose>* poses;
  std::vector<Param> all;    // every parameter of the chosen groups
  std::vector<int> free;     // indices into all that the solver moves
  std::vector<int> use;      // poses in the fit
  std::vector<double> base;  // every parameter's value when not free

  std::vector<double> values(const Eigen::VectorXd& z) const;
  void residuals(const Eigen::VectorXd& z, std::vector<double>& r) const;
  size_t count() const;
};

struct FitResult {
  Eigen::VectorXd z;
  int status = 0, iterations = 0;
  double cost = 0;  // sum of squared normalized residuals
  size_t m = 0;
};

// Levenberg-Marquardt from z0 (in units of each parameter's scale).
FitResult solve(const Problem& p, Eigen::VectorXd z0);
Eigen::MatrixXd jacobian(const Problem& p, const Eigen::VectorXd& z);
// Covariance of z, (J^T J)^-1 through the SVD, a singular direction's
// variance made huge rather than infinite.
Eigen::MatrixXd covariance(const Eigen::MatrixXd& j);

struct Held {
  int param;
  double se;         // what its standard error would have been
  std::string with;  // the parameters it is confounded with
};
// Holds what the poses do not determine (p.free shrinks); returns it.
std::vector<Held> select_free(Problem& p);

}  // namespace sf::calib
