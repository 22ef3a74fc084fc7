// SPDX-License-Identifier: Apache-2.0
#include "robot_beam.hpp"

#include <strainflow/arm.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace sf {
namespace {

using V3 = std::array<double, 3>;
double dot3(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross3(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
std::string vec_text(const V3& v) {
  return "[" + short_number(v[0]) + ", " + short_number(v[1]) + ", " + short_number(v[2]) + "]";
}

// A direction [x, y, z] at `key` of map `v`, normalised; false if absent.
bool direction(const Source& src, const Value& v, const std::string& path, const char* key, V3& out) {
  const Value& d = v[key];
  if (!d.defined()) return false;
  const std::string p = path + "." + key;
  if (!d.is_list() || d.size() != 3) src.fail(d, p, "expected a direction [x, y, z] in the link's frame");
  for (size_t i = 0; i < 3; ++i) {
    out[i] = value_number(src, d[i], p + "[" + std::to_string(i) + "]");
    if (std::fabs(out[i]) > 1e6) src.fail(d[i], p, "a component of more than 1e6");
  }
  const double n = std::hypot(out[0], out[1], out[2]);
  if (!(n > 1e-9)) src.fail(d, p, "a direction of zero length");
  for (double& c : out) c /= n;
  return true;
}

}  // namespace

// A flexible link's beam frame (docs/robots.md, "The beam"): its axis is
// the sidecar's `axis`, or the axis of the link's frame (+-x, +-y, +-z)
// that `tip` (the next joint's origin or the EECP, in the link's frame)
// lies mostly along; its +y face is `face_y` made square to the axis, or
// the link's +y turned by the smallest rotation taking +x onto the axis
// (by 180 degrees about z for -x), so that a beam along +x keeps its
// link's faces. Returns the span, tip's component along the axis.
double beam_frame(const Source& src, const Value& v, const std::string& path, const double* tip,
                  const std::string& tip_name, FlexibleLink& f) {
  const V3 o = {tip[0], tip[1], tip[2]};
  V3 a = {1, 0, 0};
  f.axis_given = direction(src, v, path, "axis", a);
  if (!f.axis_given) {
    int k = 0;
    for (int i = 1; i < 3; ++i)
      if (std::fabs(o[static_cast<size_t>(i)]) > std::fabs(o[static_cast<size_t>(k)])) k = i;
    if (o[static_cast<size_t>(k)] != 0)
      a = {0, 0, 0}, a[static_cast<size_t>(k)] = o[static_cast<size_t>(k)] > 0 ? 1 : -1;
  }
  V3 y;
  if (V3 given; direction(src, v, path, "face_y", given)) {
    const double along = dot3(given, a);
    y = {given[0] - along * a[0], given[1] - along * a[1], given[2] - along * a[2]};
    const double n = std::hypot(y[0], y[1], y[2]);
    if (!(n > 1e-6))
      src.fail(v["face_y"], path + ".face_y", "the +y face's direction lies along the beam's axis " + vec_text(a));
    for (double& c : y) c /= n;
  } else if (a[0] == -1) {
    y = {0, -1, 0};
  } else {
    // R e_y for R = I + [c]x + [c]x^2 / (1 + a_x), c = e_x x a: the smallest turn.
    y = {-a[1], 1 - a[1] * a[1] / (1 + a[0]), -a[1] * a[2] / (1 + a[0])};
  }
  V3 z = cross3(a, y);
  for (V3* v : {&a, &y, &z})
    for (double& c : *v) c += 0.0;  // no -0 in what validate prints
  for (int r = 0; r < 3; ++r) {
    const size_t i = static_cast<size_t>(r);
    f.beam[3 * r] = a[i], f.beam[3 * r + 1] = y[i], f.beam[3 * r + 2] = z[i];
  }
  const double span = dot3(o, a);
  if (!v["length"].defined() && !(span > 0))
    src.fail(v["axis"].defined() ? v["axis"] : v, path,
             tip_name + " at " + vec_text(o) +
                 (o == V3{0, 0, 0} ? " is at the link's origin" : " lies behind the link") + " along the beam's axis " +
                 vec_text(a) +
                 ": the beam has no span; give the link's `axis` (the direction it runs in, in its frame) and "
                 "`length`");
  return span;
}

// The rigid lever from the beam's tip to what it carries: refused where it
// is longer than the beam (the link is then not a beam along that axis).
void beam_lever(const Source& src, const Value& v, const std::string& path, const double* tip,
                const std::string& tip_name, FlexibleLink& f) {
  const double L = f.geometry.length;
  const V3 a = {f.beam[0], f.beam[3], f.beam[6]};
  for (int i = 0; i < 3; ++i) f.lever[i] = tip[i] - L * a[static_cast<size_t>(i)];
  const double n = std::hypot(f.lever[0], f.lever[1], f.lever[2]);
  if (n > L)
    src.fail(v["length"].defined() ? v["length"] : v, path,
             tip_name + " is " + short_number(n) + " m from the beam's tip, more than the beam's " + short_number(L) +
                 " m along " + vec_text(a) +
                 ": give the link's `axis` (the direction it runs in) and `length`, or put a fixed joint where "
                 "the beam ends and make the rest a rigid link of its own");
}

// What loads the beam: the URDF's <inertial> mass of the link spread along
// its length where it has one (then no point mass of it), else its
// density times its section's area.
void beam_mass(const UrdfTree& t, RobotJoint& carrier, FlexibleLink& f) {
  f.kg_per_m = section_kg_per_m(f.geometry, f.material.density);
  f.urdf_mass = false;
  if (const auto it = t.inertials.find(f.link); it != t.inertials.end()) {
    f.kg_per_m = it->second.mass / f.geometry.length;
    f.urdf_mass = true;
  }
  carrier.child_mass = 0;
}

// Each chain joint's child link's <inertial> mass, as a point at its
// centre of mass (flexible links' are spread along them: beam_mass), and
// the masses of the links off the chain, which load nothing.
void chain_masses(const UrdfTree& t, RobotModel& m) {
  for (auto& j : m.chain)
    if (const auto it = t.inertials.find(j.child); it != t.inertials.end()) {
      j.child_mass = it->second.mass;
      std::copy(it->second.com, it->second.com + 3, j.child_com);
    }
  m.ignored_mass = 0;
  for (const auto& l : m.ignored)
    if (const auto it = t.inertials.find(l); it != t.inertials.end()) m.ignored_mass += it->second.mass;
}

}  // namespace sf
