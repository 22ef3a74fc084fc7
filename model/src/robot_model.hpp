// SPDX-License-Identifier: Apache-2.0
// A robot as data (docs/robots.md): the serial chain from a base link to
// the end-effector centre point (EECP), read from a URDF, and the flexible
// links on it with their gages, read from the sidecar YAML that names the
// URDF. Any number of revolute, prismatic and fixed joints about any axis;
// any subset of the links flexible (none: a rigid arm).
#pragma once

#include <strainflow/abi.h>
#include <strainflow/paper_arm.h>

#include <string>
#include <vector>

namespace sf {

enum class JointType { kFixed, kRevolute, kPrismatic };

struct RobotJoint {
  std::string name;           // the URDF joint's name
  std::string parent, child;  // link names
  JointType type = JointType::kFixed;
  double xyz[3] = {0, 0, 0};   // origin in the parent link's frame, m
  double rpy[3] = {0, 0, 0};   // rad, URDF order: R = Rz(y) Ry(p) Rx(r)
  double axis[3] = {1, 0, 0};  // unit, in the joint's frame (not fixed joints)
  std::string channel;         // the scan channel of its position ("" for a fixed joint or a mimic)
  int line = 0;                // in the URDF
  bool limited = false;        // the URDF's <limit> lower and upper (revolute, prismatic)
  double lower = 0, upper = 0;
  double child_mass = 0;            // the child link's <inertial> mass, kg (0: none)
  double child_com[3] = {0, 0, 0};  // its centre of mass in the child's frame, m
  std::string mimic;                // the joint whose value it takes (URDF <mimic>), or ""
  double mimic_multiplier = 1, mimic_offset = 0;
  // Moving, with a channel of its own (not fixed, not a mimic).
  bool channelled() const { return type != JointType::kFixed && mimic.empty(); }
};

struct Material {
  double youngs_modulus = 200e9, shear_modulus = 77e9, poisson = 0.30, density = 7850;  // steel
};

// A flexible link: a beam from the joint that carries it (the clamped end)
// along its beam frame's +x for `geometry.length`, with gage faces +y and
// +z of that frame; `beam` is the beam frame in the link's (row-major:
// column 0 the axis, 1 the +y face, 2 the +z face). The next joint on the
// chain is carried by the beam's tip, the rest of its origin beyond the
// span (`lever`) a rigid arm that turns with the tip.
struct FlexibleLink {
  std::string link;    // the URDF link
  std::string prefix;  // its channels' prefix (the link's name unless the sidecar says)
  size_t joint = 0;    // index in the chain of the joint whose child it is
  sf_link_geometry geometry{};
  Material material;
  bool pinned = false;  // the next joint takes none of the tip's rotation about its own axis
  double beam[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double lever[3] = {0, 0, 0};  // from the beam's tip to the point it carries, in the link's frame, m
  double kg_per_m = 0;          // the mass per length that loads it
  bool urdf_mass = false;       // kg_per_m is the URDF's <inertial> mass over the length (else density x area)
  bool axis_given = false, torsion_given = false;  // the sidecar's axis and torsion_depth, over the defaults
};

// A hydraulic cylinder turning a revolute joint (docs/model.md eq. 5.2);
// its stroke is the channel act_<name>.
struct RobotActuator {
  std::string name, joint;
  sf_actuator_geometry geometry{};
};

struct RobotModel {
  std::string name;
  std::string urdf_file;    // "" for a robot file in the paper's own form
  std::string urdf_sha256;  // of the URDF's text as read
  std::string base_link, eecp_link;
  double eecp_offset[3] = {0, 0, 0};   // in the EECP link's frame, m
  std::vector<RobotJoint> chain;       // base to EECP, in order
  std::vector<FlexibleLink> flexible;  // in chain order
  std::vector<RobotActuator> actuators;
  std::vector<std::string> ignored;  // URDF links off the chain (branches)
  double ignored_mass = 0;           // their <inertial> masses, kg: no load of the arm's
  Material material;
  double up[3] = {0, 0, 1};           // the base link's axis that points up (the sidecar's `up:`)
  std::string world_frame = "world";  // tf frame ids (the robot file's `frames:`)
  std::string eecp_frame = "eecp";
};

// The robot's scan, as a driver for it produces one: "t", each moving
// joint's channel in chain order, each actuator's act_<name>, then each
// flexible link's strains (<prefix>_s<k>_g<f>, <prefix>_rp_e0, ...).
std::vector<std::string> scan_layout(const RobotModel& r);

// Every name a graph on this robot may carry, with what it is (`who`, for
// a refusal of a name that would be two things), the kind of node that
// makes it (`maker`, "" where no node does) and the URDF line of the
// joint it belongs to (0 for none). In claiming order.
struct ChannelRole {
  std::string name, who, maker;
  int urdf_line = 0;
};
std::vector<ChannelRole> channel_roles(const RobotModel& m);
// The strain channels alone, the layout's tail.
std::vector<std::string> strain_channels(const RobotModel& r);

// A number as messages and descriptions give it: six significant digits.
std::string short_number(double v);

// A readable account of the robot for `strainflow validate`: its chain,
// flexible links, branches left out and channel layout.
std::string describe_robot(const RobotModel& r);

}  // namespace sf
