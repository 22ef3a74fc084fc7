// SPDX-License-Identifier: Apache-2.0
// The arm's geometry for /arm and /scene: through its joints, by its own
// chain at the scan's joint values.
#include <strainflow/channels.hpp>

#include <cmath>

#include "encode.hpp"

namespace sf::view {

namespace {

using P6 = ArmPoint;

// A link from a to b: the chord of the undeflected link, and the
// deflection going from a's to b's; along a flexible link, along the shape
// of a cantilever under a tip load, (3 s^2 - s^3) / 2 (docs/model.md's
// beam, closed form); a rigid link stays straight.
std::vector<P6> link_points(const P6& a, const P6& b, bool flexible = true) {
  std::vector<P6> out;
  const int n = flexible ? kLinkSegments : 1;
  for (int j = 0; j <= n; ++j) {
    const double s = static_cast<double>(j) / n;
    const double h = flexible ? (3 * s * s - s * s * s) / 2 : s;
    P6 p;
    for (int c = 0; c < 3; ++c) {
      p[c] = a[c] + s * (b[c] - a[c]);
      p[3 + c] = a[3 + c] + h * (b[3 + c] - a[3 + c]);
    }
    out.push_back(p);
  }
  return out;
}

// Through every joint's origin, base to EECP, in the base
// link's frame; the undeflected origins from the chain at the scan's joint
// values with no tip values, the deflections the difference. A link of
// no length (two joints at one origin) is left out.
ArmGeometry any_arm_geometry(const Layout& l, const double* row) {
  using sf::est::Vec3;
  const ArmShape& s = *l.shape;
  std::vector<double> q(l.joints.size());
  for (size_t k = 0; k < q.size(); ++k) q[k] = row[l.joints[k]];
  const std::vector<Vec3> none(s.chain.flexible(), Vec3::Zero());
  sf::est::KinChain::Output nominal;
  s.chain.exact({q.data(), none.data(), none.data()}, nominal);
  ArmGeometry g;
  P6 prev{0, 0, 0, 0, 0, 0};
  auto reach = [&](const Vec3& at, const int* cols, size_t k) {
    P6 p;
    for (int c = 0; c < 3; ++c) p[c] = at[c], p[3 + c] = row[cols[c]] - at[c];
    if ((Vec3(p[0], p[1], p[2]) - Vec3(prev[0], prev[1], prev[2])).norm() > 1e-9)
      g.links.push_back({s.link[k], s.flexible[k] != 0, link_points(prev, p, s.flexible[k] != 0)});
    prev = p;
  };
  for (size_t j = 0; j < s.chain.joints(); ++j) reach(nominal.joint[j], &l.chain[3 * j], j);
  reach(nominal.eecp, l.eecp.data(), s.chain.joints());
  return g;
}

}  // namespace

bool draws_arm(const Layout& l) {
  if (l.chain.empty() || !l.shape) return false;
  return l.eecp.size() >= 3 && l.joints.size() == l.shape->chain.moving() &&
         l.chain.size() == 3 * l.shape->chain.joints();
}

std::vector<ArmPoint> whole_arm(const ArmGeometry& g) {
  std::vector<P6> all;
  for (const ArmLink& k : g.links) all.insert(all.end(), k.points.begin() + (all.empty() ? 0 : 1), k.points.end());
  return all;
}

ArmShape ArmShape::of(const sf_robot& r) {
  ArmShape s{sf::est::KinChain::of(r), {}, {}};
  for (const sf_joint* j : sf::joints(r)) {
    s.link.push_back(j->parent);
    s.flexible.push_back(j->on_flexible >= 0);
  }
  s.link.push_back(r.eecp_link);
  s.flexible.push_back(r.eecp_on_flexible >= 0);
  return s;
}

ArmGeometry arm_geometry(const Layout& l, const double* row) {
  if (!draws_arm(l)) return {};
  return any_arm_geometry(l, row);
}

}  // namespace sf::view
