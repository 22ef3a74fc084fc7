// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate's parameters and fit: Levenberg-Marquardt (Eigen's
// unsupported module, a port of MINPACK's lmder), the covariance through
// the SVD, and the parameters the poses cannot determine, held.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <unsupported/Eigen/NonLinearOptimization>
#include <utility>
#include <vector>

#include <strainflow/channel_roles.hpp>

#include "calibrate_fit.hpp"
#include "robot.hpp"

namespace sf::calib {

std::vector<Param> make_params(const sf_robot& robot, const std::set<Group>& fit) {
  std::vector<Param> p;
  const std::vector<std::string> strains = channels::all_strains(robot);
  if (fit.count(Group::kGain))
    for (size_t c = 0; c < strains.size(); ++c) p.push_back({strains[c], Group::kGain, 1.0, 0.01, int(c), 0.02, ""});
  if (fit.count(Group::kOffset))
    for (size_t c = 0; c < strains.size(); ++c)
      p.push_back({strains[c], Group::kOffset, 0.0, 1e-5, int(c), 2e-4, "m/m"});
  for (int l = 0; l < channels::flexible_count(robot); ++l) {
    const sf_link_geometry& g = channels::link_geometry(robot, l);
    const std::string ln = sf_robot_flexible(&robot, static_cast<uint32_t>(l))->link;
    if (fit.count(Group::kStation))
      for (uint32_t j = 0; j < g.n_sets; ++j)
        p.push_back({ln + "_s" + std::to_string(j + 1), Group::kStation, g.gage_x[j], 1e-3,
                     l * SF_MAX_GAGE_SETS + int(j), 0.01, "m"});
    if (fit.count(Group::kLeverArm)) p.push_back({ln, Group::kLeverArm, g.torsion_depth, 1e-3, l, 0.005, "m"});
  }
  if (fit.count(Group::kEncoder)) {
    const std::vector<std::string> joints = joint_channels(robot);
    for (size_t j = 0; j < joints.size(); ++j)
      p.push_back({joints[j], Group::kEncoder, 0.0, 1e-3, int(j), 0.02,
                   channels::joint_unit(joints[j], &robot) == "m" ? "m" : "rad"});
  }
  return p;
}

std::string param_label(const Param& q) {
  switch (q.group) {
    case Group::kGain:
      return q.name + " gain";
    case Group::kOffset:
      return q.name + " offset";
    case Group::kStation:
      return q.name + " station";
    case Group::kLeverArm:
      return q.name + " torsion lever arm";
    case Group::kEncoder:
      return q.name + " encoder offset";
  }
  return q.name;
}

// What would determine a parameter the poses leave open, from what it does
// at these poses: `effect_mm`, the most a change of its limit moves any
// pose's EECP; `sigma_mm`, the references' stated uncertainty.
std::string advice(const Param& q, bool has_strain_ref, double effect_mm, double sigma_mm, const std::string& with) {
  char moves[160], sig[32];
  std::snprintf(moves, sizeof moves, "at these poses a change of %g %s moves the EECP by at most %.3g mm", q.limit,
                q.unit, effect_mm);
  std::snprintf(sig, sizeof sig, "%.3g", sigma_mm);
  if ((q.group == Group::kGain || q.group == Group::kOffset) && !has_strain_ref && effect_mm < sigma_mm)
    return std::string(moves) + ": a reference strain for " + q.name + " (a column '" + q.name +
           "' in the references) at poses that strain it by different amounts";
  if (effect_mm < 0.05 * sigma_mm)
    return std::string(moves) + ", far below the references' +-" + sig + " mm: no reference here sees it" +
           (q.group == Group::kLeverArm
                ? " (the twist of " + q.name +
                      " moves the EECP only as far as the end effector lies off that link's axis)"
                : std::string());
  if (!with.empty())
    return std::string(moves) + ", as some combination of " + with +
           " does: poses that load the link in other ways (other payloads and angles) would tell them apart";
  return std::string(moves) + ", against references of +-" + sig +
         " mm: heavier payloads (larger deflections), more precise references or more poses";
}

std::vector<double> Problem::values(const Eigen::VectorXd& z) const {
  std::vector<double> v = base;
  for (size_t k = 0; k < free.size(); ++k) v[free[k]] = all[free[k]].nominal + all[free[k]].scale * z[k];
  return v;
}

void Problem::residuals(const Eigen::VectorXd& z, std::vector<double>& r) const {
  r.clear();
  const std::vector<double> v = values(z);
  for (int i : use) model->residuals((*poses)[i], model->predict((*poses)[i], all, v), r);
}

size_t Problem::count() const {
  std::vector<double> r;
  residuals(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(free.size())), r);
  return r.size();
}

namespace {

// Eigen's LevenbergMarquardt functor: residuals and a central-difference
// Jacobian (the model is smooth; one unit of z is a plausible correction).
struct Functor {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  const Problem& p;
  int m;
  int inputs() const { return static_cast<int>(p.free.size()); }
  int values() const { return m; }
  int operator()(const Eigen::VectorXd& z, Eigen::VectorXd& f) const {
    std::vector<double> r;
    p.residuals(z, r);
    f = Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
    return 0;
  }
  int df(const Eigen::VectorXd& z, Eigen::MatrixXd& j) const {
    constexpr double h = 1e-3;
    j.resize(m, inputs());
    Eigen::VectorXd zp = z, fp(m), fm(m);
    for (int k = 0; k < inputs(); ++k) {
      zp[k] = z[k] + h;
      (*this)(zp, fp);
      zp[k] = z[k] - h;
      (*this)(zp, fm);
      zp[k] = z[k];
      j.col(k) = (fp - fm) / (2 * h);
    }
    return 0;
  }
};

}  // namespace

FitResult solve(const Problem& p, Eigen::VectorXd z0) {
  FitResult out;
  out.m = p.count();
  if (z0.size() == 0) {  // nothing free: the nominal values' cost
    std::vector<double> r;
    p.residuals(z0, r);
    for (double v : r) out.cost += v * v;
    return out;
  }
  Functor f{p, static_cast<int>(out.m)};
  Eigen::LevenbergMarquardt<Functor> lm(f);
  lm.parameters.xtol = 1e-12;
  lm.parameters.ftol = 1e-14;
  lm.parameters.maxfev = 400;
  out.status = lm.minimize(z0);
  out.iterations = static_cast<int>(lm.iter);
  out.z = z0;
  std::vector<double> r;
  p.residuals(z0, r);
  for (double v : r) out.cost += v * v;
  return out;
}

Eigen::MatrixXd jacobian(const Problem& p, const Eigen::VectorXd& z) {
  Functor f{p, static_cast<int>(p.count())};
  Eigen::MatrixXd j;
  f.df(z, j);
  return j;
}

Eigen::MatrixXd covariance(const Eigen::MatrixXd& j) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double floor = std::max(s.size() ? s[0] : 1.0, 1e-300) * 1e-12;
  Eigen::VectorXd inv(s.size());
  for (Eigen::Index k = 0; k < s.size(); ++k) inv[k] = 1 / std::pow(std::max(s[k], floor), 2);
  return svd.matrixV() * inv.asDiagonal() * svd.matrixV().transpose();
}

// Greedy: while some free parameter's standard error exceeds its limit,
// hold the worst at its nominal value. The rest are what the poses
// determine.
std::vector<Held> select_free(Problem& p) {
  std::vector<Held> held;
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(p.free.size()));
  const Eigen::MatrixXd j_all = jacobian(p, z0);
  std::vector<int> cols(p.free.size());
  for (size_t k = 0; k < cols.size(); ++k) cols[k] = static_cast<int>(k);
  while (!cols.empty()) {
    Eigen::MatrixXd j(j_all.rows(), static_cast<Eigen::Index>(cols.size()));
    for (size_t k = 0; k < cols.size(); ++k) j.col(static_cast<Eigen::Index>(k)) = j_all.col(cols[k]);
    const Eigen::MatrixXd cov = covariance(j);
    int worst = -1;
    double ratio = 1;
    for (size_t k = 0; k < cols.size(); ++k) {
      const Param& q = p.all[p.free[cols[k]]];
      const double r = std::sqrt(cov(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k))) * q.scale / q.limit;
      if (r > ratio) ratio = r, worst = static_cast<int>(k);
    }
    if (worst < 0) break;
    // Its partners: the parameters most correlated with it.
    const Eigen::Index w = worst;
    std::vector<std::pair<double, int>> corr;
    for (size_t k = 0; k < cols.size(); ++k) {
      if (static_cast<Eigen::Index>(k) == w) continue;
      const double c = cov(w, static_cast<Eigen::Index>(k)) /
                       std::sqrt(cov(w, w) * cov(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)));
      if (std::abs(c) > 0.9) corr.emplace_back(-std::abs(c), cols[k]);
    }
    std::sort(corr.begin(), corr.end());
    std::string with;
    for (size_t k = 0; k < corr.size() && k < 3; ++k)
      with += (k ? ", " : "") + param_label(p.all[p.free[corr[k].second]]);
    const Param& q = p.all[p.free[cols[worst]]];
    held.push_back({p.free[cols[worst]], std::sqrt(cov(w, w)) * q.scale, with});
    cols.erase(cols.begin() + worst);
  }
  std::vector<int> keep;
  for (int c : cols) keep.push_back(p.free[c]);
  p.free = keep;
  return held;
}

}  // namespace sf::calib
