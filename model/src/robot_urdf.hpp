// SPDX-License-Identifier: Apache-2.0
// A URDF's kinematic tree, as urdfdom accepts it, with each joint's origin
// and axis as the file writes them and the line of every link and joint.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "robot_model.hpp"

namespace sf {

struct UrdfTree {
  std::string file;
  std::string name;                  // <robot name=...>
  std::string root;                  // the link without a parent
  std::vector<RobotJoint> joints;    // every joint, channel unset
  std::map<std::string, int> links;  // link name -> its line
  struct Inertial {
    double mass = 0, com[3] = {0, 0, 0};  // kg; the centre of mass in the link's frame, m
  };
  std::map<std::string, Inertial> inertials;  // the links that have one
  std::string text;                           // the file's text
};

// Reads and checks `path`: urdfdom must accept it (its refusal is quoted),
// the nesting is bounded, floating and planar joints are refused, every
// axis has a length. Throws ConfigError naming the file and line.
UrdfTree read_urdf(const std::string& path);

// The joints from `base` to `tip`, in order; throws ConfigError if `tip`
// does not descend from `base`. `where` prefixes the messages.
std::vector<RobotJoint> urdf_chain(const UrdfTree& t, const std::string& base, const std::string& tip);

// The links of `t` not on `chain` (nor its base): the branches a serial
// chain to the EECP leaves out.
std::vector<std::string> urdf_off_chain(const UrdfTree& t, const std::vector<RobotJoint>& chain,
                                        const std::string& base);

}  // namespace sf
