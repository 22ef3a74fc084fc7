// SPDX-License-Identifier: Apache-2.0
// What a channel is, by its name and the robot (docs/robots.md): its SI
// unit, and the group a recording's HDF5 export files it under. The file
// formats ask here rather than knowing any robot's names themselves.
#pragma once

#include <strainflow/robot.h>
#include <strainflow/channels.hpp>

#include <string>

namespace sf::channels {

// A strain channel of any robot, by the pattern its name follows:
// <link>_s<k>_g<1-4>, <link>_r{p,n}_e{0,45,90}.
inline bool is_strain(const std::string& ch) {
  auto digits = [&](size_t from, size_t to) {
    if (from >= to) return false;
    for (size_t i = from; i < to; ++i)
      if (ch[i] < '0' || ch[i] > '9') return false;
    return true;
  };
  const size_t g = ch.rfind("_g");
  if (g != std::string::npos && g + 3 == ch.size() && ch[g + 2] >= '1' && ch[g + 2] <= '4') {
    const size_t s = ch.rfind("_s", g);
    if (s != std::string::npos && s > 0 && digits(s + 2, g)) return true;
  }
  for (const char* r : {"_rp_e", "_rn_e"}) {
    const size_t at = ch.rfind(r);
    if (at == std::string::npos || at == 0) continue;
    const std::string e = ch.substr(at + 5);
    if (e == "0" || e == "45" || e == "90") return true;
  }
  return false;
}

// A moving joint's position channel of `robot`: "rad" (revolute), "m"
// (prismatic), or "" (not one, or no robot known).
inline std::string joint_unit(const std::string& ch, const sf_robot* robot) {
  if (!robot) return "";
  for (uint32_t k = 0; k < robot->n_joints; ++k) {
    const sf_joint& j = *sf_robot_joint(robot, k);
    if (j.type != SF_JOINT_FIXED && ch == j.channel) return j.type == SF_JOINT_PRISMATIC ? "m" : "rad";
  }
  return "";
}

inline bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

// The SI unit of a board's or the sim's channel (time, a joint of the
// robot where one is given, an actuator's stroke, a truth, a strain); ""
// for what a stage computes.
inline std::string unit_of(const std::string& ch, const sf_robot* robot = nullptr) {
  if (ch == "t") return "s";
  if (const std::string j = joint_unit(ch, robot); !j.empty()) return j;
  if (starts_with(ch, "act_") || starts_with(ch, "true_")) return "m";
  if (is_strain(ch)) return "m/m";
  return "";
}

// What the stages compute, by the names they give it: the EECP's x .. rz,
// a chain's joint positions (p_<joint>_x ..; older recordings' names for
// the paper's arm too), each link's tip <prefix>_u .. _tz.
inline bool is_estimate(const std::string& ch) {
  for (const auto& c : eecp_outputs())
    if (ch == c) return true;
  if (starts_with(ch, "p_")) return true;
  for (const char* p : kOldEstimatePrefix)  // an older recording's
    if (starts_with(ch, p)) return true;
  for (const char* t : kTipNames) {
    const std::string s = std::string("_") + t;
    if (ch.size() > s.size() && ch.compare(ch.size() - s.size(), s.size(), s) == 0) return true;
  }
  return false;
}

// A recording's channel's group in an HDF5 export: time, strains, joints
// (an angle or a length by the recording's `unit`, an actuator's stroke),
// estimates, or other (truths, anything else).
inline std::string group_of(const std::string& ch, const std::string& unit) {
  if (ch == "t") return "time";
  if (starts_with(ch, "true_")) return "other";
  if (is_strain(ch)) return "strains";
  if (starts_with(ch, "act_") || unit == "rad" || unit == "m") return "joints";
  if (is_estimate(ch)) return "estimates";
  return "other";
}

}  // namespace sf::channels
