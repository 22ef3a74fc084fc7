// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate's model: what the pipeline (condition -> lagrange ->
// chain -> global) computes from one held pose's mean readings, as a
// function of the parameters a calibration corrects: each strain channel's
// gain and offset, the gage stations along each link, each link's torsion
// lever arm and the joint encoders' offsets. The math is the estimators'
// own (model/estimation), so that a calibration fitted here is exact for
// the pipeline that applies it.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/channels.hpp>
#include <strainflow/estimation/chain.hpp>
#include <strainflow/estimation/lagrange.hpp>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace sf::calib {

enum class Group { kGain, kOffset, kStation, kLeverArm, kEncoder };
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
  }
  return "?";
}

// A parameter: its value is nominal + scale * z, z what the solver moves
// (scaled so that one unit of z is a plausible correction: the columns of
// the Jacobian are then comparable).
struct Param {
  std::string name;  // l2_s1_g1, l2_s2 (a station), l2 (lever arm), shoulder (encoder)
  Group group;
  double nominal, scale;
  int index;     // the channel (kGain, kOffset), link (kStation: link * 8 + set; kLeverArm), joint
  double limit;  // a standard error above this: not determined by the poses (held)
  const char* unit;
};

// One held pose: the recording's mean readings over its range, and the
// reference measurements for it (NaN where not measured).
struct Pose {
  std::string name;
  int line = 0;  // in the references file
  size_t scans = 0;
  std::vector<double> strain;  // all_strains(robot) order, m/m
  double yaw = 0, shoulder = 0, elbow = 0;
  double pos[3], defl[3], tip[6], sigma_m = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> ref_strain;  // NaN where not measured
  double sigma_strain = std::numeric_limits<double>::quiet_NaN();
};

struct Prediction {
  Eigen::Vector3d pos, defl;   // EECP in G, deflection in G
  double tip[6];               // l2 (u, v, w), l3 (u, v, w), link frames
  std::vector<double> strain;  // calibrated strains
};

class Model {
 public:
  Model(const sf_paper_arm& robot, bool exact_chain) : robot_(robot), exact_(exact_chain) {
    geo_ = est::ChainGeometry::from(robot);
    n2_ = channels::strains_per_link(robot.link2);
  }

  // The pipeline's outputs for pose `p` with parameter values `v` (one per
  // params entry, already nominal + scale z).
  Prediction predict(const Pose& p, const std::vector<Param>& params, const std::vector<double>& v) const {
    sf_paper_arm r = robot_;
    std::vector<double> gain(p.strain.size(), 1.0), offset(p.strain.size(), 0.0);
    double enc[3] = {0, 0, 0};
    for (size_t k = 0; k < params.size(); ++k) {
      const Param& q = params[k];
      switch (q.group) {
        case Group::kGain:
          gain[q.index] = v[k];
          break;
        case Group::kOffset:
          offset[q.index] = v[k];
          break;
        case Group::kStation:
          (q.index / 8 ? r.link3 : r.link2).gage_x[q.index % 8] = v[k];
          break;
        case Group::kLeverArm:
          (q.index ? r.link3 : r.link2).torsion_depth = v[k];
          break;
        case Group::kEncoder:
          enc[q.index] = v[k];
          break;
      }
    }
    Prediction out;
    out.strain.resize(p.strain.size());
    for (size_t c = 0; c < p.strain.size(); ++c) out.strain[c] = gain[c] * (p.strain[c] - offset[c]);
    const Eigen::Map<const Eigen::VectorXd> s2(out.strain.data(), n2_);
    const Eigen::Map<const Eigen::VectorXd> s3(out.strain.data() + n2_,
                                               static_cast<Eigen::Index>(out.strain.size()) - n2_);
    const est::Tip t2 = est::lagrange_tip_matrix(r.link2) * s2, t3 = est::lagrange_tip_matrix(r.link3) * s3;
    est::ChainInput in;
    in.shoulder = p.shoulder + enc[1];
    in.elbow = p.elbow + enc[2];
    in.d2 = t2.head<3>();
    in.r2 = t2.tail<3>();
    in.d3 = t3.head<3>();
    in.r3 = t3.tail<3>();
    const est::ChainOutput o = exact_ ? est::chain_exact(geo_, in) : est::chain_superposition(geo_, in);
    const est::Mat3 ry = est::rot_y(p.yaw + enc[0]);
    out.pos = ry * o.p4;
    out.defl = ry * o.dp4;
    for (int k = 0; k < 3; ++k) out.tip[k] = t2[k], out.tip[3 + k] = t3[k];
    return out;
  }

  // Residuals of pose `p`, each over its stated uncertainty, in a fixed
  // order (what residual_names() names).
  void residuals(const Pose& p, const Prediction& y, std::vector<double>& r) const {
    for (int k = 0; k < 3; ++k)
      if (!std::isnan(p.pos[k])) r.push_back((y.pos[k] - p.pos[k]) / p.sigma_m);
    for (int k = 0; k < 3; ++k)
      if (!std::isnan(p.defl[k])) r.push_back((y.defl[k] - p.defl[k]) / p.sigma_m);
    for (int k = 0; k < 6; ++k)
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
  sf_paper_arm robot_;
  bool exact_;
  est::ChainGeometry geo_;
  Eigen::Index n2_ = 0;
};

}  // namespace sf::calib
