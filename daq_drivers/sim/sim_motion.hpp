// SPDX-License-Identifier: Apache-2.0
// What the simulator does over time, read from its parameters: the joints'
// motion (hold, sine, sweep, moves, poses), the loads (payload, its offset,
// the end effector's mass, gravity), the ringing after a move or a pose
// change, the pacing. sim_arm reads its own parameters into it
// (general_config); `sim`, its alias for the paper's graphs, reads the
// paper's (sim_paper.hpp).
#pragma once

#include <strainflow/arm.hpp>
#include <strainflow/params.hpp>
#include <strainflow/schema.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace sf::sim {

using V3 = Eigen::Vector3d;

enum class MotionKind { kHold, kSine, kSweep, kMoves, kPoses };

struct SimPose {
  std::vector<double> q;  // each moving joint, in chain order
  double payload = -1;    // kg; < 0: the node's
  bool has_offset = false;
  V3 offset = V3::Zero();  // the payload's offset in the EECP link's frame, when has_offset
};

struct SimConfig {
  bool max_rate = false, precompute = false;
  double rate = 1000, signal_rate = 1e4;
  MotionKind motion = MotionKind::kHold;
  std::vector<double> rest;   // each moving joint's value at rest (rad, m)
  std::vector<double> swing;  // sine, sweep, moves: each joint's share of `amplitude`; empty: sine's quarter lags
  double amplitude = 0.3, frequency = 0.2, sweep_to = 5, sweep_time = 10, move_period = 2, move_time = 0.3;
  std::vector<SimPose> poses;
  double pose_time = 1;
  double payload = 0, ee_mass = 0;
  V3 payload_offset = V3::Zero(), gravity = V3(0, 0, -9.81);
  double noise = 0;
  uint64_t seed = 1;
  double ring[2] = {0, 0}, ring_ratio = 0.3, damping = 0.02;  // ring[0]: along the link's y, [1]: its z

  // The joints (q), payload and its offset at time t; since: seconds since
  // the last move ended or the pose began (< 0: not ringing).
  void at(double t, std::vector<double>& q, double& load, V3& offset, double& since) const {
    q = rest;
    load = payload;
    offset = payload_offset;
    since = -1;
    const auto swing_by = [&](double s) {
      for (size_t k = 0; k < q.size(); ++k)
        if (swing.empty() || swing[k] != 0) q[k] += swing.empty() ? s : swing[k] * s;
    };
    switch (motion) {
      case MotionKind::kSine:
        if (swing.empty()) {  // every joint, each a quarter period after the one before
          for (size_t k = 0; k < q.size(); ++k)
            q[k] += amplitude * std::sin(2 * M_PI * frequency * t - static_cast<double>(k) * M_PI / 2);
        } else {
          swing_by(amplitude * std::sin(2 * M_PI * frequency * t));
        }
        break;
      case MotionKind::kSweep: {
        // Linear chirp: the phase's rate rises from frequency to sweep_to.
        const double tau = std::fmod(t, sweep_time);
        swing_by(amplitude *
                 std::sin(2 * M_PI * (frequency * tau + (sweep_to - frequency) * tau * tau / (2 * sweep_time))));
        break;
      }
      case MotionKind::kMoves: {
        // Moves alternate between rest and rest + amplitude (times each
        // joint's swing), each a cosine blend over move_time.
        const double k = std::floor(t / move_period), in = t - k * move_period;
        const bool out = static_cast<long long>(k) % 2 == 0;
        const double blend = in < move_time ? (1 - std::cos(M_PI * in / move_time)) / 2 : 1.0;
        swing_by(amplitude * (out ? blend : 1 - blend));
        if (in >= move_time) since = in - move_time;
        break;
      }
      case MotionKind::kPoses: {
        since = t - std::floor(t / pose_time) * pose_time;
        const SimPose& ps = poses[static_cast<size_t>(std::fmod(std::floor(t / pose_time), poses.size()))];
        q = ps.q;
        if (ps.payload >= 0) load = ps.payload;
        if (ps.has_offset) offset = ps.offset;
        break;
      }
      case MotionKind::kHold:
        break;
    }
  }

  // The motion's period, 0 for one that never changes.
  double period() const {
    switch (motion) {
      case MotionKind::kSine:
        return frequency > 0 ? 1 / frequency : 0;
      case MotionKind::kSweep:
        return sweep_time;
      case MotionKind::kMoves:
        return 2 * move_period;
      case MotionKind::kPoses:
        return pose_time * static_cast<double>(poses.size());
      case MotionKind::kHold:
        break;
    }
    return 0;
  }
};

inline MotionKind motion_of(const std::string& s) {
  return s == "sine"    ? MotionKind::kSine
         : s == "sweep" ? MotionKind::kSweep
         : s == "moves" ? MotionKind::kMoves
         : s == "poses" ? MotionKind::kPoses
                        : MotionKind::kHold;
}

// The parameters both tables (sim_arm's and sim's) define alike, read by
// read_common below with the ones whose defaults or words differ.
#define SF_SIM_COMMON_PARAMS                                                                                      \
  sf::param_double("rate_hz", "Hz", "1000", 0.001, 10e6,                                                          \
                   "scans per second, real-time paced; 'max': as fast as "                                        \
                   "possible",                                                                                    \
                   SF_PARAM_ALLOW_MAX),                                                                           \
      sf::param_double("signal_rate_hz", "Hz", "10000", 1, 1e9,                                                   \
                       "rate_hz max: the signal's own scan rate (channel t advances 1/signal_rate_hz a scan)"),   \
      sf::param_double("sweep_to", "Hz", "5", 0, 1000, "sweep: end frequency"),                                   \
      sf::param_double("sweep_time", "s", "10", 0.001, 1e6, "sweep: duration of one sweep"),                      \
      sf::param_double("move_period", "s", "2", 0.01, 1e6, "moves: time from the start of one move to the next"), \
      sf::param_double("move_time", "s", "0.3", 0.001, 1e6, "moves: duration of a move (cosine profile)"),        \
      sf::param_double("pose_time", "s", "1", 0.001, 1e6, "motion: poses: how long each pose is held"),           \
      sf::param_double("payload", "kg", "0", 0, 1000, "mass at the EECP"),                                        \
      sf::param_double("noise", "m/m", "0", 0, 1, "standard deviation of gage noise"),                            \
      sf::param_int("seed", "", "1", 0, 4294967295.0, "noise and offset seed (runs are deterministic)"),          \
      sf::param_double("damping", "", "0.02", 0, 1, "modal damping ratio of both modes")

// What both parameter tables (sim_arm's and sim's) say alike.
inline void read_common(const sf::Params& p, SimConfig& c) {
  c.max_rate = p.is_max("rate_hz");
  c.rate = c.max_rate ? 0 : p.num("rate_hz");
  c.signal_rate = p.num("signal_rate_hz");
  c.precompute = p.flag("precompute");
  c.motion = motion_of(p.str("motion"));
  c.amplitude = p.num("amplitude");
  c.frequency = p.num("frequency");
  c.sweep_to = p.num("sweep_to");
  c.sweep_time = p.num("sweep_time");
  c.move_period = p.num("move_period");
  c.move_time = std::min(p.num("move_time"), c.move_period);
  c.pose_time = p.num("pose_time");
  c.payload = p.num("payload");
  c.ee_mass = p.num("ee_mass");
  c.noise = p.num("noise");
  c.seed = static_cast<uint64_t>(p.integer("seed"));
  c.ring[0] = p.num("ring");
  c.ring_ratio = p.num("ring_ratio");
  c.damping = p.num("damping");
}

// The robot's down, times g: gravity in the base link's frame.
inline V3 gravity_down(const sf_robot& r, double g) {
  const auto up = sf::up_of(r);
  return V3(-g * up[0], -g * up[1], -g * up[2]);
}

// Refuses a motion that takes a joint outside its URDF limits, naming the
// parameter (ParamError), the joint, the value it would reach and the
// limits. Continuous joints have none.
inline void check_limits(const SimConfig& c, const sf_robot& r) {
  const std::vector<int> input = sf::joint_inputs(r);  // (a mimic has none: its limits follow its master's)
  for (uint32_t k = 0; k < r.n_joints; ++k) {
    const sf_joint* j = sf_robot_joint(&r, k);
    double lo = 0, hi = 0;
    if (input[k] < 0 || !sf::limits_of(r, *j, lo, hi) || static_cast<size_t>(input[k]) >= c.rest.size()) continue;
    const size_t m = static_cast<size_t>(input[k]);
    const auto refuse = [&](const std::string& key, double v) {
      char b[256];
      std::snprintf(b, sizeof b, "joint '%s' would reach %.6g, outside its URDF limits %.6g .. %.6g", j->name, v, lo,
                    hi);
      throw sf::ParamError(key, b);
    };
    const auto check = [&](const std::string& key, double v) {
      if (!(v >= lo && v <= hi)) refuse(key, v);
    };
    const std::string rest_key = std::string("joints.") + j->name;
    const double share = c.swing.empty() ? 1.0 : c.swing[m], reach = c.amplitude * std::fabs(share);
    switch (c.motion) {
      case MotionKind::kPoses:
        for (size_t p = 0; p < c.poses.size(); ++p) check("poses." + std::to_string(p), c.poses[p].q[m]);
        break;
      case MotionKind::kHold:
        check(rest_key, c.rest[m]);
        break;
      case MotionKind::kMoves:
        check(rest_key, c.rest[m]);
        check("amplitude", c.rest[m] + c.amplitude * share);
        break;
      default:  // sine, sweep: rest +- amplitude
        check(rest_key, c.rest[m]);
        check("amplitude", c.rest[m] + reach);
        check("amplitude", c.rest[m] - reach);
    }
  }
}

}  // namespace sf::sim
