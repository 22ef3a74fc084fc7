// SPDX-License-Identifier: Apache-2.0
// Rigid-body motion effects along the chain (docs/model.md section 5):
// link tip values to joint 2, joint 3 and EECP positions and the EECP
// rotation, in the arm plane P.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/paper_arm.h>
#include <strainflow/estimation/fastmath.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace sf::est {

// The per-scan chain is inlined into the stage's block loop.
#define STRAINFLOW_INLINE inline __attribute__((always_inline))

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

struct ChainGeometry {
  Vec3 base = Vec3::Zero();
  double l2 = 0, l3 = 0, l4 = 0, ee_angle = 0;
  Vec3 m = Vec3(1, 1, 0);  // which link-2 tip rotations reach link 3: (1,1,0) pinned, (1,1,1) rigid
  sf_actuator_geometry ab{}, de{};

  static ChainGeometry from(const sf_paper_arm& r) {
    ChainGeometry g;
    g.base = Vec3(r.base[0], r.base[1], r.base[2]);
    g.l2 = r.link2.length;
    g.l3 = r.link3.length;
    g.l4 = r.ee_length;
    g.ee_angle = r.ee_angle;
    g.m = r.joint2_rigid ? Vec3(1, 1, 1) : Vec3(1, 1, 0);
    g.ab = r.act_ab;
    g.de = r.act_de;
    return g;
  }
};

struct ChainInput {
  double shoulder = 0, elbow = 0;   // encoders: phi1 = shoulder, phi2 = phi1 + elbow
  double dphi_ab = 0, dphi_de = 0;  // actuator rotations (0 unless enabled)
  Vec3 d2 = Vec3::Zero(), r2 = Vec3::Zero(), d3 = Vec3::Zero(), r3 = Vec3::Zero();  // local tip values
};

struct ChainOutput {
  Vec3 p2, p3, p4;     // deflected positions in P
  Vec3 dp2, dp3, dp4;  // deflections in P
  Vec3 omega;          // EECP rotation vector in P
};

// dphi = sign C dC / (A B sin psi), C = sqrt(A^2 + B^2 - 2 A B cos psi).
// The rotation of a link by its actuator's stroke change: docs/model.md eq. 5.2.
inline double actuator_dphi(const sf_actuator_geometry& a, double joint_angle, double stroke_change) {
  const double psi = a.psi0 + joint_angle;
  const double c = std::sqrt(a.a * a.a + a.b * a.b - 2 * a.a * a.b * std::cos(psi));
  return a.sign * c * stroke_change / (a.a * a.b * std::sin(psi));
}

// In-plane rotation R(phi) about +Z.
inline Mat3 rot_z(double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  Mat3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

// Rotation-vector exponential (Rodrigues), with the series near zero.
inline Mat3 exp_so3(const Vec3& w) {
  const double t2 = w.squaredNorm();
  Mat3 k;
  k << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  double a, b;  // sin t / t, (1 - cos t) / t^2
  if (t2 < 1e-12) {
    a = 1 - t2 / 6;
    b = 0.5 - t2 / 24;
  } else {
    const double t = std::sqrt(t2);
    a = std::sin(t) / t;
    b = (1 - std::cos(t)) / t2;
  }
  return Mat3::Identity() + a * k + b * k * k;
}

// Rotation vector of a rotation matrix (angle below pi).
inline Vec3 log_so3(const Mat3& r) {
  const Eigen::AngleAxisd aa(r);  // via the quaternion: accurate for small angles
  return aa.angle() * aa.axis();
}

// The joint angles of a scan and their sines and cosines, computed once
// (a block's worth at a time in the chain stage: sincos_fast vectorizes).
struct Angles {
  double phi1, phi2, phi3;
  double c1, s1, c2, s2, c3, s3;
};

inline Angles angles(const ChainGeometry& g, double shoulder, double elbow) {
  Angles a;
  a.phi1 = shoulder;
  a.phi2 = shoulder + elbow;
  a.phi3 = a.phi2 + g.ee_angle;
  sincos_fast(a.phi1, a.s1, a.c1);
  sincos_fast(a.phi2, a.s2, a.c2);
  sincos_fast(a.phi3, a.s3, a.c3);
  return a;
}

inline Mat3 rot_z(double c, double s) {
  Mat3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

struct Nominal {
  Vec3 p2, p3, p4;
};

STRAINFLOW_INLINE Nominal nominal(const ChainGeometry& g, const Angles& a) {
  Nominal n;
  n.p2 = g.base + g.l2 * Vec3(a.c1, a.s1, 0);
  n.p3 = n.p2 + g.l3 * Vec3(a.c2, a.s2, 0);
  n.p4 = n.p3 + g.l4 * Vec3(a.c3, a.s3, 0);
  return n;
}

// R(phi) v, for R(phi) about +Z given its cosine and sine.
STRAINFLOW_INLINE Vec3 rotz_apply(double c, double s, const Vec3& v) {
  return Vec3(c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z());
}
// z_hat x r, for r in the arm plane.
STRAINFLOW_INLINE Vec3 zcross(const Vec3& r) { return Vec3(-r.y(), r.x(), 0); }
// a x b, as Eigen's cross() computes it, but always inlined: a call in the
// chain's block loop keeps it from vectorizing.
STRAINFLOW_INLINE Vec3 cross3(const Vec3& a, const Vec3& b) {
  return Vec3(a.y() * b.z() - a.z() * b.y(), a.z() * b.x() - a.x() * b.z(), a.x() * b.y() - a.y() * b.x());
}

// The paper's first-order sum over sources. Written with plain rotations
// about Z (no 3x3 products) so that, inlined into the chain stage's loop,
// it compiles to straight-line arithmetic.
// The first-order sum over sources: docs/model.md eqs. 5.1, 5.3-5.6.
STRAINFLOW_INLINE ChainOutput chain_superposition(const ChainGeometry& g, const ChainInput& in, const Angles& a) {
  const Nominal n = nominal(g, a);
  const Vec3 D2 = rotz_apply(a.c1, a.s1, in.d2);
  const Vec3 rho2 = rotz_apply(a.c1, a.s1, g.m.cwiseProduct(in.r2));
  const Vec3 D3 = rotz_apply(a.c2, a.s2, in.d3);
  const Vec3 rho3 = rotz_apply(a.c2, a.s2, in.r3);
  const Vec3 b3 = n.p3 - n.p2, b4 = n.p4 - n.p2, e4 = n.p4 - n.p3;  // lever arms
  ChainOutput o;
  o.dp2 = D2 + in.dphi_ab * zcross(n.p2 - g.base);
  o.dp3 = D2 + D3 + cross3(rho2, b3) + in.dphi_ab * zcross(n.p3 - g.base) + in.dphi_de * zcross(b3);
  o.dp4 = D2 + D3 + cross3(rho2, b4) + cross3(rho3, e4) + in.dphi_ab * zcross(n.p4 - g.base) + in.dphi_de * zcross(b4);
  o.omega = rho2 + rho3 + Vec3(0, 0, in.dphi_ab + in.dphi_de);
  o.p2 = n.p2 + o.dp2;
  o.p3 = n.p3 + o.dp3;
  o.p4 = n.p4 + o.dp4;
  return o;
}

// Rotations composed exactly, docs/model.md eq. 5.7, as written: 3x3 matrix
// products, exp_so3 and log_so3. The reference the fast version below is
// tested and benchmarked against.
inline ChainOutput chain_exact_reference(const ChainGeometry& g, const ChainInput& in, const Angles& a) {
  const Nominal n = nominal(g, a);
  // Rotations about Z from the scan's sines and cosines (angle differences
  // by the subtraction formulas); actuator turns composed on top.
  auto turn = [](double d) { return d == 0 ? Mat3::Identity().eval() : rot_z(d); };
  const Mat3 r2r = rot_z(a.c1, a.s1) * turn(in.dphi_ab);
  ChainOutput o;
  o.p2 = g.base + r2r * (Vec3(g.l2, 0, 0) + in.d2);
  const Mat3 elbow = rot_z(a.c2 * a.c1 + a.s2 * a.s1, a.s2 * a.c1 - a.c2 * a.s1);  // Rz(phi2 - phi1)
  const Mat3 wrist = rot_z(a.c3 * a.c2 + a.s3 * a.s2, a.s3 * a.c2 - a.c3 * a.s2);  // Rz(phi3 - phi2)
  const Mat3 r3r = r2r * exp_so3(g.m.cwiseProduct(in.r2)) * elbow * turn(in.dphi_de);
  o.p3 = o.p2 + r3r * (Vec3(g.l3, 0, 0) + in.d3);
  const Mat3 r4 = r3r * exp_so3(in.r3) * wrist;
  o.p4 = o.p3 + r4 * Vec3(g.l4, 0, 0);
  o.dp2 = o.p2 - n.p2;
  o.dp3 = o.p3 - n.p3;
  o.dp4 = o.p4 - n.p4;
  o.omega = log_so3(r4 * rot_z(a.c3, a.s3).transpose());
  return o;
}

// sin t / t and (1 - cos t) / t^2, Rodrigues' coefficients, from t^2: the
// series where t is small (a link's tip rotations: milliradians), where
// its first omitted term is below 1e-17.
// Small: the caller knows t2 < 1e-3 (the series then, without the branch).
struct ExpCoef {
  double a, b;
};
// Below this t^2 the series (exp_coef's test; KinBlock::small asks the same).
inline constexpr double kExpSeriesT2 = 1e-3;
// The closed form, sin and cos from sincos_fast (2e-16).
STRAINFLOW_INLINE ExpCoef exp_coef_closed(double t2) {
  const double t = std::sqrt(t2);
  double s, c;
  sincos_fast(t, s, c);
  return {s / t, (1 - c) / t2};
}
template <bool Small = false>
STRAINFLOW_INLINE ExpCoef exp_coef(double t2) {
  if (Small || t2 < kExpSeriesT2)
    return {1 - t2 / 6 * (1 - t2 / 20 * (1 - t2 / 42)), 0.5 - t2 / 24 * (1 - t2 / 30 * (1 - t2 / 56))};
  return exp_coef_closed(t2);
}
// exp_coef's bits with both forms computed and one chosen without a branch
// (a loop of it vectorizes).
STRAINFLOW_INLINE ExpCoef exp_coef_any(double t2) {
  const ExpCoef series = exp_coef<true>(t2), closed = exp_coef_closed(t2);
  const bool small = t2 < kExpSeriesT2;
  return {small ? series.a : closed.a, small ? series.b : closed.b};
}
// Exp(w) v without the matrix: v + a w x v + b w x (w x v).
STRAINFLOW_INLINE Vec3 exp_apply(const Vec3& w, const ExpCoef& k, const Vec3& v) {
  const Vec3 c = cross3(w, v);
  return v + k.a * c + k.b * cross3(w, c);
}
// The unit quaternion (x y z w) of Exp(w): (sin(t/2) / t) w, cos(t/2).
template <bool Small = false>
STRAINFLOW_INLINE Eigen::Vector4d quat_exp(const Vec3& w, double t2) {
  double s, c;
  if (Small || t2 < 1e-3) {
    const double u = t2 / 4;  // (t/2)^2
    s = 0.5 * (1 - u / 6 * (1 - u / 20 * (1 - u / 42)));
    c = 1 - u / 2 * (1 - u / 12 * (1 - u / 30 * (1 - u / 56)));
  } else {
    const double t = std::sqrt(t2);
    s = std::sin(t / 2) / t;
    c = std::cos(t / 2);
  }
  return {s * w.x(), s * w.y(), s * w.z(), c};
}
STRAINFLOW_INLINE Eigen::Vector4d quat_mul(const Eigen::Vector4d& p, const Eigen::Vector4d& q) {
  return {p[3] * q[0] + p[0] * q[3] + p[1] * q[2] - p[2] * q[1], p[3] * q[1] - p[0] * q[2] + p[1] * q[3] + p[2] * q[0],
          p[3] * q[2] + p[0] * q[1] - p[1] * q[0] + p[2] * q[3], p[3] * q[3] - p[0] * q[0] - p[1] * q[1] - p[2] * q[2]};
}
// The rotation vector of a unit quaternion (angle below pi): 2 atan2(|v|, w)
// v / |v|, by the series of atan(u) / u where u = |v| / w is small.
// Small: the caller knows q[3] > 0 and n2 < 1e-3 q[3]^2.
template <bool Small = false>
STRAINFLOW_INLINE Vec3 quat_log(Eigen::Vector4d q) {
  if (!Small && q[3] < 0) q = -q;
  const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
  double f;
  if (Small || n2 < 1e-3 * q[3] * q[3]) {
    const double u2 = n2 / (q[3] * q[3]);
    f = 2 / q[3] * (1 - u2 * (1.0 / 3 - u2 * (1.0 / 5 - u2 * (1.0 / 7 - u2 * (1.0 / 9 - u2 / 11)))));
  } else {
    const double n = std::sqrt(n2);
    f = 2 * std::atan2(n, q[3]) / n;
  }
  return {f * q[0], f * q[1], f * q[2]};
}

// Rotations composed exactly (docs/model.md eq. 5.7), without matrices or
// trigonometry per scan. Conjugating a link's tip rotation by the turn
// before it turns its rotation vector: Rz(phi) Exp(r) Rz(-phi) =
// Exp(Rz(phi) r). So with phi1' = phi1 + dphi_ab, phi2' = phi2 + dphi_ab +
// dphi_de, phi3' = phi2' + the wrist angle, rho2 = Rz(phi1') (m o r2) and
// rho3 = Rz(phi2') r3 (the superposition's rotated vectors):
//   R3 = Exp(rho2) Rz(phi2'),  R4 = Exp(rho2) Exp(rho3) Rz(phi3'),
//   p2' = pB + Rz(phi1') ((L2,0,0) + d2)
//   p3' = p2' + Exp(rho2) Rz(phi2') ((L3,0,0) + d3)
//   p4' = p3' + Exp(rho2) Exp(rho3) L4 e(phi3')
//   Omega4 = Log(R4 Rz(phi3)^T) = Log(Exp(rho2) Exp(rho3) Rz(dphi_ab + dphi_de))
// Rodrigues and the quaternion logarithm by their series for small angles
// (exact to rounding), the closed forms otherwise. Equal to
// chain_exact_reference to 1e-12 relative (model/tests).
// Small: the caller knows there are no actuator turns and both links' tip
// rotations are below 22 mrad (|m o r2|^2, |r3|^2 < 5e-4): every series
// above then holds (t^2 < 1e-3), and quat_log's, whose vector part is at
// most sin(22 mrad), its squared norm below 5e-4 < 1e-3 q_w^2. The same
// arithmetic without a branch, so a block of such scans vectorizes, and
// gives the same bits as Small = false.
inline constexpr double kSmallTip2 = 5e-4;
template <bool Small = false>
STRAINFLOW_INLINE ChainOutput chain_exact(const ChainGeometry& g, const ChainInput& in, const Angles& a) {
  const Nominal n = nominal(g, a);
  double c1 = a.c1, s1 = a.s1, c2 = a.c2, s2 = a.s2, c3 = a.c3, s3 = a.s3;
  const double turn = in.dphi_ab + in.dphi_de;
  if (!Small && (in.dphi_ab != 0 || in.dphi_de != 0)) {  // actuator turns on top of the encoders' angles
    const double ca = std::cos(in.dphi_ab), sa = std::sin(in.dphi_ab), ct = std::cos(turn), st = std::sin(turn);
    const double c1o = c1, c2o = c2, c3o = c3;
    c1 = c1o * ca - s1 * sa, s1 = s1 * ca + c1o * sa;
    c2 = c2o * ct - s2 * st, s2 = s2 * ct + c2o * st;
    c3 = c3o * ct - s3 * st, s3 = s3 * ct + c3o * st;
  }
  const Vec3 rho2 = rotz_apply(c1, s1, g.m.cwiseProduct(in.r2));
  const Vec3 rho3 = rotz_apply(c2, s2, in.r3);
  const double t2 = rho2.squaredNorm(), t3 = rho3.squaredNorm();
  const ExpCoef k2 = exp_coef<Small>(t2), k3 = exp_coef<Small>(t3);
  ChainOutput o;
  o.p2 = g.base + rotz_apply(c1, s1, Vec3(g.l2 + in.d2.x(), in.d2.y(), in.d2.z()));
  o.p3 = o.p2 + exp_apply(rho2, k2, rotz_apply(c2, s2, Vec3(g.l3 + in.d3.x(), in.d3.y(), in.d3.z())));
  o.p4 = o.p3 + exp_apply(rho2, k2, exp_apply(rho3, k3, Vec3(g.l4 * c3, g.l4 * s3, 0)));
  o.dp2 = o.p2 - n.p2;
  o.dp3 = o.p3 - n.p3;
  o.dp4 = o.p4 - n.p4;
  Eigen::Vector4d q = quat_mul(quat_exp<Small>(rho2, t2), quat_exp<Small>(rho3, t3));
  if (!Small && turn != 0) q = quat_mul(q, Eigen::Vector4d(0, 0, std::sin(turn / 2), std::cos(turn / 2)));
  o.omega = quat_log<Small>(q);
  return o;
}

inline ChainOutput chain_superposition(const ChainGeometry& g, const ChainInput& in) {
  return chain_superposition(g, in, angles(g, in.shoulder, in.elbow));
}
inline ChainOutput chain_exact(const ChainGeometry& g, const ChainInput& in) {
  return chain_exact(g, in, angles(g, in.shoulder, in.elbow));
}
inline ChainOutput chain_exact_reference(const ChainGeometry& g, const ChainInput& in) {
  return chain_exact_reference(g, in, angles(g, in.shoulder, in.elbow));
}

// Right-handed rotation about +Y: p_G = Ry(yaw) p_P.
inline Mat3 rot_y(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Mat3 r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}

}  // namespace sf::est
