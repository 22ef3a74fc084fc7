// SPDX-License-Identifier: Apache-2.0
// The sim's structure, independent of the estimators: section properties,
// its own rotation algebra, loads on a cantilever in its local frame, and
// the clamped-free bending modes (sim.cpp puts them together).
#pragma once

#include <strainflow/abi.h>
#include <strainflow/section.hpp>

#include <array>
#include <cmath>

namespace sf::sim {

// beta_r L of the first two clamped-free bending modes.
inline constexpr double kBetaL[2] = {1.875104068711961, 4.694091132974175};

// Section properties, in the beam's frame. In-plane bending is about its z
// (side h along y), out-of-plane about its y; torsion by Bredt's formulas
// for a tube, Saint-Venant's for a solid rectangle (<strainflow/section.hpp>).
struct Section {
  double area = 0, inertia_z = 0, inertia_y = 0;  // m^2, m^4
  double torsion_j = 0;                           // m^4
  double shear_per_torque = 0;                    // surface shear strain on the +-y faces per N m, times G
};

inline Section section(const sf_link_geometry& g) {
  Section s;
  const sf::section::Bending ben = sf::section::bending(g.h, g.b, g.wall);
  s.area = ben.area;
  s.inertia_z = ben.iz;
  s.inertia_y = ben.iy;
  const sf::section::Torsion tor = sf::section::rectangle(g.h, g.b, g.wall);
  s.torsion_j = tor.j;
  s.shear_per_torque = tor.face_shear;
  return s;
}

// What a set of four gages reads on the +y, +z, -y, -z faces (docs/model.md
// section 2): the axial strain ea, less or plus the bending strain on the
// +-y faces (bend: in-plane curvature times h/2) and on the +-z faces
// (side: out-of-plane curvature times b/2).
inline std::array<double, 4> gage_set_strains(double ea, double bend, double side) {
  return {ea - bend, ea - side, ea + bend, ea + side};
}

// A rosette on the +y face (or the -y face), at z = 0, neutral for
// out-of-plane bending: its elements at 0, 45 and 90 degrees from x toward
// z read ex, (ex + ez) / 2 + gamma_xz / 2 and ez = -nu ex, where gamma is
// the twist's surface shear on +y (the -y face: minus).
inline std::array<double, 3> rosette_strains(bool plus_y, double ea, double bend, double nu, double gamma) {
  const double ex = plus_y ? ea - bend : ea + bend;
  const double ez = -nu * ex, gxz = plus_y ? gamma : -gamma;
  return {ex, (ex + ez) / 2 + gxz / 2, ez};
}

// 3x3 rotations, this file's own (row-major).
struct Mat3 {
  double m[3][3];
};
struct Vec3 {
  double x, y, z;
};
inline Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
  return r;
}
inline Vec3 apply(const Mat3& a, const Vec3& v) {
  return {a.m[0][0] * v.x + a.m[0][1] * v.y + a.m[0][2] * v.z, a.m[1][0] * v.x + a.m[1][1] * v.y + a.m[1][2] * v.z,
          a.m[2][0] * v.x + a.m[2][1] * v.y + a.m[2][2] * v.z};
}
inline Mat3 rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
}
// Rodrigues: the rotation by |v| about v.
inline Mat3 rot_vec(const Vec3& v) {
  const double th = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
  const double a = th > 1e-12 ? std::sin(th) / th : 1.0, b = th > 1e-12 ? (1 - std::cos(th)) / (th * th) : 0.5;
  const double k[3][3] = {{0, -v.z, v.y}, {v.z, 0, -v.x}, {-v.y, v.x, 0}};
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double k2 = 0;
      for (int l = 0; l < 3; ++l) k2 += k[i][l] * k[l][j];
      r.m[i][j] = (i == j ? 1.0 : 0.0) + a * k[i][j] + b * k2;
    }
  return r;
}

// Loads on a cantilever, local frame: uniform q (x: axial, y: transverse),
// at the tip a force (px, py) and moment mz in the plane; a torque tx and
// an out-of-plane moment my, constant along the link.
struct Load {
  double qx, qy, px, py, mz, tx, my;
};

struct Tip {
  double u, v, w;     // local tip deflection
  double tx, ty, tz;  // local tip rotation (twist, -dw/dx, dv/dx)
};

// Weight per length w and tip weight f (both downward, -Y of P), tip
// moment mz, and a couple (C, 0, 0) in P, for a link at absolute angle
// phi: components in its local frame (x along the link, y 90 deg
// counter-clockwise, z = +Z).
inline Load local_load(double phi, double w, double f, double mz, double couple) {
  const double c = std::cos(phi), s = std::sin(phi);
  // Gravity (0, -1) in local coordinates: x = -s, y = -c; the couple's
  // x is (c, s, 0) . (C, 0, 0), its y is (-s, c, 0) . (C, 0, 0).
  return {-w * s, -w * c, -f * s, -f * c, mz, couple * c, -couple * s};
}

// Clamped-free mode r of a link of length L, in the textbook form:
// phi = cosh bx - cos bx - sigma (sinh bx - sin bx), normalised so that
// phi(L) = 1 (its tip deflection); d = 0, 1, 2 for phi, phi', phi''.
inline double mode(int r, double L, double x, int d) {
  const double bl = kBetaL[r], b = bl / L, z = b * x;
  const double sg = (std::cosh(bl) + std::cos(bl)) / (std::sinh(bl) + std::sin(bl));
  const double tip = std::cosh(bl) - std::cos(bl) - sg * (std::sinh(bl) - std::sin(bl));
  double v;
  if (d == 0)
    v = std::cosh(z) - std::cos(z) - sg * (std::sinh(z) - std::sin(z));
  else if (d == 1)
    v = b * (std::sinh(z) + std::sin(z) - sg * (std::cosh(z) - std::cos(z)));
  else
    v = b * b * (std::cosh(z) + std::cos(z) - sg * (std::sinh(z) + std::sin(z)));
  return v / tip;
}

}  // namespace sf::sim
