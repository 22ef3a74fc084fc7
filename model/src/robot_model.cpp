// SPDX-License-Identifier: Apache-2.0
#include "robot_model.hpp"

#include <strainflow/channels.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace sf {
namespace {

namespace ch = sf::channels;

std::string vec(const double v[3]) {
  return "[" + short_number(v[0]) + ", " + short_number(v[1]) + ", " + short_number(v[2]) + "]";
}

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

}  // namespace

std::string short_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::vector<ChannelRole> channel_roles(const RobotModel& m, bool paper_arm) {
  std::vector<ChannelRole> out;
  const auto add = [&](const std::string& name, const std::string& who, const std::string& maker, int line = 0) {
    out.push_back({name, who, maker, line});
  };
  const std::string driver = "the driver (the robot's scan)", sim = "a sim driver (its truth channels)";
  const std::string chain = "a chain stage (it gives the EECP in the base link's frame)";
  const std::string global =
      "a global stage (after a chain stage: on the paper's arm the chain gives the arm plane's vectors, global the "
      "EECP in G)";
  add("seq", "the CSVs' sequence column", "");
  add("flags", "the Estimate CSV's flags column", "");
  add("t", "the scan's time", driver);
  for (const auto& j : m.chain) {
    if (j.type != JointType::kFixed) add(j.channel, "joint '" + j.name + "''s channel", driver, j.line);
    for (const auto& c : ch::xyz("p_" + j.name + "_"))
      add(c, "joint '" + j.name + "''s position (chain)", paper_arm ? "" : chain, j.line);
  }
  for (const auto& a : m.actuators) add("act_" + a.name, "actuator '" + a.name + "''s stroke", driver);
  for (const auto& f : m.flexible) {
    const std::string what = "flexible link '" + f.link + "''s ";
    for (const auto& c : ch::link_strains(f.prefix + "_", static_cast<int>(f.geometry.n_sets)))
      add(c, what + "gage channel", driver);
    for (const char* q : ch::kTipNames) {
      add(f.prefix + "_" + q, what + "tip (the shape stages)", "a shape stage (lagrange, ko, poly or modal)");
      add("true_" + f.prefix + "_" + q, what + "tip's truth (the sim)", sim);
    }
  }
  const std::vector<std::string> eecp = ch::eecp_outputs();
  for (const auto& c : ch::global_outputs()) {
    const bool of_eecp = std::find(eecp.begin(), eecp.end(), c) != eecp.end();
    add(c, "the EECP's and joints' vectors (chain, global)", paper_arm ? global : of_eecp ? chain : "");
  }
  for (const auto& c : ch::chain_outputs()) add(c, "the paper chain's vectors", paper_arm ? "a chain stage" : "");
  for (int k = ch::kTrueX; k <= ch::kTrueDz; ++k) add(ch::kTruthNames[k], "the EECP's truth (the sim)", sim);
  return out;
}

std::vector<std::string> scan_layout(const RobotModel& r) {
  std::vector<std::string> out = {"t"};
  for (const auto& j : r.chain)
    if (j.type != JointType::kFixed) out.push_back(j.channel);
  for (const auto& a : r.actuators) out.push_back("act_" + a.name);
  for (auto& s : strain_channels(r)) out.push_back(std::move(s));
  return out;
}

std::vector<std::string> strain_channels(const RobotModel& r) {
  std::vector<std::string> out;
  for (const auto& f : r.flexible)
    for (auto& c : ch::link_strains(f.prefix + "_", static_cast<int>(f.geometry.n_sets))) out.push_back(std::move(c));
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
    s += "  flexible " + f.link + ": " + short_number(g.length) + " m, " + std::to_string(g.n_sets) + " gage sets at [";
    for (uint32_t k = 0; k < g.n_sets; ++k) s += (k ? ", " : "") + short_number(g.gage_x[k]);
    s += "], rosettes at " + short_number(g.rosette_x) + ", section " + short_number(g.h) + " x " + short_number(g.b) +
         " m";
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

RobotModel model_of_paper_robot(const sf_paper_arm& r) {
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
    f.joint = static_cast<size_t>(l) + 1;
    f.geometry = l == 0 ? r.link2 : r.link3;
    f.material = m.material;
    f.pinned = l == 0 && !r.joint2_rigid;
    m.flexible.push_back(f);
  }
  m.actuators.push_back({"ab", "shoulder", r.act_ab});
  m.actuators.push_back({"de", "elbow", r.act_de});
  return m;
}

}  // namespace sf
