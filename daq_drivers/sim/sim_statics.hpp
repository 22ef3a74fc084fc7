// SPDX-License-Identifier: Apache-2.0
// An arm's statics in a pose (docs/robots.md, "Masses"): each flexible
// link's loads in its beam's frame, from its own mass along it and
// everything beyond its tip (later flexible links at their centres, later
// rigid links' URDF masses at their centres of mass, a payload, an end
// effector's mass halfway from its joint to the EECP), under gravity.
// sim_arm's structure and strainflow calibrate's zero pose both use it.
#pragma once

#include <strainflow/arm.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "sim_arm_chain.hpp"
#include "sim_beam.hpp"

namespace sf::sim {

// One flexible link's loads, in its beam's frame: the weight per length q
// along it, and at its tip the force and moment of everything beyond.
struct LinkLoad {
  V3 q, force, moment;
};

class Statics {
 public:
  explicit Statics(const sf_robot& r) : robot_(r) {
    for (const sf_flexible_link* f : sf::flexible_links(r)) {
      kg_per_m_.push_back(sf::kg_per_m(r, *f));
      beams_.push_back(beam_matrix(r, *f));
    }
    for (const sf_joint* j : sf::joints(r)) {
      std::array<double, 3> com;
      point_mass_.push_back(sf::child_mass_of(r, *j, com));
      point_com_.emplace_back(com[0], com[1], com[2]);
    }
    centre_.resize(r.n_flexible);
  }

  double kg_per_m(uint32_t f) const { return kg_per_m_[f]; }
  const Eigen::Matrix3d& beam(uint32_t f) const { return beams_[f]; }

  // The loads in the nominal pose `pose`, into `out` (one per flexible
  // link; no allocation once it has held this robot's): a `payload` at
  // `payload_offset` from the EECP (in its frame), an `ee_mass`.
  void loads(const ArmPose& pose, const V3& gravity, double payload, const V3& payload_offset, double ee_mass,
             std::vector<LinkLoad>& out) {
    const uint32_t nf = robot_.n_flexible;
    out.resize(nf);
    for (uint32_t f = 0; f < nf; ++f) {
      const sf_flexible_link& fl = *sf_robot_flexible(&robot_, f);
      centre_[f] = pose.link[fl.joint] * (beams_[f] * V3(fl.geometry.length / 2, 0, 0));
    }
    const V3 payload_at = pose.eecp * payload_offset;
    // The end effector's mass, halfway from its joint to the EECP.
    const V3 ee_at =
        ((pose.link.empty() ? V3::Zero() : V3(pose.link.back().translation())) + pose.eecp.translation()) / 2;
    const V3 ee_weight = ee_mass * gravity;
    for (uint32_t f = 0; f < nf; ++f) {
      const sf_flexible_link& fl = *sf_robot_flexible(&robot_, f);
      const Iso& frame = pose.link[fl.joint];
      const Eigen::Matrix3d beam = frame.linear() * beams_[f];  // the beam's frame in the base's
      const V3 tip = frame.translation() + beam * V3(fl.geometry.length, 0, 0);
      V3 force = payload * gravity, moment = (payload_at - tip).cross(payload * gravity);
      if (ee_mass > 0) {
        force += ee_weight;
        moment += (ee_at - tip).cross(ee_weight);
      }
      for (uint32_t g = f + 1; g < nf; ++g) {
        const V3 weight = kg_per_m_[g] * sf_robot_flexible(&robot_, g)->geometry.length * gravity;
        force += weight;
        moment += (centre_[g] - tip).cross(weight);
      }
      for (uint32_t k = fl.joint + 1; k < robot_.n_joints; ++k) {
        if (point_mass_[k] == 0) continue;
        const V3 weight = point_mass_[k] * gravity;
        force += weight;
        moment += (pose.link[k] * point_com_[k] - tip).cross(weight);
      }
      const Eigen::Matrix3d to_local = beam.transpose();
      out[f] = {to_local * (kg_per_m_[f] * gravity), to_local * force, to_local * moment};
    }
  }

  // The axial strain those loads give at x along flexible link f.
  static double axial_strain(const LinkLoad& l, const sf_flexible_link& f, double x) {
    const sf_link_geometry& g = f.geometry;
    return (l.force.x() + (g.length - x) * l.q.x()) / (f.material.youngs_modulus * section(g).area);
  }

 private:
  sf_robot robot_;                      // valid while the host's robot is
  std::vector<double> kg_per_m_;        // each flexible link's mass per length
  std::vector<Eigen::Matrix3d> beams_;  // each flexible link's beam frame in its link's
  std::vector<double> point_mass_;      // per joint: its child link's URDF mass (kg; 0: none or flexible)
  std::vector<V3> point_com_;           // and its centre of mass, in the child's frame
  std::vector<V3> centre_;              // scratch: the flexible links' centres
};

}  // namespace sf::sim
