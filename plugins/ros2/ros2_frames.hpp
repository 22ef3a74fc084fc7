// SPDX-License-Identifier: Apache-2.0
// The arm's tf tree from one scan, as docs/model.md's exact chain (eq. 5.7)
// composes it: each transform a translation and a unit quaternion in its
// parent's frame. Pure functions, shared by the ros2 sink and its test.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/channels.hpp>
#include <strainflow/estimation/chain.hpp>

#include <Eigen/Geometry>

#include <array>

namespace sf::ros2 {

struct Transform {
  Eigen::Vector3d t;
  Eigen::Quaterniond q;
};

// One scan's inputs: the joint angles (yaw, shoulder, elbow) and both
// links' local tip values (u v w tx ty tz), as the channels carry them.
struct ArmState {
  double yaw = 0, shoulder = 0, elbow = 0;
  std::array<double, sf::channels::kTipQuantities> l2{}, l3{};
};

// transforms[k] takes frame k+1 to its parent frame k (sf::channels::Frame
// order: world -> G -> base -> link2 -> link2_tip -> link3 -> link3_tip ->
// eecp). Actuator compliance (chain: {actuators: true}) is not in it: the
// joints are the encoders' angles.
inline std::array<Transform, sf::channels::kFrames - 1> arm_transforms(const sf_paper_arm& r, const ArmState& s) {
  using Eigen::AngleAxisd;
  using Eigen::Quaterniond;
  using Eigen::Vector3d;
  namespace ch = sf::channels;
  std::array<Transform, ch::kFrames - 1> out;
  const auto tip = [](const std::array<double, ch::kTipQuantities>& v, double length) {
    return Vector3d(length + v[ch::kTipU], v[ch::kTipV], v[ch::kTipW]);
  };
  const auto rot = [](const Vector3d& w) { return Quaterniond(sf::est::exp_so3(w)).normalized(); };
  // world has z up, G has y up: G is world turned +90 degrees about x.
  out[ch::kFrameWorld] = {Vector3d::Zero(), Quaterniond(AngleAxisd(M_PI / 2, Vector3d::UnitX()))};
  // Eq. 1.1: P is G turned by the yaw about +Y.
  out[ch::kFrameGlobal] = {Vector3d::Zero(), Quaterniond(AngleAxisd(s.yaw, Vector3d::UnitY()))};
  // Eq. 5.7: link 2 at B, turned by phi1 = shoulder about +Z of P.
  out[ch::kFrameBase] = {Vector3d(r.base[0], r.base[1], r.base[2]),
                         Quaterniond(AngleAxisd(s.shoulder, Vector3d::UnitZ()))};
  // Link 2's deflected tip: (L2, 0, 0) + d2, turned by Exp(m o r2).
  const double mz = r.joint2_rigid ? 1.0 : 0.0;  // eq. 5.1
  out[ch::kFrameLink2] = {tip(s.l2, r.link2.length),
                          rot(Vector3d(s.l2[ch::kTipTx], s.l2[ch::kTipTy], mz * s.l2[ch::kTipTz]))};
  // Link 3 at joint 2, turned by the elbow (phi2 - phi1).
  out[ch::kFrameLink2Tip] = {Vector3d::Zero(), Quaterniond(AngleAxisd(s.elbow, Vector3d::UnitZ()))};
  out[ch::kFrameLink3] = {tip(s.l3, r.link3.length),
                          rot(Vector3d(s.l3[ch::kTipTx], s.l3[ch::kTipTy], s.l3[ch::kTipTz]))};
  // The rigid wrist: Rz(phi3 - phi2) (L4, 0, 0).
  const Quaterniond wrist(AngleAxisd(r.ee_angle, Vector3d::UnitZ()));
  out[ch::kFrameLink3Tip] = {wrist * Vector3d(r.ee_length, 0, 0), wrist};
  return out;
}

// Points along a link in its root frame: the cantilever shape of
// docs/model.md (the tip deflection d times (3 s^2 - s^3) / 2 at s = x / L).
inline constexpr int kLinkSegments = 16;
inline std::array<Eigen::Vector3d, kLinkSegments + 1> link_shape(
    const std::array<double, sf::channels::kTipQuantities>& v, double length) {
  namespace ch = sf::channels;
  std::array<Eigen::Vector3d, kLinkSegments + 1> out;
  for (int j = 0; j <= kLinkSegments; ++j) {
    const double s = static_cast<double>(j) / kLinkSegments, h = (3 * s * s - s * s * s) / 2;
    out[j] = Eigen::Vector3d(s * length + h * v[ch::kTipU], h * v[ch::kTipV], h * v[ch::kTipW]);
  }
  return out;
}

// The quaternion of a rotation vector (x y z w, unit).
inline Eigen::Quaterniond quaternion_of(double rx, double ry, double rz) {
  return Eigen::Quaterniond(sf::est::exp_so3(Eigen::Vector3d(rx, ry, rz))).normalized();
}

}  // namespace sf::ros2
