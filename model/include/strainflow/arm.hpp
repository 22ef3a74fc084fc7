// SPDX-License-Identifier: Apache-2.0
// The robot of ABI 2.x (abi.h's sf_robot) for C++ plugins: its joints,
// flexible links and actuators as ranges, which way is up and its tf
// frames' names.
#pragma once

#include <strainflow/robot.h>

#include <array>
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
// The channel of each moving joint, in chain order.
inline std::vector<std::string> joint_channels(const sf_robot& r) {
  std::vector<std::string> v;
  for (const sf_joint* j : joints(r))
    if (j->type != SF_JOINT_FIXED) v.push_back(j->channel);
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

}  // namespace sf
