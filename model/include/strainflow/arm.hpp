// SPDX-License-Identifier: Apache-2.0
// The robot of ABI 2.x (abi.h's sf_robot) for C++ plugins: its joints,
// flexible links and actuators as ranges, which way is up and its tf
// frames' names.
#pragma once

#include <strainflow/robot.h>
#include <strainflow/section.hpp>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace sf {

inline std::vector<const sf_joint*> joints(const sf_robot& r) {
  std::vector<const sf_joint*> v;
  for (uint32_t i = 0; i < r.n_joints; ++i) v.push_back(sf_robot_joint(&r, i));
  return v;
}
inline std::vector<const sf_flexible_link*> flexible_links(const sf_robot& r) {
  std::vector<const sf_flexible_link*> v;
  for (uint32_t i = 0; i < r.n_flexible; ++i) v.push_back(sf_robot_flexible(&r, i));
  return v;
}
inline std::vector<const sf_actuator*> actuators(const sf_robot& r) {
  std::vector<const sf_actuator*> v;
  for (uint32_t i = 0; i < r.n_actuators; ++i) v.push_back(sf_robot_actuator(&r, i));
  return v;
}
// A joint that takes its value from another's (URDF <mimic>, ABI 2.3):
// multiplier x that one's + offset. It has no channel.
inline bool mimics(const sf_robot& r, const sf_joint& j);
// A moving joint whose value a channel gives (not a mimic).
inline bool channelled(const sf_robot& r, const sf_joint& j) { return j.type != SF_JOINT_FIXED && !mimics(r, j); }
// The channel of each channelled joint, in chain order.
inline std::vector<std::string> joint_channels(const sf_robot& r) {
  std::vector<std::string> v;
  for (const sf_joint* j : joints(r))
    if (channelled(r, *j)) v.push_back(j->channel);
  return v;
}
inline std::vector<std::string> actuator_channels(const sf_robot& r) {
  std::vector<std::string> v;
  for (const sf_actuator* a : actuators(r)) v.push_back(std::string("act_") + a->name);
  return v;
}

// Which of the base link's axes points up: +z or +y (ABI 2.2; +z from an
// older host).
inline std::array<double, 3> up_of(const sf_robot& r) {
  if (r.struct_size < sizeof(sf_robot) || (r.up[0] == 0 && r.up[1] == 0 && r.up[2] == 0)) return {0, 0, 1};
  return {r.up[0], r.up[1], r.up[2]};
}
inline bool y_up(const sf_robot& r) { return up_of(r)[1] == 1; }
// The tf frame ids of the world the base stands in and of the EECP.
inline std::string world_frame(const sf_robot& r) {
  return r.struct_size >= sizeof(sf_robot) && r.world_frame ? r.world_frame : "world";
}
inline std::string eecp_frame(const sf_robot& r) {
  return r.struct_size >= sizeof(sf_robot) && r.eecp_frame ? r.eecp_frame : "eecp";
}

// ABI 2.3's appended fields, where the host's strides have them.
inline bool has_2_3(const sf_robot& r) {
  return r.flexible_stride >= offsetof(sf_flexible_link, kg_per_m) + sizeof(double) &&
         r.joint_stride >= offsetof(sf_joint, mimic_offset) + sizeof(double);
}
// A flexible link's beam frame in its link's frame, row-major (column 0
// the beam's axis, 1 its +y, 2 its +z): the identity from an older host.
inline std::array<double, 9> beam_of(const sf_robot& r, const sf_flexible_link& f) {
  if (!has_2_3(r)) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 9> b;
  for (int k = 0; k < 9; ++k) b[static_cast<size_t>(k)] = f.beam[k];
  return b;
}
inline bool beam_along_x(const sf_robot& r, const sf_flexible_link& f) {
  return beam_of(r, f) == std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1};
}
// A section's mass per length at `density`: its area (a tube's walls) times it.
inline double section_kg_per_m(const sf_link_geometry& g, double density) {
  return density * section::bending(g.h, g.b, g.wall).area;
}
// The mass per length that loads a flexible link (an older host's: its
// density times its section's area).
inline double kg_per_m(const sf_robot& r, const sf_flexible_link& f) {
  return has_2_3(r) ? f.kg_per_m : section_kg_per_m(f.geometry, f.material.density);
}
inline bool mimics(const sf_robot& r, const sf_joint& j) { return has_2_3(r) && j.mimic >= 0; }
// Per joint of the chain: its index among the channelled joints (the
// values a chain takes), or -1 (fixed, or a mimic).
inline std::vector<int> joint_inputs(const sf_robot& r) {
  std::vector<int> v;
  int k = 0;
  for (const sf_joint* j : joints(r)) v.push_back(channelled(r, *j) ? k++ : -1);
  return v;
}

// A joint's URDF limits: false where it has none (or the host is older).
inline bool limits_of(const sf_robot& r, const sf_joint& j, double& lower, double& upper) {
  if (!has_2_3(r) || !j.limited) return false;
  lower = j.lower, upper = j.upper;
  return true;
}
// The child link's point mass (kg; 0 for none) and its centre of mass in
// the child's frame.
inline double child_mass_of(const sf_robot& r, const sf_joint& j, std::array<double, 3>& com) {
  com = {0, 0, 0};
  if (!has_2_3(r)) return 0;
  com = {j.child_com[0], j.child_com[1], j.child_com[2]};
  return j.child_mass;
}

}  // namespace sf
