// SPDX-License-Identifier: Apache-2.0
// Rigid-body motion along any serial chain (docs/robots.md, "The chain"):
// joint transforms as a URDF gives them, composed with each flexible
// link's tip deflection and rotation, to the deflected joint positions,
// the EECP's position, its deflection and its rotation vector, in the base
// link's frame. chain.hpp is the same for the paper's arm, written out for
// its shape (and faster for it); this one takes any arm.
//
// A flexible link is a beam along its beam frame's +x from its joint, of
// length L; its tip values (u, v, w) and (tx, ty, tz) are in that frame.
// The chain composes in beam frames: of() turns the joint that carries a
// beam by the beam frame B (r0 B, its axis B^T a) and what its tip carries
// back (B^T o, B^T r0), so that a link's frame is its beam's from its
// joint to its tip, and the frames beyond are the URDF's. The next joint's
// origin (or the EECP) is fixed to the tip: at o in the beam's frame, it
// moves to (L,0,0) + d + Exp(r) (o - (L,0,0)), and the joint's
// frame turns by Exp(r'), where r' = r unless the joint is pinned, when
// the component of r about the joint's own axis is dropped (a pin passes
// no moment about it: docs/model.md eq. 5.1, m = (1, 1, 0), generalised).
#pragma once

#include <strainflow/abi.h>
#include <strainflow/arm.hpp>
#include <strainflow/estimation/chain.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace sf::est {

struct KinJoint {
  enum Type { kFixed, kRevolute, kPrismatic } type = kFixed;
  Mat3 r0 = Mat3::Identity();  // origin rotation: parent link frame -> joint frame (URDF rpy)
  Vec3 p0 = Vec3::Zero();      // origin, in the parent link's frame
  Vec3 axis = Vec3::UnitX();   // unit, in the joint frame
  int on_flex = -1;            // the flexible link whose tip carries it (its parent), else -1
  Vec3 drop = Vec3::Zero();    // pinned: the axis (in that link's frame) whose rotation component it drops
  bool turned = false;         // r0 is not the identity
  bool actuated = false;       // an actuator (add_actuator) turns it too
  int master = -1;             // a mimic: the input (channelled joint) whose value it takes, else -1
  double mult = 1, off = 0;    // a mimic's value: mult x the master's + off
};

struct KinFlex {
  double length = 0;
  Mat3 beam = Mat3::Identity();  // the beam frame in its link's frame
  int carrier = -1;              // the joint whose child it is (of()), or -1
};

// An actuator (a hydraulic cylinder): its stroke change turns the revolute
// joint it drives by actuator_dphi (docs/model.md eq. 5.2) on top of what
// the joint's encoder reads; the nominal chain keeps the encoder's angle.
struct KinActuator {
  size_t moving = 0;  // the joint's index among the moving joints
  sf_actuator_geometry geometry{};
};

// URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
inline Mat3 rpy_matrix(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Vec3::UnitZ()) * Eigen::AngleAxisd(p, Vec3::UnitY()) *
          Eigen::AngleAxisd(r, Vec3::UnitX()))
      .toRotationMatrix();
}

// Rotation by q about unit axis a (Rodrigues: c I + s [a]x + (1 - c) a a^T).
inline Mat3 axis_rotation(const Vec3& a, double q) {
  double s, c;
  sincos_fast(q, s, c);
  const double v = 1 - c;
  Mat3 r;
  r << c + v * a.x() * a.x(), v * a.x() * a.y() - s * a.z(), v * a.x() * a.z() + s * a.y(),  //
      v * a.x() * a.y() + s * a.z(), c + v * a.y() * a.y(), v * a.y() * a.z() - s * a.x(),   //
      v * a.x() * a.z() - s * a.y(), v * a.y() * a.z() + s * a.x(), c + v * a.z() * a.z();
  return r;
}

// The rotation vector of A B^T (A, B rotations, column-major as Eigen's:
// a[i + 3 j] is row i, column j): the EECP's deflected frame against its
// nominal one. Where the turn is small (sin^2 < 1e-3 and cos > 0: below
// 31 mrad, every real arm's deflection) from the skew part s = sin(t) u by
// asin(s) / s's series (its first omitted term below 2e-20), branch-free so
// that a block of it vectorizes; otherwise through Eigen's AngleAxis.
// `small` says which: KinBlock runs a block by the series alone when
// every scan of it is small, and this function is the same bits.
inline constexpr double kLogSeriesS2 = 1e-3;
struct RelTurn {
  double vx, vy, vz, s2, tr;  // the skew part, its squared norm, the trace
};
template <class A, class B>
STRAINFLOW_INLINE RelTurn rel_turn(const A& a, const B& b) {
  // (A B^T)_ij = sum_k a[i + 3 k] b[j + 3 k], summed as Eigen sums three products.
  const auto d = [&](int i, int j) { return a[i] * b[j] + (a[i + 3] * b[j + 3] + a[i + 6] * b[j + 6]); };
  RelTurn t;
  t.vx = 0.5 * (d(2, 1) - d(1, 2));
  t.vy = 0.5 * (d(0, 2) - d(2, 0));
  t.vz = 0.5 * (d(1, 0) - d(0, 1));
  t.s2 = t.vx * t.vx + (t.vy * t.vy + t.vz * t.vz);
  t.tr = d(0, 0) + (d(1, 1) + d(2, 2));
  return t;
}
STRAINFLOW_INLINE bool rel_small(const RelTurn& t) { return t.s2 < kLogSeriesS2 && t.tr > 1; }
// asin(s) / s from s^2, s^2 < 1e-3.
STRAINFLOW_INLINE double asin_over(double s2) {
  return 1 + s2 * (1.0 / 6 + s2 * (3.0 / 40 + s2 * (5.0 / 112 + s2 * (35.0 / 1152 + s2 * (63.0 / 2816)))));
}
inline Vec3 rotation_between(const Mat3& a, const Mat3& b) {
  const RelTurn t = rel_turn(a.data(), b.data());
  if (rel_small(t)) {
    const double f = asin_over(t.s2);
    return {f * t.vx, f * t.vy, f * t.vz};
  }
  return log_so3(a * b.transpose());
}

// Exp(w) as a matrix, Rodrigues' coefficients by their series where the
// angle is small (a tip's rotation: milliradians), as chain.hpp's.
inline Mat3 exp_matrix(const Vec3& w) {
  const ExpCoef k = exp_coef(w.squaredNorm());
  Mat3 r;
  const double xx = w.x() * w.x(), yy = w.y() * w.y(), zz = w.z() * w.z();
  const double xy = w.x() * w.y(), xz = w.x() * w.z(), yz = w.y() * w.z();
  r << 1 - k.b * (yy + zz), k.b * xy - k.a * w.z(), k.b * xz + k.a * w.y(),  //
      k.b * xy + k.a * w.z(), 1 - k.b * (xx + zz), k.b * yz - k.a * w.x(),   //
      k.b * xz - k.a * w.y(), k.b * yz + k.a * w.x(), 1 - k.b * (xx + yy);
  return r;
}

// A flexible link's beam frame in its link's frame (robot.h's row-major
// beam; the identity from an older host).
inline Mat3 beam_matrix(const sf_robot& r, const sf_flexible_link& f) {
  const std::array<double, 9> b = sf::beam_of(r, f);
  Mat3 m;
  m << b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8];
  return m;
}

class KinChain {
 public:
  // A robot's chain (ABI 2.0's description): its joints as its URDF gives
  // them, its flexible links, its EECP; its actuators when `actuators`
  // (the chain stage's `actuators: true`).
  static KinChain of(const sf_robot& r, bool actuators = false) {
    KinChain c;
    for (const sf_flexible_link* f : sf::flexible_links(r)) c.add_flexible(f->geometry.length);
    const std::vector<int> inputs = sf::joint_inputs(r);
    for (const sf_joint* j : sf::joints(r)) {
      const auto type = j->type == SF_JOINT_REVOLUTE    ? KinJoint::kRevolute
                        : j->type == SF_JOINT_PRISMATIC ? KinJoint::kPrismatic
                                                        : KinJoint::kFixed;
      if (sf::mimics(r, *j))
        c.add_joint(type, j->xyz, j->rpy, j->axis, j->on_flexible, j->pinned != 0,
                    inputs.at(static_cast<size_t>(j->mimic)), j->mimic_multiplier, j->mimic_offset);
      else
        c.add_joint(type, j->xyz, j->rpy, j->axis, j->on_flexible, j->pinned != 0);
    }
    c.set_eecp(r.eecp_offset, r.eecp_on_flexible);
    for (uint32_t f = 0; f < r.n_flexible; ++f) {
      const sf_flexible_link& fl = *sf_robot_flexible(&r, f);
      if (!sf::beam_along_x(r, fl)) c.turn_beam(static_cast<int>(f), fl.joint, beam_matrix(r, fl));
    }
    if (actuators)
      for (const sf_actuator* a : sf::actuators(r)) c.add_actuator(a->joint, a->geometry);
    return c;
  }
  // Appends an actuator turning joint `joint` (in chain order; revolute).
  void add_actuator(size_t joint, const sf_actuator_geometry& g) {
    if (joint >= joints_.size() || joints_[joint].type != KinJoint::kRevolute || joints_[joint].master >= 0)
      throw std::invalid_argument("an actuator turns a revolute joint of the chain that has an input");
    size_t moving = 0;
    for (size_t k = 0; k < joint; ++k) moving += joints_[k].type != KinJoint::kFixed && joints_[k].master < 0;
    act_.push_back({moving, g});
    joints_[joint].actuated = true;
  }

  // Appends a joint (in chain order). `on_flex`: the index (in add_flexible
  // order) of the flexible link that is this joint's parent, or -1.
  // `master` >= 0: a mimic, whose value is mult x input `master`'s + off
  // (it takes no input of its own).
  void add_joint(KinJoint::Type type, const double xyz[3], const double rpy[3], const double axis[3], int on_flex,
                 bool pinned, int master = -1, double mult = 1, double off = 0) {
    KinJoint j;
    j.type = type;
    j.r0 = rpy_matrix(rpy[0], rpy[1], rpy[2]);
    j.turned = !(rpy[0] == 0 && rpy[1] == 0 && rpy[2] == 0);
    j.p0 = Vec3(xyz[0], xyz[1], xyz[2]);
    j.axis = Vec3(axis[0], axis[1], axis[2]);
    j.on_flex = on_flex;
    if (pinned) j.drop = j.r0 * j.axis;  // the joint's axis in the flexible link's frame
    if (type != KinJoint::kFixed && master >= 0) {
      j.master = master, j.mult = mult, j.off = off;
    } else if (type != KinJoint::kFixed) {
      ++moving_;
    }
    joints_.push_back(j);
  }
  // Appends a flexible link; returns its index.
  int add_flexible(double length) {
    flex_.push_back({length});
    return static_cast<int>(flex_.size()) - 1;
  }
  // Flexible link `flex`, the child of joint `carrier`, is a beam along
  // beam frame `b` (in the link's frame): the carrier's frame becomes the
  // beam's, and what the link carries is given in it. Call after the
  // joints and the EECP are added.
  void turn_beam(int flex, size_t carrier, const Mat3& b) {
    if (carrier >= joints_.size()) throw std::invalid_argument("a beam's joint is not on the chain");
    KinFlex& f = flex_[static_cast<size_t>(flex)];
    f.beam = b;
    f.carrier = static_cast<int>(carrier);
    KinJoint& c = joints_[carrier];
    c.r0 = c.r0 * b;
    c.axis = b.transpose() * c.axis;
    c.turned = true;
    for (KinJoint& j : joints_) {
      if (j.on_flex != flex) continue;
      j.p0 = b.transpose() * j.p0;
      j.r0 = b.transpose() * j.r0;
      j.turned = true;
      if (!j.drop.isZero()) j.drop = j.r0 * j.axis;
    }
    if (eecp_flex_ == flex) eecp_ = b.transpose() * eecp_;
  }
  // The EECP: `offset` in the last joint's child link, which is flexible
  // link `on_flex` (or -1).
  void set_eecp(const double offset[3], int on_flex) {
    eecp_ = Vec3(offset[0], offset[1], offset[2]);
    eecp_flex_ = on_flex;
  }

  size_t joints() const { return joints_.size(); }
  size_t moving() const { return moving_; }
  size_t flexible() const { return flex_.size(); }
  size_t actuated() const { return act_.size(); }
  const std::vector<KinActuator>& actuator_list() const { return act_; }
  // The chain as read, for what composes its frames another way (the ros2
  // sink's tf tree): the joints in chain order, a flexible link's length,
  // the EECP's offset and the flexible link carrying it (or -1).
  const std::vector<KinJoint>& joint_list() const { return joints_; }
  double length(int flex) const { return flex_[static_cast<size_t>(flex)].length; }
  // A flexible link's beam frame in its link's frame, and the joint whose
  // child it is when turn_beam() turned it (else -1: the identity).
  const Mat3& beam(int flex) const { return flex_[static_cast<size_t>(flex)].beam; }
  int beam_carrier(int flex) const { return flex_[static_cast<size_t>(flex)].carrier; }
  const Vec3& eecp_offset() const { return eecp_; }
  int eecp_flexible() const { return eecp_flex_; }

  struct Input {
    const double* q;                 // the joints' inputs (moving joints but mimics), in chain order (rad, m)
    const Vec3* d;                   // per flexible link: tip displacement (u, v, w), link frame
    const Vec3* r;                   // per flexible link: tip rotation (tx, ty, tz), link frame
    const double* stroke = nullptr;  // per actuator (add_actuator order): stroke change (m)
  };
  struct Output {
    std::vector<Vec3> joint;  // each joint's deflected origin
    Vec3 eecp, deflection, rotation;
  };

  // Rotations composed exactly.
  void exact(const Input& in, Output& out) const { compose(in, out); }

  // First order in the tip values (the paper's superposition, eqs.
  // 5.3-5.6, for any chain): the nominal chain, then each flexible link's
  // displacement and rotation carried to every point beyond it.
  void superposition(const Input& in, Output& out) const {
    // The nominal frames, again, with what each flexible link adds: a
    // point P beyond link f moves by D_f + rf x (j_f - tip_f) + rp x (P - j_f),
    // with j_f the point its tip carries (the next joint or the EECP). Sums
    // of A = D + rf x (j - tip) - rp x j and B = rp make it A + B x P.
    Vec3 a = Vec3::Zero(), b = Vec3::Zero();
    Mat3 rot = Mat3::Identity();
    Vec3 pos = Vec3::Zero();
    size_t qi = 0;
    out.joint.resize(joints_.size());
    auto carry = [&](int f, const Vec3& local, const Vec3& drop) {
      const Vec3 tip = pos + rot * Vec3(flex_[static_cast<size_t>(f)].length, 0, 0);
      const Vec3 j = pos + rot * local;
      const Vec3 d = rot * in.d[f], rf = rot * in.r[f];
      const Vec3 rp = drop.isZero() ? rf : Vec3(rot * (in.r[f] - in.r[f].dot(drop) * drop));
      a += d + rf.cross(j - tip) - rp.cross(j);
      b += rp;
    };
    for (size_t k = 0; k < joints_.size(); ++k) {
      const KinJoint& jt = joints_[k];
      if (jt.on_flex >= 0) carry(jt.on_flex, jt.p0, jt.drop);
      pos = pos + rot * jt.p0;
      if (jt.turned) rot = rot * jt.r0;
      out.joint[k] = pos + a + b.cross(pos);
      // An actuator's turn dphi about the joint's axis at its origin: a
      // point P beyond it moves by w x (P - pos), w = dphi (rot axis).
      if (jt.actuated) {
        const double dphi = actuator_turn(in, qi);
        const Vec3 axis = rot * jt.axis;
        const Vec3 w = axis * dphi;
        a -= w.cross(pos);
        b += w;
      }
      move(jt, in.q, qi, rot, pos);
    }
    if (eecp_flex_ >= 0) carry(eecp_flex_, eecp_, Vec3::Zero());
    const Vec3 p = pos + rot * eecp_;
    out.deflection = a + b.cross(p);
    out.eecp = p + out.deflection;
    out.rotation = b;
  }

 private:
  friend class KinBlock;  // the same chain over a block of scans (kin_block.hpp)
  // `turn`: what actuators add to a revolute joint's angle, or null.
  static void move(const KinJoint& jt, const double* q, size_t& qi, Mat3& rot, Vec3& pos,
                   const double* turn = nullptr) {
    if (jt.type == KinJoint::kRevolute) {
      const double v = value(jt, q, qi);
      rot = rot * axis_rotation(jt.axis, turn ? v + *turn : v);
    } else if (jt.type == KinJoint::kPrismatic) {
      pos = pos + rot * (jt.axis * value(jt, q, qi));
    }
  }

 public:
  // A moving joint's value from the inputs: the next one, or a mimic's
  // from its master's (qi then stays).
  static double value(const KinJoint& jt, const double* q, size_t& qi) {
    return jt.master >= 0 ? jt.mult * q[jt.master] + jt.off : q[qi++];
  }

 private:
  // What the actuators driving moving joint m add to its angle, summed in
  // add_actuator's order.
  double actuator_turn(const Input& in, size_t m) const {
    double t = 0;
    for (size_t a = 0; a < act_.size(); ++a)
      if (act_[a].moving == m) t = t + actuator_dphi(act_[a].geometry, in.q[m], in.stroke[a]);
    return t;
  }

  // The deflected chain's frames to the EECP, and the nominal chain's
  // beside them for the EECP's deflection and rotation.
  void compose(const Input& in, Output& out) const {
    Mat3 rot = Mat3::Identity(), nrot = Mat3::Identity();
    Vec3 pos = Vec3::Zero(), npos = Vec3::Zero();
    size_t qi = 0, nqi = 0;
    out.joint.resize(joints_.size());
    // The tip of flexible link f carries `local` (a joint's origin, or the
    // EECP): its deflected place, and the frame's turn beyond it.
    auto tip_carry = [&](int f, const Vec3& local, const Vec3& drop, Mat3& turn) {
      const Vec3 tip(flex_[static_cast<size_t>(f)].length, 0, 0);
      const Vec3& r = in.r[f];
      const Mat3 full = exp_matrix(r);
      const Vec3 off = local - tip;
      const Vec3 at = off.isZero() ? Vec3(tip + in.d[f]) : Vec3(tip + in.d[f] + full * off);
      turn = drop.isZero() ? full : exp_matrix(r - r.dot(drop) * drop);
      return at;
    };
    for (size_t k = 0; k < joints_.size(); ++k) {
      const KinJoint& jt = joints_[k];
      if (jt.on_flex >= 0) {
        Mat3 turn;
        pos = pos + rot * tip_carry(jt.on_flex, jt.p0, jt.drop, turn);
        rot = jt.turned ? Mat3(rot * turn * jt.r0) : Mat3(rot * turn);
      } else {
        pos = pos + rot * jt.p0;
        if (jt.turned) rot = rot * jt.r0;
      }
      npos = npos + nrot * jt.p0;
      if (jt.turned) nrot = nrot * jt.r0;
      out.joint[k] = pos;
      const double turn = jt.actuated ? actuator_turn(in, qi) : 0;
      move(jt, in.q, qi, rot, pos, jt.actuated ? &turn : nullptr);
      move(jt, in.q, nqi, nrot, npos);
    }
    Vec3 p = pos + rot * eecp_;
    Mat3 re = rot;
    if (eecp_flex_ >= 0) {
      Mat3 turn;
      p = pos + rot * tip_carry(eecp_flex_, eecp_, Vec3::Zero(), turn);
      re = rot * turn;
    }
    const Vec3 np = npos + nrot * eecp_;
    out.eecp = p;
    out.deflection = p - np;
    out.rotation = rotation_between(re, nrot);
  }

  std::vector<KinJoint> joints_;
  std::vector<KinFlex> flex_;
  std::vector<KinActuator> act_;
  Vec3 eecp_ = Vec3::Zero();
  int eecp_flex_ = -1;
  size_t moving_ = 0;
};

}  // namespace sf::est
