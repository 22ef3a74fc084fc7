// SPDX-License-Identifier: Apache-2.0
// Channel names and their order (docs/model.md sections 2 and 6): the one
// definition the drivers, the estimator stages and the sinks derive theirs
// from. Every position a plugin needs into one of these lists is a named
// constant here, never a number in the plugin.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/arm.hpp>
#include <strainflow/plugin.hpp>

#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf::channels {

// One link's strains, in the order the tip matrices use: set j's four
// gages (g1 on +y, g2 on +z, g3 on -y, g4 on -z), every set in turn, then
// the rosettes on +y (rp) and -y (rn), elements at 0, 45, 90 degrees.
enum GageFace { kFacePlusY, kFacePlusZ, kFaceMinusY, kFaceMinusZ, kGagesPerSet };
enum Rosette { kRosettePlusY, kRosetteMinusY, kRosettes };
enum RosetteElement { kE0, kE45, kE90, kRosetteElements };
inline constexpr const char* kRosetteNames[kRosettes] = {"rp", "rn"};
inline constexpr const char* kElementNames[kRosetteElements] = {"e0", "e45", "e90"};
inline constexpr int kRosetteStrains = static_cast<int>(kRosettes) * static_cast<int>(kRosetteElements);
inline constexpr int gage_index(int set /*0-based*/, int face) { return kGagesPerSet * set + face; }
inline constexpr int rosette_index(int n_sets, int rosette, int element) {
  return kGagesPerSet * n_sets + kRosetteElements * rosette + element;
}
inline constexpr int strains_per_link(int n_sets) { return kGagesPerSet * n_sets + kRosetteStrains; }

// Flexible link `link` (its index in the robot's list) and its channels'
// prefix with the '_' ("l2_").
inline const sf_link_geometry& link_geometry(const sf_robot& r, int link) {
  return sf_robot_flexible(&r, static_cast<uint32_t>(link))->geometry;
}
inline std::string link_prefix(const sf_robot& r, int link) {
  return std::string(sf_robot_flexible(&r, static_cast<uint32_t>(link))->prefix) + "_";
}
inline int flexible_count(const sf_robot& r) { return static_cast<int>(r.n_flexible); }
inline int strains_per_link(const sf_link_geometry& g) { return strains_per_link(static_cast<int>(g.n_sets)); }

// The strain channels of one link, in that order: s1_g1..g4, ...,
// sN_g1..g4, rp_e0, rp_e45, rp_e90, rn_e0, rn_e45, rn_e90 (18 for three
// sets), each after `prefix` ("l2_").
inline std::vector<std::string> link_strains(const std::string& p, int n_sets) {
  std::vector<std::string> out;
  for (int s = 1; s <= n_sets; ++s)
    for (int g = 1; g <= kGagesPerSet; ++g) out.push_back(p + "s" + std::to_string(s) + "_g" + std::to_string(g));
  for (const char* r : kRosetteNames)
    for (const char* e : kElementNames) out.push_back(p + r + "_" + e);
  return out;
}
inline std::vector<std::string> link_strains(const sf_robot& r, int link) {
  return link_strains(link_prefix(r, link), static_cast<int>(link_geometry(r, link).n_sets));
}

// Every flexible link's strains, in the robot's order.
inline std::vector<std::string> all_strains(const sf_robot& r) {
  std::vector<std::string> out;
  for (int l = 0; l < flexible_count(r); ++l)
    for (auto& s : link_strains(r, l)) out.push_back(s);
  return out;
}

// A robot's full scan (its layout): t, each moving joint, each actuator's
// stroke, then every flexible link's strains (42 channels for the default
// robot: t, 3 joints, 2 actuators, 36 strains).
inline std::vector<std::string> robot_scan(const sf_robot& r) { return {r.channels, r.channels + r.n_channels}; }

// Where flexible link `link`'s strains start in robot_scan().
inline int scan_first_strain(const sf_robot& r, int link) {
  int first = static_cast<int>(r.n_channels);
  for (int l = 0; l < flexible_count(r); ++l) first -= strains_per_link(link_geometry(r, l));
  for (int l = 0; l < link; ++l) first += strains_per_link(link_geometry(r, l));
  return first;
}

// What a networked board's driver outputs: the board's own channel names
// in wire order when `channels` is not empty, else the robot's scan; then
// `extra`. `own` is a channel the driver writes itself
// ("t" for a polled module that stamps its own time): it comes first and
// may not be in the list. Condition's channel_map turns the board's names
// into the robot's.
inline std::vector<std::string> board_channels(const sf_robot& r, const std::vector<std::string>& channels,
                                               const std::vector<std::string>& extra, const std::string& own = "") {
  std::vector<std::string> out;
  if (!own.empty()) out.push_back(own);
  for (auto& c : channels.empty() ? robot_scan(r) : channels)
    if (!channels.empty() || c != own) out.push_back(c);
  for (auto& c : extra) out.push_back(c);
  for (size_t i = 0; i < out.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (out[i] == out[j])
        throw sf::ParamError("channels", "'" + out[i] + "' appears twice" +
                                             (out[i] == own ? " (the driver writes '" + own + "' itself)" : ""));
  return out;
}

// Local tip values of one link, as the shape stages write them:
// displacement (u, v, w), then rotation (tx, ty, tz).
enum TipQuantity { kTipU, kTipV, kTipW, kTipTx, kTipTy, kTipTz, kTipQuantities };
inline constexpr const char* kTipNames[kTipQuantities] = {"u", "v", "w", "tx", "ty", "tz"};
inline std::vector<std::string> link_tip(const std::string& prefix) {
  std::vector<std::string> out;
  for (const char* q : kTipNames) out.push_back(prefix + q);
  return out;
}
// Every flexible link's tip channels, in the robot's order.
inline std::vector<std::string> all_tips(const sf_robot& r) {
  std::vector<std::string> out;
  for (int l = 0; l < flexible_count(r); ++l)
    for (auto& c : link_tip(link_prefix(r, l))) out.push_back(c);
  return out;
}
inline std::vector<std::string> xyz(const std::string& prefix) { return {prefix + "x", prefix + "y", prefix + "z"}; }

// The EECP's vectors, three components (x, y, z) each, in the base link's
// frame (the chain's outputs) or the world's (global's): its position,
// its deflection and its rotation vector, x y z dx dy dz rx ry rz (the
// first columns of the Estimate CSV).
enum EecpVector { kPosition, kDeflection, kRotation, kEecpVectors };
inline constexpr const char* kEecpPrefix[kEecpVectors] = {"", "d", "r"};
inline constexpr int kEecpOutputs = 3 * kEecpVectors;
// What older recordings also carry (docs/recordings.md, "Names of older"):
// the paper's arm's chain vectors in its plane (p2_ .. om_) and global's
// joints 2 and 3 (j2_, j3_; now p_elbow_ and p_wrist_).
inline constexpr const char* kOldEstimatePrefix[] = {"p2_", "p3_", "p4_", "dp2_", "dp3_", "dp4_", "om_", "j2_", "j3_"};

// The simulators' truth of the EECP (sim_arm: its own composition of the
// URDF's transforms, in the base link's frame): position and deflection.
inline constexpr const char* kEecpTruth[] = {"true_x", "true_y", "true_z", "true_dx", "true_dy", "true_dz"};

// The EECP's position, deflection and rotation vector: x, y, z, dx .. rz.
inline std::vector<std::string> eecp_outputs() {
  std::vector<std::string> out;
  for (const char* p : kEecpPrefix)
    for (auto& c : xyz(p)) out.push_back(c);
  return out;
}

// The chain's joint positions (docs/robots.md): each joint's deflected
// origin, p_<joint>_x .. _z, base to EECP, in the base link's frame.
inline std::vector<std::string> joint_positions(const sf_robot& r) {
  std::vector<std::string> out;
  for (const sf_joint* j : sf::joints(r))
    for (auto& c : xyz(std::string("p_") + j->name + "_")) out.push_back(c);
  return out;
}

// The Estimate CSV's value columns after seq and t (docs/model.md section
// 6): the EECP's position, deflection and rotation, then every flexible
// link's tips; flags follow them.
inline std::vector<std::string> estimate_columns(const sf_robot& r) {
  std::vector<std::string> out = eecp_outputs();
  for (auto& c : all_tips(r)) out.push_back(c);
  return out;
}

// The tf frames a robot file may name (its optional `frames:` map,
// docs/robots.md): the world the base stands in and the EECP's. Every
// other frame is a URDF link's, or "<link>_tip", a flexible link's
// deflected tip. The paper form's older keys, each refused with what
// replaced it (docs/recordings.md, "Names of older").
inline constexpr const char* kFrameKeys[] = {"world", "eecp"};
inline constexpr const char* kOldFrameKeys[] = {"global", "base", "link2", "link2_tip", "link3", "link3_tip"};
// A ROS 2 frame id as tf2 accepts it: not empty, no leading '/', letters,
// digits, '_', '/' and '.' only. "" if fine, else why not.
inline std::string frame_id_error(const std::string& id) {
  if (id.empty()) return "an empty frame id";
  if (id.size() > 255) return "a frame id of more than 255 characters";
  if (id[0] == '/') return "a frame id starting with '/' (tf2 refuses those)";
  for (const char c : id)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '/' ||
          c == '.'))
      return std::string("a frame id with the character '") + c + "' (letters, digits, '_', '/', '.' only)";
  return "";
}

}  // namespace sf::channels
