// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate's model: what the pipeline (condition -> lagrange ->
// chain, and global on the paper's arm) computes from one held pose's mean readings, as a
// function of the parameters a calibration corrects: each strain channel's
// gain and offset, the gage stations along each link, each link's torsion
// lever arm and the joint encoders' offsets. The math is the estimators'
// own (model/estimation), so that a calibration fitted here is exact for
// the pipeline that applies it.
#pragma once

#include <strainflow/robot.h>
#include <strainflow/channels.hpp>
#include <strainflow/estimation/kinematics.hpp>
#include <strainflow/estimation/lagrange.hpp>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace sf::calib {

// kZeroAxial: not a correction but what a zero recording holds beside the
// offsets, the axial strain of the arm's own weight at each station (the
// offsets' priors are the zero's readings less it).
enum class Group { kGain, kOffset, kStation, kLeverArm, kEncoder, kZeroAxial };
inline const char* group_name(Group g) {
  switch (g) {
    case Group::kGain:
      return "gains";
    case Group::kOffset:
      return "offsets";
    case Group::kStation:
      return "stations";
    case Group::kLeverArm:
      return "lever_arm";
    case Group::kEncoder:
      return "encoders";
    case Group::kZeroAxial:
      return "zero_axial";
  }
  return "?";
}

// A parameter: its value is nominal + scale * z, z what the solver moves.
// What was known of it before the poses, its prior, enters the fit as a
// measurement of its own: prior +- sigma (the drawing's tolerance, the
// board's data sheet, or an earlier step of the campaign: a zero recording
// for offsets). scale is sigma, so one unit of z is one prior standard
// deviation and the columns of the Jacobian are comparable.
struct Param {
  std::string name;  // l2_s1_g1, l2_s2 (a station), l2 (lever arm), shoulder (encoder)
  Group group;
  double nominal, scale;
  int index;  // the channel (kGain, kOffset), flexible link (kStation: link * SF_MAX_GAGE_SETS + set; kLeverArm),
              // moving joint
  const char* unit;
  double prior, sigma;      // what was known before the poses
  const char* source = "";  // where the prior comes from ("the drawing's tolerance", "--zero", ...)
  // An offset from a zero recording: its prior is the zero's reading less
  // `axial_share` times the axial strain (params[axial], kZeroAxial) there.
  int axial = -1;
  double axial_share = 0;
};

// One held pose: the recording's mean readings over its range, and the
// reference measurements for it (NaN where not measured).
struct Pose {
  std::string name;
  int line = 0;  // in the references file
  size_t scans = 0;
  std::vector<double> strain;     // all_strains(robot) order, m/m
  std::vector<double> q;          // each moving joint's reading, chain order (rad, m)
  std::vector<double> strain_sd;  // the readings' standard deviation over the range, m/m
  double pos[3], defl[3], sigma_m = std::numeric_limits<double>::quiet_NaN();
  double payload = std::numeric_limits<double>::quiet_NaN();  // kg, where the references say
  std::vector<double> tip;                                    // each flexible link's u, v, w (its beam's frame)
  std::vector<double> ref_strain;                             // NaN where not measured
  double sigma_strain = std::numeric_limits<double>::quiet_NaN();
};

struct Prediction {
  Eigen::Vector3d pos, defl;   // EECP and its deflection, in the base link's frame (G on the paper's arm)
  std::vector<double> tip;     // each flexible link's u, v, w (their beams' frames)
  std::vector<double> strain;  // calibrated strains
};

class Model {
 public:
  // Any arm: its flexible links' Lagrange tip matrices and its chain
  // (kinematics.hpp, which on the paper's arm is its chain and global in
  // one, to 1e-12 m).
  Model(const sf_robot& robot, bool exact_chain) : exact_(exact_chain), chain_(est::KinChain::of(robot)) {
    for (int l = 0; l < channels::flexible_count(robot); ++l) {
      links_.push_back(channels::link_geometry(robot, l));
      first_.push_back(l ? first_.back() + channels::strains_per_link(links_[l - 1]) : 0);
    }
  }

  // The pipeline's outputs for pose `p` with parameter values `v` (one per
  // params entry, already nominal + scale z).
  Prediction predict(const Pose& p, const std::vector<Param>& params, const std::vector<double>& v) const {
    std::vector<sf_link_geometry> links = links_;
    std::vector<double> gain(p.strain.size(), 1.0), offset(p.strain.size(), 0.0), q = p.q;
    for (size_t k = 0; k < params.size(); ++k) {
      const Param& a = params[k];
      switch (a.group) {
        case Group::kGain:
          gain[a.index] = v[k];
          break;
        case Group::kOffset:
          offset[a.index] = v[k];
          break;
        case Group::kStation:
          links[a.index / SF_MAX_GAGE_SETS].gage_x[a.index % SF_MAX_GAGE_SETS] = v[k];
          break;
        case Group::kLeverArm:
          links[a.index].torsion_depth = v[k];
          break;
        case Group::kEncoder:
          q[a.index] += v[k];
          break;
        case Group::kZeroAxial:
          break;
      }
    }
    Prediction out;
    out.strain.resize(p.strain.size());
    for (size_t c = 0; c < p.strain.size(); ++c) out.strain[c] = gain[c] * (p.strain[c] - offset[c]);
    std::vector<est::Vec3> d(links.size()), r(links.size());
    for (size_t l = 0; l < links.size(); ++l) {
      const Eigen::Map<const Eigen::VectorXd> s(out.strain.data() + first_[l], channels::strains_per_link(links[l]));
      const est::Tip t = est::lagrange_tip_matrix(links[l]) * s;
      d[l] = t.head<3>();
      r[l] = t.tail<3>();
      for (int k = 0; k < 3; ++k) out.tip.push_back(t[k]);
    }
    est::KinChain::Output o;
    const est::KinChain::Input in{q.data(), d.data(), r.data()};
    exact_ ? chain_.exact(in, o) : chain_.superposition(in, o);
    out.pos = o.eecp;
    out.defl = o.deflection;
    return out;
  }

  // Residuals of pose `p`, each over its stated uncertainty, in a fixed
  // order (what residual_names() names).
  void residuals(const Pose& p, const Prediction& y, std::vector<double>& r) const {
    for (int k = 0; k < 3; ++k)
      if (!std::isnan(p.pos[k])) r.push_back((y.pos[k] - p.pos[k]) / p.sigma_m);
    for (int k = 0; k < 3; ++k)
      if (!std::isnan(p.defl[k])) r.push_back((y.defl[k] - p.defl[k]) / p.sigma_m);
    for (size_t k = 0; k < p.tip.size(); ++k)
      if (!std::isnan(p.tip[k])) r.push_back((y.tip[k] - p.tip[k]) / p.sigma_m);
    for (size_t c = 0; c < p.ref_strain.size(); ++c)
      if (!std::isnan(p.ref_strain[c])) r.push_back((y.strain[c] - p.ref_strain[c]) / p.sigma_strain);
  }

  // The EECP error of a prediction against the pose's reference, m: by
  // position where measured, else by deflection; NaN with neither.
  static double eecp_error(const Pose& p, const Prediction& y) {
    double e2 = 0;
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      const double ref = !std::isnan(p.pos[k]) ? p.pos[k] : p.defl[k];
      if (std::isnan(ref)) continue;
      const double d = (!std::isnan(p.pos[k]) ? y.pos[k] : y.defl[k]) - ref;
      e2 += d * d;
      ++n;
    }
    return n ? std::sqrt(e2) : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  bool exact_;
  est::KinChain chain_;
  std::vector<sf_link_geometry> links_;
  std::vector<Eigen::Index> first_;  // where each link's strains start
};

}  // namespace sf::calib
