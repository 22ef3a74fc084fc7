// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate's parameters and fit: Levenberg-Marquardt (Eigen's
// unsupported module, a port of MINPACK's lmder) over the poses' residuals
// and every parameter's prior, the covariance through the SVD, and the
// parameters the poses leave near their priors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <unsupported/Eigen/NonLinearOptimization>
#include <utility>
#include <vector>

#include <strainflow/channel_roles.hpp>

#include "calibrate_fit.hpp"
#include "model/src/robot.hpp"

namespace sf::calib {

std::vector<Param> make_params(const sf_robot& robot, const std::set<Group>& fit, const Tolerances& tol) {
  std::vector<Param> p;
  const char* drawing = "the drawing's tolerance";
  auto add = [&](std::string name, Group g, double nominal, double sigma, int index, const char* unit,
                 const char* source) {
    p.push_back({std::move(name), g, nominal, sigma, index, unit, nominal, sigma, source});
  };
  const std::vector<std::string> strains = channels::all_strains(robot);
  if (fit.count(Group::kGain))
    for (size_t c = 0; c < strains.size(); ++c)
      add(strains[c], Group::kGain, 1.0, tol.gain, int(c), "", "--tolerance gains");
  if (fit.count(Group::kOffset))
    for (size_t c = 0; c < strains.size(); ++c)
      add(strains[c], Group::kOffset, 0.0, tol.offset, int(c), "m/m", "--tolerance offsets");
  for (int l = 0; l < channels::flexible_count(robot); ++l) {
    const sf_link_geometry& g = channels::link_geometry(robot, l);
    const std::string ln = sf_robot_flexible(&robot, static_cast<uint32_t>(l))->link;
    if (fit.count(Group::kStation))
      for (uint32_t j = 0; j < g.n_sets; ++j)
        add(ln + "_s" + std::to_string(j + 1), Group::kStation, g.gage_x[j], tol.station, l * SF_MAX_GAGE_SETS + int(j),
            "m", drawing);
    if (fit.count(Group::kLeverArm)) add(ln, Group::kLeverArm, g.torsion_depth, tol.lever_arm, l, "m", drawing);
  }
  if (fit.count(Group::kEncoder)) {
    const std::vector<std::string> joints = joint_channels(robot);
    for (size_t j = 0; j < joints.size(); ++j) {
      const bool m = channels::joint_unit(joints[j], &robot) == "m";
      add(joints[j], Group::kEncoder, 0.0, m ? tol.encoder / 10 : tol.encoder, int(j), m ? "m" : "rad",
          "--tolerance encoders");
    }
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
    case Group::kZeroAxial:
      return q.name + " axial strain at the zero pose";
  }
  return q.name;
}

// What would determine a parameter the poses leave open, from what it does
// at these poses: `effect_mm`, the most a change of one prior standard
// deviation moves any pose's EECP; `sigma_mm`, the references' stated uncertainty.
std::string advice(const Param& q, bool has_strain_ref, double effect_mm, double sigma_mm, const std::string& with) {
  char moves[160], sig[32];
  std::snprintf(moves, sizeof moves, "at these poses a change of %.3g %s moves the EECP by at most %.3g mm", q.sigma,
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
  const Eigen::VectorXd rp = prior_rows() * z - at_prior();
  for (Eigen::Index k = 0; k < rp.size(); ++k) r.push_back(rp[k]);
}

Eigen::MatrixXd Problem::prior_rows() const {
  const auto n = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(n, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Param& q = all[free[k]];
    if (q.axial < 0) continue;
    const auto a = std::find(free.begin(), free.end(), q.axial) - free.begin();
    if (a < n) m(k, a) = q.axial_share * all[q.axial].scale / q.scale;
  }
  return m;
}

Eigen::VectorXd Problem::at_prior() const {
  Eigen::VectorXd zp(static_cast<Eigen::Index>(free.size()));
  for (size_t k = 0; k < free.size(); ++k) {
    const Param& q = all[free[k]];
    zp[static_cast<Eigen::Index>(k)] = (q.prior - q.nominal) / q.scale;
  }
  return zp;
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

std::vector<Uninformed> uninformed(const Problem& p, const Eigen::MatrixXd& cov, const Eigen::MatrixXd& j) {
  std::vector<Uninformed> out;
  const auto n = static_cast<Eigen::Index>(p.free.size());
  const Eigen::MatrixXd data = j.topRows(j.rows() - n);  // the priors' rows are the last
  for (Eigen::Index k = 0; k < n; ++k) {
    const Param& q = p.all[p.free[k]];
    const double se = std::sqrt(cov(k, k)) * q.scale;
    if (se < 0.9 * q.sigma || q.group == Group::kZeroAxial) continue;  // (the estimators never see that one)
    // Its partners: the parameters whose effect on the residuals is most
    // nearly its own (or its opposite).
    std::vector<std::pair<double, Eigen::Index>> like;
    const double nk = data.col(k).norm();
    for (Eigen::Index o = 0; o < n && nk > 0; ++o) {
      const double no = data.col(o).norm();
      if (o == k || no == 0) continue;
      const double c = data.col(k).dot(data.col(o)) / (nk * no);
      if (std::abs(c) > 0.9) like.emplace_back(-std::abs(c), o);
    }
    std::sort(like.begin(), like.end());
    std::string with;
    for (size_t c = 0; c < like.size() && c < 3; ++c)
      with += (c ? ", " : "") + param_label(p.all[p.free[like[c].second]]);
    out.push_back({p.free[k], se, with});
  }
  return out;
}

std::vector<Eigen::MatrixXd> eecp_jacobians(const Problem& p, const std::vector<double>& v) {
  std::vector<Eigen::MatrixXd> out;
  const auto n = static_cast<Eigen::Index>(p.free.size());
  for (int i : p.use) {
    const Pose& ps = (*p.poses)[i];
    const bool by_pos = !std::isnan(ps.pos[0]);
    Eigen::MatrixXd j(3, n);
    for (Eigen::Index k = 0; k < n; ++k) {
      const Param& q = p.all[p.free[k]];
      std::vector<double> vp = v, vm = v;
      vp[p.free[k]] += q.scale * 1e-3;
      vm[p.free[k]] -= q.scale * 1e-3;
      const Prediction yp = p.model->predict(ps, p.all, vp), ym = p.model->predict(ps, p.all, vm);
      j.col(k) = (by_pos ? Eigen::Vector3d(yp.pos - ym.pos) : Eigen::Vector3d(yp.defl - ym.defl)) / 2e-3;
    }
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace sf::calib
