// SPDX-License-Identifier: Apache-2.0
// The sim_arm simulator's own kinematics: a robot's chain composed from
// its URDF's definitions with Eigen isometries, written out as the URDF
// defines them (origin = translate(xyz) rotate(rpy); revolute = rotate
// about the axis; prismatic = translate along it) and with each flexible
// link's tip as the model defines it (docs/robots.md): with the beam frame
// B and the tip values d, r in it, the next joint's origin o moves to tip +
// B d + Exp(B r) (o - tip), tip = B (L, 0, 0), the frame beyond turns by
// Exp(B r), less its part along the joint's axis at a pinned joint. This is
// deliberately not the estimators' chain (kinematics.hpp), which the tests
// check against it.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/arm.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace sf::sim {

using V3 = Eigen::Vector3d;
using Iso = Eigen::Isometry3d;

inline Eigen::Matrix3d rotation_of(const V3& w) {
  const double n = w.norm();
  return n == 0 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(n, w / n).toRotationMatrix();
}

inline Iso joint_origin(const sf_joint& j) {
  Iso o = Iso::Identity();
  o.translate(V3(j.xyz[0], j.xyz[1], j.xyz[2]));
  o.rotate(Eigen::AngleAxisd(j.rpy[2], V3::UnitZ()) * Eigen::AngleAxisd(j.rpy[1], V3::UnitY()) *
           Eigen::AngleAxisd(j.rpy[0], V3::UnitX()));
  return o;
}

inline Iso joint_motion(const sf_joint& j, double q) {
  Iso m = Iso::Identity();
  const V3 axis(j.axis[0], j.axis[1], j.axis[2]);
  if (j.type == SF_JOINT_REVOLUTE) m.rotate(Eigen::AngleAxisd(q, axis));
  if (j.type == SF_JOINT_PRISMATIC) m.translate(axis * q);
  return m;
}

// A flexible link's beam frame in its link's frame (robot.h's beam).
inline Eigen::Matrix3d beam_matrix(const sf_robot& robot, const sf_flexible_link& f) {
  const std::array<double, 9> b = sf::beam_of(robot, f);
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(b.data());
}

// A moving joint's value: the next of q (the channelled joints'), or a
// mimic's, multiplier x its master's + offset.
inline double joint_value(const sf_robot& robot, const sf_joint& j, const std::vector<double>& q, size_t& qi) {
  if (!sf::mimics(robot, j)) return q[qi++];
  size_t m = 0;
  for (int32_t k = 0; k < j.mimic; ++k) m += sf::channelled(robot, *sf_robot_joint(&robot, static_cast<uint32_t>(k)));
  return j.mimic_multiplier * q[m] + j.mimic_offset;
}

struct ArmPose {
  std::vector<Iso> link;  // each joint's child link frame, in the base link's frame
  Iso eecp;               // the EECP's frame (the last link's, moved to the EECP)
};

// The chain at joint values `q` (moving joints, in chain order) into
// `out` (its vector reused: no allocation once it has held this robot's
// links). With `d` and `r` (tip values per flexible link, in its frame)
// the deflected chain; with nullptr the nominal one.
inline void compose_arm(const sf_robot& robot, const std::vector<double>& q, const V3* d, const V3* r, ArmPose& out) {
  out.link.clear();
  Iso t = Iso::Identity();
  size_t qi = 0;
  // A flexible link's tip carrying `local`: the pose it adds in the link's
  // frame, its tip values turned from the beam's frame into the link's.
  auto bent = [&](int f, const V3& local, const V3* drop) {
    const sf_flexible_link& fl = *sf_robot_flexible(&robot, static_cast<uint32_t>(f));
    const Eigen::Matrix3d beam = beam_matrix(robot, fl);
    const V3 tip = beam * V3(fl.geometry.length, 0, 0);
    const V3 at = tip + beam * d[f] + rotation_of(beam * r[f]) * (local - tip);
    V3 w = beam * r[f];
    if (drop) w -= w.dot(*drop) * *drop;
    Iso b = Iso::Identity();
    b.translate(at);
    b.rotate(rotation_of(w));
    return b;
  };
  for (uint32_t k = 0; k < robot.n_joints; ++k) {
    const sf_joint& j = *sf_robot_joint(&robot, k);
    const Iso o = joint_origin(j);
    if (d && j.on_flexible >= 0) {
      const V3 axis = o.linear() * V3(j.axis[0], j.axis[1], j.axis[2]);
      Iso turn_only = o;
      turn_only.translation().setZero();
      t = t * bent(j.on_flexible, o.translation(), j.pinned ? &axis : nullptr) * turn_only;
    } else {
      t = t * o;
    }
    t = t * joint_motion(j, j.type == SF_JOINT_FIXED ? 0.0 : joint_value(robot, j, q, qi));
    out.link.push_back(t);
  }
  const V3 off(robot.eecp_offset[0], robot.eecp_offset[1], robot.eecp_offset[2]);
  if (d && robot.eecp_on_flexible >= 0)
    out.eecp = t * bent(robot.eecp_on_flexible, off, nullptr);
  else
    out.eecp = t * Iso(Eigen::Translation3d(off));
}

inline ArmPose compose_arm(const sf_robot& robot, const std::vector<double>& q, const V3* d, const V3* r) {
  ArmPose out;
  compose_arm(robot, q, d, r, out);
  return out;
}

}  // namespace sf::sim
