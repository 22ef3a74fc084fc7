// SPDX-License-Identifier: Apache-2.0
#include "robot_model.hpp"

#include <strainflow/channels.hpp>
#include <strainflow/section.hpp>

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

std::vector<ChannelRole> channel_roles(const RobotModel& m) {
  std::vector<ChannelRole> out;
  const auto add = [&](const std::string& name, const std::string& who, const std::string& maker, int line = 0) {
    out.push_back({name, who, maker, line});
  };
  const std::string driver = "the driver (the robot's scan)", sim = "a sim driver (its truth channels)";
  const std::string chain = "a chain stage (it gives the EECP in the base link's frame)";
  add("seq", "the CSVs' sequence column", "");
  add("flags", "the Estimate CSV's flags column", "");
  add("t", "the scan's time", driver);
  for (const auto& j : m.chain) {
    if (j.channelled()) add(j.channel, "joint '" + j.name + "''s channel", driver, j.line);
    for (const auto& c : ch::xyz("p_" + j.name + "_"))
      add(c, "joint '" + j.name + "''s position (chain)", chain, j.line);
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
  for (const auto& c : ch::eecp_outputs()) add(c, "the EECP's vectors (chain, global)", chain);
  for (const char* t : ch::kEecpTruth) add(t, "the EECP's truth (the sim)", sim);
  return out;
}

std::vector<std::string> scan_layout(const RobotModel& r) {
  std::vector<std::string> out = {"t"};
  for (const auto& j : r.chain)
    if (j.channelled()) out.push_back(j.channel);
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
    if (j.channelled()) s += ", axis " + vec(j.axis) + ", channel " + j.channel;
    if (!j.mimic.empty())
      s += ", axis " + vec(j.axis) + ", mimics " + j.mimic + " (x " + short_number(j.mimic_multiplier) + " + " +
           short_number(j.mimic_offset) + "): no channel";
    if (j.limited) s += ", limits " + short_number(j.lower) + " .. " + short_number(j.upper);
    if (j.child_mass > 0) s += ", " + j.child + " " + short_number(j.child_mass) + " kg at " + vec(j.child_com);
    s += "\n";
  }
  if (r.flexible.empty()) s += "  no flexible links: a rigid arm\n";
  for (const auto& f : r.flexible) {
    const auto& g = f.geometry;
    const double axis[3] = {f.beam[0], f.beam[3], f.beam[6]}, fy[3] = {f.beam[1], f.beam[4], f.beam[7]},
                 fz[3] = {f.beam[2], f.beam[5], f.beam[8]};
    s += "  flexible " + f.link + ": a beam along " + vec(axis) + (f.axis_given ? " (axis)" : "") + " of its frame, " +
         short_number(g.length) + " m, tip lever " + vec(f.lever) + "; faces +y " + vec(fy) + ", +z " + vec(fz) + "; " +
         std::to_string(g.n_sets) + " gage sets at [";
    for (uint32_t k = 0; k < g.n_sets; ++k) s += (k ? ", " : "") + short_number(g.gage_x[k]);
    s += "], rosettes at " + short_number(g.rosette_x) + "\n";
    const section::Bending b = section::bending(g.h, g.b, g.wall);
    const section::Torsion t = section::rectangle(g.h, g.b, g.wall);
    const double E = f.material.youngs_modulus, G = f.material.shear_modulus;
    s += "    section " + short_number(g.h) + " m along y x " + short_number(g.b) + " m along z" +
         (g.wall > 0 ? ", a tube of wall " + short_number(g.wall) + " m" : ", solid") + ": EI about z " +
         short_number(E * b.iz) + " N m^2, about y " + short_number(E * b.iy) + ", GJ " + short_number(G * t.j) + " (" +
         (g.wall > 0 ? "Bredt" : "Saint-Venant") + "); twist lever " + short_number(g.torsion_depth) + " m" +
         (f.torsion_given ? " (torsion_depth; the section's is " + short_number(t.lever) + ")" : "") + "\n";
    s += "    " + short_number(f.kg_per_m) + " kg/m (" +
         (f.urdf_mass ? "its URDF mass, " + short_number(f.kg_per_m * g.length) + " kg, along it"
                      : std::string("density x area")) +
         ")";
    if (f.joint + 1 < r.chain.size())
      s += ", " + std::string(f.pinned ? "pinned" : "rigid") + " at " + r.chain[f.joint + 1].name;
    s += ", channels " + f.prefix + "_*\n";
  }
  for (const auto& a : r.actuators)
    s += "  actuator " + a.name + " turns " + a.joint + ": channel act_" + a.name + "\n";
  if (!r.ignored.empty()) {
    s += "  left out (not on the chain to the EECP):";
    for (const auto& l : r.ignored) s += " " + l;
    if (r.ignored_mass > 0) s += " (their " + short_number(r.ignored_mass) + " kg loads nothing)";
    s += "\n";
  }
  const std::vector<std::string> layout = scan_layout(r);
  s += "  channels (" + std::to_string(layout.size()) + "):";
  for (const auto& c : layout) s += " " + c;
  return s + "\n";
}

}  // namespace sf
