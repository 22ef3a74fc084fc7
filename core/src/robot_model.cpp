// SPDX-License-Identifier: Apache-2.0
#include "robot_model.hpp"

#include <strainflow/channels.hpp>

#include <cstdio>
#include <cstring>

namespace sf {
namespace {

namespace ch = sf::channels;

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string vec(const double v[3]) { return "[" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + "]"; }

const char* type_name(JointType t) {
  switch (t) {
    case JointType::kRevolute:
      return "revolute";
    case JointType::kPrismatic:
      return "prismatic";
    default:
      return "fixed";
  }
}

bool is(const double v[3], double x, double y, double z) { return v[0] == x && v[1] == y && v[2] == z; }

bool same_material(const Material& a, const Material& b) {
  return a.youngs_modulus == b.youngs_modulus && a.shear_modulus == b.shear_modulus && a.poisson == b.poisson &&
         a.density == b.density;
}

}  // namespace

std::vector<std::string> scan_layout(const RobotModel& r) {
  std::vector<std::string> out = {"t"};
  for (const auto& j : r.chain)
    if (j.type != JointType::kFixed) out.push_back(j.channel);
  for (const auto& a : r.actuators) out.push_back("act_" + a.name);
  for (const auto& f : r.flexible) {
    const std::string p = f.prefix + "_";
    for (uint32_t s = 1; s <= f.geometry.n_sets; ++s)
      for (int g = 1; g <= ch::kGagesPerSet; ++g) out.push_back(p + "s" + std::to_string(s) + "_g" + std::to_string(g));
    for (const char* ro : ch::kRosetteNames)
      for (const char* e : ch::kElementNames) out.push_back(p + ro + "_" + e);
  }
  return out;
}

std::string describe_robot(const RobotModel& r) {
  std::string s = "robot '" + r.name + "'" + (r.urdf_file.empty() ? "" : " from " + r.urdf_file) + ": " +
                  std::to_string(r.chain.size()) + " joints from '" + r.base_link + "' to the EECP on '" + r.eecp_link +
                  "' at " + vec(r.eecp_offset) + "\n";
  for (const auto& j : r.chain) {
    char line[512];
    std::snprintf(line, sizeof line, "    %-14s %-9s %s -> %s, origin %s rpy %s", j.name.c_str(), type_name(j.type),
                  j.parent.c_str(), j.child.c_str(), vec(j.xyz).c_str(), vec(j.rpy).c_str());
    s += line;
    if (j.type != JointType::kFixed) s += ", axis " + vec(j.axis) + ", channel " + j.channel;
    s += "\n";
  }
  if (r.flexible.empty()) s += "  no flexible links: a rigid arm\n";
  for (const auto& f : r.flexible) {
    const auto& g = f.geometry;
    s += "  flexible " + f.link + ": " + num(g.length) + " m, " + std::to_string(g.n_sets) + " gage sets at [";
    for (uint32_t k = 0; k < g.n_sets; ++k) s += (k ? ", " : "") + num(g.gage_x[k]);
    s += "], rosettes at " + num(g.rosette_x) + ", section " + num(g.h) + " x " + num(g.b) + " m";
    if (f.joint + 1 < r.chain.size())
      s += ", " + std::string(f.pinned ? "pinned" : "rigid") + " at " + r.chain[f.joint + 1].name;
    s += ", channels " + f.prefix + "_*\n";
  }
  for (const auto& a : r.actuators)
    s += "  actuator " + a.name + " turns " + a.joint + ": channel act_" + a.name + "\n";
  if (!r.ignored.empty()) {
    s += "  left out (not on the chain to the EECP):";
    for (const auto& l : r.ignored) s += " " + l;
    s += "\n";
  }
  const std::vector<std::string> layout = scan_layout(r);
  s += "  channels (" + std::to_string(layout.size()) + "):";
  for (const auto& c : layout) s += " " + c;
  return s + "\n";
}

RobotModel model_of_paper_robot(const sf_robot& r) {
  RobotModel m;
  m.name = "paper arm";
  m.base_link = "G";
  m.eecp_link = "end_effector";
  m.eecp_offset[0] = r.ee_length;
  m.material = {r.youngs_modulus, r.shear_modulus, r.poisson, r.density};
  m.chain.reserve(4);  // the pointers below stay valid
  auto joint = [&](const char* name, const char* parent, const char* child, JointType type) {
    RobotJoint j;
    j.name = name;
    j.parent = parent;
    j.child = child;
    j.type = type;
    j.channel = type == JointType::kFixed ? "" : name;
    m.chain.push_back(j);
    return &m.chain.back();
  };
  RobotJoint* yaw = joint("yaw", "G", "P", JointType::kRevolute);
  yaw->axis[0] = 0, yaw->axis[1] = 1;
  RobotJoint* sh = joint("shoulder", "P", "l2", JointType::kRevolute);
  sh->axis[0] = 0, sh->axis[2] = 1;
  std::memcpy(sh->xyz, r.base, sizeof r.base);
  RobotJoint* el = joint("elbow", "l2", "l3", JointType::kRevolute);
  el->axis[0] = 0, el->axis[2] = 1;
  el->xyz[0] = r.link2.length;
  RobotJoint* wr = joint("wrist", "l3", "end_effector", JointType::kFixed);
  wr->xyz[0] = r.link3.length;
  wr->rpy[2] = r.ee_angle;
  for (int l = 0; l < ch::kFlexLinks; ++l) {
    FlexibleLink f;
    const std::string name = ch::kLinkPrefix[l];
    f.link = name.substr(0, 2);  // "l2_" -> "l2"
    f.prefix = f.link;
    f.joint = static_cast<size_t>(l + 1);
    f.geometry = ch::link_geometry(r, l);
    f.material = m.material;
    f.pinned = l == 0 && !r.joint2_rigid;
    m.flexible.push_back(f);
  }
  if (r.act_ab.a > 0) m.actuators.push_back({"ab", "shoulder", r.act_ab});
  if (r.act_de.a > 0) m.actuators.push_back({"de", "elbow", r.act_de});
  return m;
}

std::string paper_robot_of_model(const RobotModel& m, sf_robot& r) {
  std::memset(&r, 0, sizeof r);
  r.struct_size = sizeof(sf_robot);
  if (m.chain.size() != 4) return "its chain has " + std::to_string(m.chain.size()) + " joints, not 4";
  const RobotJoint &yaw = m.chain[0], &sh = m.chain[1], &el = m.chain[2], &wr = m.chain[3];
  static constexpr const char* kChannels[] = {"yaw", "shoulder", "elbow"};
  for (int k = 0; k < 3; ++k) {
    const RobotJoint& j = m.chain[static_cast<size_t>(k)];
    if (j.type != JointType::kRevolute) return "joint '" + j.name + "' is not revolute";
    if (j.channel != kChannels[k])
      return "joint '" + j.name + "''s channel is '" + j.channel + "', not '" + kChannels[k] + "'";
    if (!is(j.rpy, 0, 0, 0)) return "joint '" + j.name + "' has an rpy";
  }
  if (!is(yaw.axis, 0, 1, 0) || !is(yaw.xyz, 0, 0, 0)) return "the yaw is not about +Y at the base's origin";
  if (!is(sh.axis, 0, 0, 1) || !is(el.axis, 0, 0, 1)) return "the shoulder and elbow do not both turn about +Z";
  if (!(el.xyz[0] > 0) || el.xyz[1] != 0 || el.xyz[2] != 0) return "the elbow is not on link 2's +x axis";
  if (wr.type != JointType::kFixed || !(wr.xyz[0] > 0) || wr.xyz[1] != 0 || wr.xyz[2] != 0 || wr.rpy[0] != 0 ||
      wr.rpy[1] != 0)
    return "the wrist is not a fixed joint on link 3's +x axis turned about +Z only";
  if (m.eecp_link != wr.child || m.eecp_offset[1] != 0 || m.eecp_offset[2] != 0 || m.eecp_offset[0] < 0)
    return "the EECP is not on the end effector's +x axis";
  if (m.flexible.size() != 2 || m.flexible[0].joint != 1 || m.flexible[1].joint != 2)
    return "links 2 and 3 (the shoulder's and the elbow's) are not the flexible ones";
  const FlexibleLink &f2 = m.flexible[0], &f3 = m.flexible[1];
  if (f2.prefix != "l2" || f3.prefix != "l3") return "the flexible links' channels are not l2_* and l3_*";
  if (f2.geometry.length != el.xyz[0] || f3.geometry.length != wr.xyz[0])
    return "a flexible link's length is not the distance to the next joint";
  if (!same_material(f2.material, m.material) || !same_material(f3.material, m.material))
    return "a link has a material of its own";
  for (const auto& a : m.actuators) {
    if (a.name == "ab" && a.joint == "shoulder")
      r.act_ab = a.geometry;
    else if (a.name == "de" && a.joint == "elbow")
      r.act_de = a.geometry;
    else
      return "actuator '" + a.name + "' is not ab on the shoulder or de on the elbow";
  }
  std::memcpy(r.base, sh.xyz, sizeof r.base);
  r.link2 = f2.geometry;
  r.link3 = f3.geometry;
  r.ee_length = m.eecp_offset[0];
  r.ee_angle = wr.rpy[2];
  r.joint2_rigid = f2.pinned ? 0 : 1;
  r.youngs_modulus = m.material.youngs_modulus;
  r.shear_modulus = m.material.shear_modulus;
  r.poisson = m.material.poisson;
  r.density = m.material.density;
  return "";
}

}  // namespace sf
