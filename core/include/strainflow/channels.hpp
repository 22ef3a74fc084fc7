// Channel names of shared/MODEL.md sections 2 and 6: the one definition the
// drivers, the estimator stages and the sinks all derive theirs from.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/plugin.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace sf::channels {

inline constexpr int kFlexLinks = 2;            // links 2 and 3
inline constexpr int kRosetteStrains = 6;       // 2 rosettes x 3 elements
inline constexpr const char* kLinkPrefix[kFlexLinks] = {"l2_", "l3_"};

inline const sf_link_geometry& link_geometry(const sf_robot& r, int link) { return link == 0 ? r.link2 : r.link3; }
inline int strains_per_link(const sf_link_geometry& g) { return 4 * static_cast<int>(g.n_sets) + kRosetteStrains; }

// The strain channels of one link, in the order the tip matrices use:
// s1_g1..g4, ..., sN_g1..g4, rp_e0, rp_e45, rp_e90, rn_e0, rn_e45, rn_e90
// (18 for the three sets of MODEL.md section 2).
inline std::vector<std::string> link_strains(int link /*0: l2, 1: l3*/, int n_sets = 3) {
  std::vector<std::string> out;
  const std::string p = kLinkPrefix[link];
  for (int s = 1; s <= n_sets; ++s)
    for (int g = 1; g <= 4; ++g) out.push_back(p + "s" + std::to_string(s) + "_g" + std::to_string(g));
  for (const char* r : {"rp", "rn"})
    for (const char* e : {"e0", "e45", "e90"}) out.push_back(p + r + "_" + e);
  return out;
}

inline std::vector<std::string> all_strains(const sf_robot& r) {
  std::vector<std::string> out = link_strains(0, static_cast<int>(r.link2.n_sets));
  for (auto& s : link_strains(1, static_cast<int>(r.link3.n_sets))) out.push_back(s);
  return out;
}

// Joint and time channels.
inline const std::vector<std::string>& joints() {
  static const std::vector<std::string> v = {"yaw", "shoulder", "elbow"};
  return v;
}
inline const std::vector<std::string>& actuators() {
  static const std::vector<std::string> v = {"act_ab", "act_de"};
  return v;
}

// A robot's full scan: t, 3 joints, 2 actuators, then the strains (36 for
// the default robot: 42 channels in all).
inline std::vector<std::string> robot_scan(const sf_robot& r) {
  std::vector<std::string> out = {"t"};
  for (auto& j : joints()) out.push_back(j);
  for (auto& a : actuators()) out.push_back(a);
  for (auto& s : all_strains(r)) out.push_back(s);
  return out;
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

// Local tip values of one link, as the lagrange stage writes them.
inline std::vector<std::string> link_tip(int link) {
  std::vector<std::string> out;
  for (const char* q : {"u", "v", "w", "tx", "ty", "tz"}) out.push_back(std::string(kLinkPrefix[link]) + q);
  return out;
}

inline std::vector<std::string> xyz(const std::string& prefix) { return {prefix + "x", prefix + "y", prefix + "z"}; }

// chain stage outputs, in the arm plane P: deflected positions of joint 2,
// joint 3 and the EECP (p2_x..), their deflections (dp2_x..) and the EECP
// rotation vector (om_x..).
inline std::vector<std::string> chain_outputs() {
  std::vector<std::string> out;
  for (const char* p : {"p2_", "p3_", "p4_", "dp2_", "dp3_", "dp4_", "om_"})
    for (auto& c : xyz(p)) out.push_back(c);
  return out;
}

// global stage outputs, in G: EECP position, deflection and rotation vector
// (the first columns of the Estimate CSV), then joints 2 and 3.
inline std::vector<std::string> global_outputs() {
  std::vector<std::string> out = {"x", "y", "z", "dx", "dy", "dz", "rx", "ry", "rz"};
  for (const char* p : {"j2_", "j3_"})
    for (auto& c : xyz(p)) out.push_back(c);
  return out;
}

// The Estimate CSV's value columns after seq and t (MODEL.md section 6);
// flags follow them.
inline std::vector<std::string> estimate_columns() {
  std::vector<std::string> out = {"x", "y", "z", "dx", "dy", "dz", "rx", "ry", "rz"};
  for (int l = 0; l < kFlexLinks; ++l)
    for (auto& c : link_tip(l)) out.push_back(c);
  return out;
}

}  // namespace sf::channels
