// SPDX-License-Identifier: Apache-2.0
// `sim`: sim_arm under the parameters the paper's graphs were written
// with, so that they keep their meaning. The shoulder and the elbow swing
// against each other (sine, sweep, moves: the shoulder up by the swing,
// the elbow down by it), the yaw holds; `payload_offset` is along +Z of
// the arm plane (the EECP link's z), `gravity` a magnitude against the
// robot's up, `ee_mass` the end effector's, at its middle; poses are
// "shoulder elbow [yaw [payload [payload_offset]]]". Any arm with joints
// whose channels are shoulder and elbow (yaw if it has one) runs it.
#pragma once

#include <strainflow/arm.hpp>
#include <strainflow/params.hpp>
#include <strainflow/schema.hpp>

#include <string>
#include <vector>

#include "sim_board.hpp"
#include "sim_motion.hpp"
#include "sim_params.hpp"

namespace sf::sim {

constexpr sf_param_desc kPaperParams[] = {
    sf::param_enum("motion", "hold|sine|sweep|moves|poses", "hold",
                   "hold: fixed pose; sine: shoulder and elbow swing; sweep: the swing's frequency rises linearly "
                   "from `frequency` to `sweep_to` over `sweep_time`, then starts again; moves: point-to-point "
                   "moves, then the links ring; poses: each of `poses` held for `pose_time`, in turn"),
    sf::param_double("shoulder", "rad", "0", -3.2, 3.2, "shoulder angle phi1 (centre of the motion)"),
    sf::param_double("elbow", "rad", "0", -3.2, 3.2, "elbow angle phi2 - phi1 (centre of the motion)"),
    sf::param_double("yaw", "rad", "0", -7, 7, "base yaw"),
    sf::param_double("amplitude", "rad", "0.3", 0, 3.2, "swing amplitude (sine, sweep) or move size (moves)"),
    sf::param_double("frequency", "Hz", "0.2", 0, 1000, "sine frequency; sweep: start frequency"),
    sf::param_double("payload_offset", "m", "0", -10, 10,
                     "the payload's offset from the EECP along +Z of the arm plane: twists the links (torsion on "
                     "the rosettes) and bends them out of the plane"),
    sf::param_double("ee_mass", "kg", "2", 0, 1000, "end-effector link mass, at its middle"),
    sf::param_double("gravity", "m/s^2", "9.81", 0, 100, "gravity, against the robot's up (-Y of G)"),
    sf::param_double("ring", "m", "0", 0, 1, "moves: tip amplitude of mode 1 when a move ends (0: no ringing)"),
    sf::param_double("ring_ratio", "", "0.3", -10, 10, "moves: mode 2's tip amplitude relative to mode 1's"),
    sf::param_list("poses", "",
                   "motion: poses: 'shoulder elbow [yaw [payload [payload_offset]]]' per pose (rad, kg, m; what "
                   "is left out takes the node's own value)"),
    SF_SIM_COMMON_PARAMS,
    SF_SIM_BOARD_PARAMS("bridge"),
    sf::param_bool("precompute", "true",
                   "rate_hz max: compute whole periods of the motion once and cycle them (noise then repeats "
                   "with the table; off, or with drift, every scan is computed)"),
};

// The moving joint (its index in chain order) whose channel is `name`, or -1.
inline int moving_joint(const sf_robot& r, const std::string& name) {
  int k = 0;
  for (const sf_joint* j : sf::joints(r)) {
    if (!sf::channelled(r, *j)) continue;
    if (name == j->channel) return k;
    ++k;
  }
  return -1;
}

inline SimConfig paper_config(const sf::Params& p, const sf_robot& r) {
  SimConfig c;
  read_common(p, c);
  const int sh = moving_joint(r, "shoulder"), el = moving_joint(r, "elbow"), yaw = moving_joint(r, "yaw");
  if (sh < 0 || el < 0)
    throw sf::ParamError(
        "motion", "sim swings the joints whose channels are shoulder and elbow, and this robot has no " +
                      std::string(sh < 0 ? "shoulder" : "elbow") + ": use sim_arm, which takes any arm's joints");
  size_t n = 0;
  for (const sf_joint* j : sf::joints(r)) n += sf::channelled(r, *j);
  c.rest.assign(n, 0.0);
  c.swing.assign(n, 0.0);
  c.rest[static_cast<size_t>(sh)] = p.num("shoulder");
  c.rest[static_cast<size_t>(el)] = p.num("elbow");
  if (yaw >= 0)
    c.rest[static_cast<size_t>(yaw)] = p.num("yaw");
  else if (p.num("yaw") != 0)
    throw sf::ParamError("yaw", "this robot has no joint whose channel is yaw");
  c.swing[static_cast<size_t>(sh)] = 1;  // the shoulder up by the swing, the elbow down by it
  c.swing[static_cast<size_t>(el)] = -1;
  c.payload_offset = V3(0, 0, p.num("payload_offset"));
  c.gravity = gravity_down(r, p.num("gravity"));
  const std::vector<std::string> list = p.list("poses");
  if (c.motion != MotionKind::kPoses && !list.empty()) throw sf::ParamError("poses", "is read with motion: poses only");
  if (c.motion == MotionKind::kPoses && list.empty())
    throw sf::ParamError("poses", "motion: poses needs at least one pose");
  for (size_t k = 0; k < list.size(); ++k) {
    const std::string key = "poses." + std::to_string(k);
    const std::vector<double> v = pose_numbers(list[k], key);
    if (v.size() < 2 || v.size() > 5)
      throw sf::ParamError(key, "expected 'shoulder elbow [yaw [payload [payload_offset]]]', found '" + list[k] + "'");
    SimPose ps;
    ps.q = c.rest;
    ps.q[static_cast<size_t>(sh)] = v[0];
    ps.q[static_cast<size_t>(el)] = v[1];
    if (v.size() > 2 && yaw >= 0) ps.q[static_cast<size_t>(yaw)] = v[2];
    ps.payload = v.size() > 3 ? v[3] : c.payload;
    if (ps.payload < 0) throw sf::ParamError(key, "a payload is not negative");
    ps.has_offset = true;
    ps.offset = V3(0, 0, v.size() > 4 ? v[4] : c.payload_offset.z());
    c.poses.push_back(ps);
  }
  return c;
}

}  // namespace sf::sim
