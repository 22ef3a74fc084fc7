// SPDX-License-Identifier: Apache-2.0
// sim_arm: any described arm (docs/robots.md) as a loaded structure, read
// through its gages. The joints move (hold, a sine on every joint, or a
// list of poses); each flexible link is a cantilever from its joint,
// loaded by its own weight and by everything beyond its tip (the flexible
// links after it, at their centres of mass, and a payload at the EECP,
// which may sit off it, and the URDF's masses of the rigid links beyond):
// internal forces from statics in the pose the joints give, strains from
// beam theory at the gages (axial force, bending about both axes, torsion
// on the rosettes: Bredt's for a tube, Saint-Venant's for a solid
// rectangle), plus noise,
// read through the board both simulators share (sim_board.hpp: quarter
// bridges, per-gage gains, zeros and gage-factor errors, a shunt, drift,
// gages off their drawn stations). Its output is strain by default.
//
// Independent of the estimators: the truth channels are the closed-form
// cantilever tip values of those loads and the EECP composed by this
// driver's own kinematics (sim_arm_chain.hpp), in the base link's frame.
// Quasi-static, but for vibration: after each pose change every flexible
// link rings in its first two clamped-free bending modes (`ring`), each at
// its own natural frequency in each bending plane, on top of the statics.
#include <strainflow/arm.hpp>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "sim_arm_chain.hpp"
#include "sim_beam.hpp"
#include "sim_board.hpp"
#include "sim_motion.hpp"
#include "sim_pacing.hpp"
#include "sim_params.hpp"
#include "sim_statics.hpp"
#ifdef SF_SIM_PAPER
#include "sim_paper.hpp"
#endif

namespace {

using sf::sim::SimConfig;
using sf::sim::V3;

#ifdef SF_SIM_PAPER
constexpr const auto& kParams = sf::sim::kPaperParams;
#else
constexpr sf_param_desc kParams[] = {
    sf::param_enum("motion", "hold|sine|sweep|moves|poses", "hold",
                   "hold: the joints at `joints`; sine: the moving joints swing about it by `amplitude` (each a "
                   "quarter period after the one before, or as `swing` says); sweep: the swing's frequency rises "
                   "linearly from `frequency` to `sweep_to` over `sweep_time`, then starts again; moves: "
                   "point-to-point moves by `amplitude`, then the links ring; poses: each of `poses` held for "
                   "`pose_time`, in turn"),
    sf::param_map("joints", "JOINT: its value (rad, or m for a prismatic joint) at rest; the others at 0"),
    sf::param_map("swing",
                  "JOINT: its share of `amplitude` in sine, sweep and moves (e.g. shoulder: 1, elbow: -1); the "
                  "others hold. Not given: sine swings every joint, sweep and moves every joint by 1"),
    sf::param_double("amplitude", "rad", "0.3", 0, 3.2,
                     "sine, sweep: swing amplitude; moves: move size (m for a "
                     "prismatic joint)"),
    sf::param_double("frequency", "Hz", "0.2", 0, 1000, "sine: frequency; sweep: start frequency"),
    sf::param_list("poses", "",
                   "motion: poses: 'q1 q2 ... [payload]' per pose, a value per moving joint in chain order (rad, "
                   "m), then the payload (kg) if it changes"),
    sf::param_list("payload_offset", "0,0,0",
                   "where the payload sits from the EECP, in the EECP link's frame (m): off the beams' axes it "
                   "twists them"),
    sf::param_double("ee_mass", "kg", "0", 0, 1000,
                     "the EECP link's mass, halfway from its joint to the EECP (a rigid end effector)"),
    sf::param_list("gravity", "",
                   "gravity in the base link's frame, m/s^2; not given: 9.81 against the robot's up (URDF: -z)"),
    sf::param_bool("precompute", "false",
                   "rate_hz max: compute whole periods of the motion once and cycle them (noise then repeats "
                   "with the table; with drift every scan is computed)"),
    sf::param_double("ring", "m", "0", 0, 1,
                     "moves, poses: each flexible link's mode-1 tip amplitude along its beam's y (bending about its z) "
                     "when a move ends or a pose begins (0: no ringing)"),
    sf::param_double("ring_w", "m", "0", 0, 1, "the same along the beam's z (bending about its y)"),
    sf::param_double("ring_ratio", "", "0.3", -10, 10, "mode 2's tip amplitude relative to mode 1's"),
    SF_SIM_COMMON_PARAMS,
    SF_SIM_BOARD_PARAMS("strain"),
};
#endif

V3 vector_param(const sf::Params& p, const char* key) {
  const std::vector<std::string> v = p.list(key);
  if (v.size() != 3) throw sf::ParamError(key, "expected three numbers [x, y, z], found " + std::to_string(v.size()));
  V3 out;
  for (int k = 0; k < 3; ++k) {
    char* end = nullptr;
    out[k] = std::strtod(v[static_cast<size_t>(k)].c_str(), &end);
    if (v[static_cast<size_t>(k)].empty() || *end || !std::isfinite(out[k]) || std::fabs(out[k]) > 1000)
      throw sf::ParamError(key, "expected a finite number of at most 1000, found '" + v[static_cast<size_t>(k)] + "'");
  }
  return out;
}

// A JOINT: number map (joints, swing) into a value per moving joint.
std::vector<double> joint_map(const sf::Params& p, const char* key, const std::vector<std::string>& names,
                              double limit) {
  std::vector<double> out(names.size(), 0.0);
  for (const auto& e : p.map(key)) {
    const std::string at = std::string(key) + "." + e.name;
    size_t k = 0;
    while (k < names.size() && names[k] != e.name) ++k;
    if (k == names.size()) throw sf::ParamError(at, "not a moving joint of the robot");
    out[k] = sf::sim::map_number(e, at, "a number (rad or m)");
    if (std::fabs(out[k]) > limit)
      throw sf::ParamError(at, "expected a number (rad or m), found '" + *e.find("") + "'");
  }
  return out;
}

// sim_arm's own parameters.
[[maybe_unused]] SimConfig general_config(const sf::Params& p, const sf_robot& r) {
  SimConfig c;
  sf::sim::read_common(p, c);
  std::vector<std::string> names;
  for (const sf_joint* j : sf::joints(r))
    if (sf::channelled(r, *j)) names.push_back(j->name);
  c.rest = joint_map(p, "joints", names, 100);
  if (!p.map("swing").empty()) c.swing = joint_map(p, "swing", names, 10);
  if (c.swing.empty() && c.motion != sf::sim::MotionKind::kSine) c.swing.assign(names.size(), 1.0);
  c.payload_offset = vector_param(p, "payload_offset");
  c.gravity = p.list("gravity").empty() ? sf::sim::gravity_down(r, 9.81) : vector_param(p, "gravity");
  c.ring[1] = p.num("ring_w");
  const std::vector<std::string> list = p.list("poses");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string key = "poses." + std::to_string(i);
    std::vector<double> v = sf::sim::pose_numbers(list[i], key);
    for (const double x : v)
      if (std::fabs(x) > 1000) throw sf::ParamError(key, "a value out of range: '" + list[i] + "'");
    if (v.size() != names.size() && v.size() != names.size() + 1)
      throw sf::ParamError(
          key, "expected " + std::to_string(names.size()) + " joint values (then a payload), found '" + list[i] + "'");
    if (v.size() > names.size() && !(v.back() >= 0)) throw sf::ParamError(key, "a payload is a mass >= 0 kg");
    sf::sim::SimPose ps;
    ps.q.assign(v.begin(), v.begin() + static_cast<long>(names.size()));
    ps.payload = v.size() > names.size() ? v.back() : -1;
    c.poses.push_back(ps);
  }
  if (c.motion == sf::sim::MotionKind::kPoses && c.poses.empty())
    throw sf::ParamError("poses", "motion: poses needs at least one pose");
  return c;
}

SimConfig config_of(const sf::Params& p, const sf_robot& r) {
#ifdef SF_SIM_PAPER
  return sf::sim::paper_config(p, r);
#else
  return general_config(p, r);
#endif
}

// Table bounds for rate_hz: max with precompute: whole periods filling at
// least kTableMin scans (kNoisyTableMin with noise, which repeats no
// sooner), and one period of at most kTableMax scans.
constexpr size_t kTableMin = 4096, kNoisyTableMin = 65536, kTableMax = 131072;

class SimArm : public sf::Node {
 public:
  SimArm(const sf::Params& p, const sf_robot& r) : SimArm(config_of(p, r), p, r) {}
  SimArm(SimConfig c, const sf::Params& p, const sf_robot& r)
      : robot_(r), c_(std::move(c)), board_(p, r, channels_of(r)) {
    using K = sf::sim::MotionKind;
    if ((c_.ring[0] > 0 || c_.ring[1] > 0) && c_.motion != K::kPoses && c_.motion != K::kMoves)
      throw sf::ParamError(c_.ring[0] > 0 ? "ring" : "ring_w",
                           "the links ring after a move or a pose change: motion: moves or poses");
    sf::sim::check_limits(c_, r);
    if (c_.ee_mass > 0 && r.eecp_on_flexible >= 0)
      throw sf::ParamError("ee_mass", "the EECP is on a flexible link: its mass is the beam's (its density)");
    for (const sf_flexible_link* f : sf::flexible_links(r)) sections_.push_back(sf::sim::section(f->geometry));
    // Per-scan scratch, sized once.
    loads_.resize(r.n_flexible);
    d_.resize(r.n_flexible);
    r_.resize(r.n_flexible);
    nominal_.link.reserve(r.n_joints);
    deflected_.link.reserve(r.n_joints);
    q_.reserve(c_.rest.size());
    outputs_ = channels_of(r);
    truth_col_ = r.n_channels;  // the truth follows the scan
  }

  void start() override {
    board_.start(c_.seed);
    rng_.seed(c_.seed);
    normal_.reset();  // (it caches a draw: a restart must begin afresh)
    produced_ = 0;
    pacer_ = sf::sim::Pacer(c_.rate);
    dt_ = c_.max_rate ? 1 / c_.signal_rate : 1 / c_.rate;
    cols_.resize(outputs_.size());
    table_n_ = 0;
    if (c_.max_rate) plan_table();
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const uint64_t due = pacer_.due(produced_, max, timeout_ns);
    if (due == 0) return SF_OK;
    // The acquisition timestamp is when the scan is taken from the board,
    // as a real driver stamps a sample when it reads it (the signal itself
    // is evaluated at the scan's nominal time, t = k dt).
    const int64_t taken = sf::mono_ns();
    const uint32_t first = b.n;
    if (table_n_ > 0) {
      copy_from_table(b, first, static_cast<uint32_t>(due));
    } else {
      for (size_t c = 0; c < outputs_.size(); ++c) cols_[c] = sf::column(b, out_col(c));
      for (uint64_t k = 0; k < due; ++k) write_scan(first + static_cast<uint32_t>(k), produced_ + k);
    }
    sf::sim::hand_over(b, first, due, produced_, taken);
    return SF_OK;
  }

 private:
  // The scan (robot_scan()), then the truth: each flexible link's tip
  // values, the EECP's position and deflection.
  static std::vector<std::string> channels_of(const sf_robot& r) {
    std::vector<std::string> out = sf::channels::robot_scan(r);
    for (const sf_flexible_link* f : sf::flexible_links(r))
      for (const char* q : sf::channels::kTipNames) out.push_back(std::string("true_") + f->prefix + "_" + q);
    for (const char* t : sf::channels::kEecpTruth) out.push_back(t);
    return out;
  }

  // --- rate_hz: max ----------------------------------------------------------

  // Whole periods, sampled so that a period is a whole number of scans (dt
  // is the period over its scan count: within half a scan of
  // 1/signal_rate_hz), computed once into a table the reads cycle through.
  void plan_table() {
    const char* me = sf_name_;
    const double period = c_.period();
    if (!c_.precompute || board_.drifts()) {
      if (c_.precompute)
        std::fprintf(stderr, "%s: rate_hz max: drift makes every scan different; computing each one live\n", me);
      return;
    }
    const size_t per = period > 0 ? std::max<size_t>(1, static_cast<size_t>(std::llround(period * c_.signal_rate))) : 1;
    if (per > kTableMax) {
      std::fprintf(stderr,
                   "%s: rate_hz max: one period of the motion is %zu scans at %g Hz, more than the %zu-scan table; "
                   "computing each scan live\n",
                   me, per, c_.signal_rate, kTableMax);
      return;
    }
    if (period > 0) dt_ = period / static_cast<double>(per);
    const size_t least = c_.noise > 0 ? kNoisyTableMin : kTableMin;
    const size_t periods = per >= least ? 1 : (least + per - 1) / per;
    table_n_ = per * periods;
    table_.assign(outputs_.size() * table_n_, 0.0);
    for (size_t c = 0; c < outputs_.size(); ++c) cols_[c] = table_.data() + c * table_n_;
    for (size_t k = 0; k < table_n_; ++k) write_scan(static_cast<uint32_t>(k), k);
    char what[128];
    if (period > 0)
      std::snprintf(what, sizeof what, "%zu period%s of %zu scans", periods, periods == 1 ? "" : "s", per);
    else
      std::snprintf(what, sizeof what, "a held pose");
    std::fprintf(stderr, "%s: rate_hz max: cycling a precomputed table of %zu scans (%s, signal at %.6g Hz)%s\n", me,
                 table_n_, what, 1 / dt_, c_.noise > 0 ? "; the noise repeats with it" : "");
  }

  void copy_from_table(sf_block& b, uint32_t first, uint32_t due) {
    size_t at = static_cast<size_t>(produced_ % table_n_);
    uint32_t done = 0;
    while (done < due) {
      const uint32_t run = static_cast<uint32_t>(std::min<size_t>(due - done, table_n_ - at));
      for (size_t c = 0; c < outputs_.size(); ++c)
        std::memcpy(sf::column(b, out_col(c)) + first + done, table_.data() + c * table_n_ + at, run * sizeof(double));
      done += run;
      at = (at + run) % table_n_;
    }
    double* t = sf::column(b, out_col(0));  // t keeps advancing across cycles
    for (uint32_t i = 0; i < due; ++i) t[first + i] = static_cast<double>(produced_ + i) * dt_;
  }

  // --- the structure ---------------------------------------------------------

  // Modal tip amplitudes of flexible link f ringing `since` seconds into a
  // pose, in its y (plane 0: about z, EIz) and z (plane 1: EIy): mode r
  // starts at ring (times ring_ratio for mode 2) and decays at its own
  // natural frequency, omega_r = (beta_r L)^2 sqrt(EI / (rho A)) / L^2.
  void modal_amplitudes(uint32_t f, double since, double q[2][2]) const {
    const sf_flexible_link& fl = *sf_robot_flexible(&robot_, f);
    const double L = fl.geometry.length, E = fl.material.youngs_modulus;
    const double inertia[2] = {sections_[f].inertia_z, sections_[f].inertia_y};
    for (int plane = 0; plane < 2; ++plane)
      for (int r = 0; r < 2; ++r) {
        q[plane][r] = 0;
        if (since < 0 || c_.ring[plane] == 0) continue;
        const double w =
            sf::sim::kBetaL[r] * sf::sim::kBetaL[r] * std::sqrt(E * inertia[plane] / statics_.kg_per_m(f)) / (L * L);
        const double wd = w * std::sqrt(1 - c_.damping * c_.damping);
        q[plane][r] =
            c_.ring[plane] * (r ? c_.ring_ratio : 1.0) * std::exp(-c_.damping * w * since) * std::cos(wd * since);
      }
  }

  // One flexible link's gages from its loads (docs/model.md section 2's
  // faces and rosettes), and its closed-form tip values (u v w tx ty tz),
  // with the modes' shapes added where it rings.
  void write_link(uint32_t f, const sf::sim::LinkLoad& ld, double since, size_t i, V3& d, V3& r) {
    const sf_flexible_link& fl = *sf_robot_flexible(&robot_, f);
    const sf_link_geometry& g = fl.geometry;
    const sf::sim::Section& sec = sections_[f];
    const double E = fl.material.youngs_modulus, G = fl.material.shear_modulus, nu = fl.material.poisson;
    const double L = g.length, EIz = E * sec.inertia_z, EIy = E * sec.inertia_y, EA = E * sec.area;
    double q[2][2];
    modal_amplitudes(f, since, q);
    // The modes' sum of derivative n at x in plane p (v'' or w'' for n = 2).
    auto modes = [&](int p, double x, int n) {
      return q[p][0] == 0 && q[p][1] == 0 ? 0.0
                                          : q[p][0] * sf::sim::mode(0, L, x, n) + q[p][1] * sf::sim::mode(1, L, x, n);
    };
    // At x from the clamped end, with a = L - x: Mz = mz + a Fy + a^2 qy / 2,
    // My = my - a Fz - a^2 qz / 2 (e_x x F), N = Fx + a qx, T = mx.
    auto kv = [&](double x) {
      const double a = L - x;
      return (ld.moment.z() + a * ld.force.y() + a * a * ld.q.y() / 2) / EIz + modes(0, x, 2);
    };
    auto kw = [&](double x) {
      const double a = L - x;
      return -(ld.moment.y() - a * ld.force.z() - a * a * ld.q.z() / 2) / EIy + modes(1, x, 2);
    };
    auto axial = [&](double x) { return (ld.force.x() + (L - x) * ld.q.x()) / EA; };
    const double gamma = ld.moment.x() * sec.shear_per_torque / G;
    namespace ch = sf::channels;
    const size_t first = static_cast<size_t>(ch::scan_first_strain(robot_, static_cast<int>(f)));
    const int n = static_cast<int>(g.n_sets);
    // Each gage where it really sits, read through the board.
    for (int j = 0; j < n; ++j) {
      const double x = board_.station(f, static_cast<size_t>(j));
      const auto on_face = sf::sim::gage_set_strains(axial(x), kv(x) * g.h / 2, kw(x) * g.b / 2);
      for (int k = 0; k < ch::kGagesPerSet; ++k) {
        const size_t o = first + static_cast<size_t>(ch::gage_index(j, k));
        cols_[o][i] = board_.reading(on_face[k] + gauss(), o);
      }
    }
    const double xr = board_.station(f, static_cast<size_t>(n));
    const double ea = axial(xr), bend = kv(xr) * g.h / 2;
    for (int face = 0; face < ch::kRosettes; ++face) {
      const auto element = sf::sim::rosette_strains(face == ch::kRosettePlusY, ea, bend, nu, gamma);
      for (int e = 0; e < ch::kRosetteElements; ++e) {
        const size_t o = first + static_cast<size_t>(ch::rosette_index(n, face, e));
        cols_[o][i] = board_.reading(element[e] + gauss(), o);
      }
    }
    // Tip values: v = int kv (L - x), tz = int kv; w = int kw (L - x), ty = -int kw.
    const double L2 = L * L, L3 = L2 * L, L4 = L3 * L;
    d.x() = (ld.force.x() * L + ld.q.x() * L2 / 2) / EA;
    // Each mode is 1 at the tip (sim_beam.hpp's normalisation).
    d.y() = (ld.moment.z() * L2 / 2 + ld.force.y() * L3 / 3 + ld.q.y() * L4 / 8) / EIz + q[0][0] + q[0][1];
    d.z() = (-ld.moment.y() * L2 / 2 + ld.force.z() * L3 / 3 + ld.q.z() * L4 / 8) / EIy + q[1][0] + q[1][1];
    r.x() = ld.moment.x() * L / (G * sec.torsion_j);
    r.y() = -(-ld.moment.y() * L + ld.force.z() * L2 / 2 + ld.q.z() * L3 / 6) / EIy - modes(1, L, 1);
    r.z() = (ld.moment.z() * L + ld.force.y() * L2 / 2 + ld.q.y() * L3 / 6) / EIz + modes(0, L, 1);
    const double tip[6] = {d.x(), d.y(), d.z(), r.x(), r.y(), r.z()};
    for (int k = 0; k < 6; ++k) cols_[truth_col_ + 6 * f + static_cast<size_t>(k)][i] = tip[k];
  }

  // Scan k into row i of cols_.
  void write_scan(uint32_t i, uint64_t k) {
    const double t = static_cast<double>(k) * dt_;
    double payload, since;
    V3 offset;
    c_.at(t, q_, payload, offset, since);
    board_.at_time(t);
    sf::sim::compose_arm(robot_, q_, nullptr, nullptr, nominal_);
    statics_.loads(nominal_, c_.gravity, payload, offset, c_.ee_mass, loads_);
    cols_[0][i] = t;
    for (size_t c = 0; c < q_.size(); ++c) cols_[1 + c][i] = q_[c];
    const size_t n_act = robot_.n_actuators;
    for (size_t c = 0; c < n_act; ++c) cols_[1 + q_.size() + c][i] = 0.0;  // strokes: not simulated
    for (uint32_t f = 0; f < robot_.n_flexible; ++f) write_link(f, loads_[f], since, i, d_[f], r_[f]);
    sf::sim::compose_arm(robot_, q_, d_.data(), r_.data(), deflected_);
    const V3 p = deflected_.eecp.translation();
    const V3 dp = p - nominal_.eecp.translation();
    const size_t tc = truth_col_ + 6 * robot_.n_flexible;
    for (int c = 0; c < 3; ++c) {
      cols_[tc + static_cast<size_t>(c)][i] = p[c];
      cols_[tc + 3 + static_cast<size_t>(c)][i] = dp[c];
    }
  }

  double gauss() { return c_.noise > 0 ? c_.noise * normal_(rng_) : 0.0; }

  sf_robot robot_;        // valid until destroy(): the host keeps what it points into
  SimConfig c_;           // the motion, the loads, the pacing (sim_motion.hpp)
  sf::sim::Board board_;  // the gages' hardware (sim_board.hpp)
#ifdef SF_SIM_PAPER
  const char* sf_name_ = "sim";
#else
  const char* sf_name_ = "sim_arm";
#endif
  double dt_ = 1e-3;
  uint64_t produced_ = 0;
  sf::sim::Pacer pacer_;
  std::vector<double> q_;
  std::vector<double> table_;  // rate_hz max: table_n_ scans, column-major
  size_t table_n_ = 0;
  std::vector<sf::sim::Section> sections_;
  sf::sim::Statics statics_{robot_};  // the loads' sources (sim_statics.hpp)
  std::vector<V3> d_, r_;             // per scan: the links' tip values
  std::vector<sf::sim::LinkLoad> loads_;
  sf::sim::ArmPose nominal_, deflected_;
  std::vector<double*> cols_;
  size_t truth_col_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

}  // namespace

#ifdef SF_SIM_PAPER
STRAINFLOW_PLUGIN(SimArm, SF_KIND_DRIVER, "sim", "1.0", "driver",
                  "sim_arm under the paper's graphs' parameters: quarter bridges on the robot under gravity and an "
                  "off-axis payload, shoulder and elbow motion, ringing, noise, offsets, drift; truth channels; paced "
                  "or max rate",
                  kParams)
#else
STRAINFLOW_PLUGIN(SimArm, SF_KIND_DRIVER, "sim_arm", "1.1", "simulation",
                  "any described arm as a loaded structure under gravity, a payload and an end effector, read "
                  "through a board of quarter bridges: gage readings and closed-form truth (docs/robots.md)",
                  kParams)
#endif
