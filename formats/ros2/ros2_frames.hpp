// SPDX-License-Identifier: Apache-2.0
// The arm's tf tree from one scan, as the exact chain (kinematics.hpp)
// composes it: each transform a translation and a unit quaternion in its
// parent's frame. Shared by the ros2 sink, MCAP bags and their tests.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/channels.hpp>
#include <strainflow/estimation/chain.hpp>
#include <strainflow/estimation/kinematics.hpp>

#include <Eigen/Geometry>

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf::ros2 {

struct Transform {
  Eigen::Vector3d t;
  Eigen::Quaterniond q;
};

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

// The arm's tf tree as robot_state_publisher names a URDF's (each link a
// frame of its own name), with each flexible link's deflected tip between
// it and the next link, "<link>_tip", and the EECP, composed as the exact
// chain composes them (kinematics.hpp): world (z up) -> base link (the
// identity, or turned +90 degrees about x where the base has y up: the
// paper's G); a joint's parent -> child link,
// or a flexible parent -> its tip (at (L,0,0) + d, turned by Exp(r)) ->
// the child (the joint's origin less the tip, turned by the joint, less
// the tip's turn about the joint's axis when it is pinned); the EECP's
// link (or its tip) -> eecp. A tip's frame is its beam's, deflected: its
// x along the beam (which may run along any axis of its link).
class AnyArmTf {
 public:
  struct Edge {
    std::string parent, child;
  };
  // `world`, `eecp`: those frames' ids. Refused: a link whose name is no
  // tf frame id, or a tip or EECP frame that is also a link's name.
  AnyArmTf(const sf_robot& r, const std::string& world, const std::string& eecp)
      : chain_(sf::est::KinChain::of(r)),
        mount_(sf::y_up(r) ? Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                           : Eigen::Quaterniond::Identity()) {
    beam_of_.assign(chain_.joint_list().size(), -1);
    for (size_t f = 0; f < chain_.flexible(); ++f)
      if (const int c = chain_.beam_carrier(static_cast<int>(f)); c >= 0)
        beam_of_[static_cast<size_t>(c)] = static_cast<int>(f);
    std::vector<std::string> links = {r.base_link};
    for (const sf_joint* j : sf::joints(r)) links.push_back(j->child);
    auto link_frame = [&](const std::string& name) {
      if (const std::string why = sf::channels::frame_id_error(name); !why.empty())
        throw std::invalid_argument("the URDF link '" + name + "' is " + why + ": no tf frame can have its name");
      return name;
    };
    auto new_frame = [&](const std::string& name, const std::string& what) {
      for (const auto& l : links)
        if (l == name) throw std::invalid_argument(what + " would be '" + name + "', a URDF link's name already");
      return name;
    };
    edges_.push_back({world, link_frame(r.base_link)});
    for (const sf_joint* j : sf::joints(r)) {
      if (j->on_flexible >= 0) {
        const std::string tip =
            new_frame(std::string(j->parent) + "_tip", std::string("the deflected tip's frame of ") + j->parent);
        edges_.push_back({link_frame(j->parent), tip});
        edges_.push_back({tip, link_frame(j->child)});
      } else {
        edges_.push_back({link_frame(j->parent), link_frame(j->child)});
      }
    }
    const std::string end = new_frame(eecp, "the EECP's frame");
    if (r.eecp_on_flexible >= 0) {
      const std::string tip =
          new_frame(std::string(r.eecp_link) + "_tip", std::string("the deflected tip's frame of ") + r.eecp_link);
      edges_.push_back({link_frame(r.eecp_link), tip});
      edges_.push_back({tip, end});
    } else {
      edges_.push_back({link_frame(r.eecp_link), end});
    }
  }

  const std::vector<Edge>& edges() const { return edges_; }

  // One transform per edge, in edges()' order. `q`: each moving joint's
  // value (chain order); `tips`: each flexible link's u v w tx ty tz.
  void transforms(const double* q, const std::array<double, sf::channels::kTipQuantities>* tips,
                  std::vector<Transform>& out) const {
    using Eigen::Matrix3d;
    using Eigen::Quaterniond;
    using Eigen::Vector3d;
    namespace ch = sf::channels;
    out.clear();
    out.push_back({Vector3d::Zero(), mount_});
    size_t qi = 0;
    // A flexible link's tip: its edge, and its turn Exp(r).
    auto tip = [&](int f, Matrix3d& full) {
      const auto& v = tips[f];
      const Vector3d r(v[ch::kTipTx], v[ch::kTipTy], v[ch::kTipTz]);
      full = sf::est::exp_matrix(r);
      const Matrix3d& b = chain_.beam(f);
      out.push_back({b * Vector3d(chain_.length(f) + v[ch::kTipU], v[ch::kTipV], v[ch::kTipW]),
                     Quaterniond(b * full).normalized()});
      return r;
    };
    using J = sf::est::KinJoint;
    size_t k = 0;
    for (const J& j : chain_.joint_list()) {
      Matrix3d m = j.r0;  // the joint's frame, in the frame the edge starts from
      Vector3d t = j.p0;
      if (j.on_flex >= 0) {
        Matrix3d full;
        const Vector3d r = tip(j.on_flex, full);
        const Matrix3d turn = j.drop.isZero() ? full : sf::est::exp_matrix(r - r.dot(j.drop) * j.drop);
        m = full.transpose() * turn * j.r0;
        t = j.p0 - Vector3d(chain_.length(j.on_flex), 0, 0);
      }
      if (j.type == J::kRevolute)
        m = m * sf::est::axis_rotation(j.axis, sf::est::KinChain::value(j, q, qi));
      else if (j.type == J::kPrismatic)
        t += m * j.axis * sf::est::KinChain::value(j, q, qi);
      if (const int f = beam_of_[k++]; f >= 0) m = m * chain_.beam(f).transpose();
      out.push_back({t, Quaterniond(m).normalized()});
    }
    Vector3d t = chain_.eecp_offset();
    if (const int f = chain_.eecp_flexible(); f >= 0) {
      Matrix3d full;
      tip(f, full);
      t -= Vector3d(chain_.length(f), 0, 0);
    }
    out.push_back({t, Quaterniond::Identity()});
  }

 private:
  std::vector<Edge> edges_;
  sf::est::KinChain chain_;   // the joints as the chain reads them: one reading of the URDF's
  Eigen::Quaterniond mount_;  // world -> base link
  // Per joint, the flexible link it carries when the chain turned that
  // link's beam (its frame is then the beam's: the tf edge turns back by
  // B^T to the URDF's link frame), else -1.
  std::vector<int> beam_of_;
};

}  // namespace sf::ros2
