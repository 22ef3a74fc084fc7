// SPDX-License-Identifier: Apache-2.0
// sim_arm: any described arm (docs/robots.md) as a loaded structure, read
// through its gages. The joints move (hold, a sine on every joint, or a
// list of poses); each flexible link is a cantilever from its joint,
// loaded by its own weight and by everything beyond its tip (the flexible
// links after it, at their centres of mass, and a payload at the EECP,
// which may sit off it): internal forces from statics in the pose the
// joints give, strains from beam theory at the gages (axial force, bending
// about both axes, Bredt torsion of a tube on the rosettes), plus noise,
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

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "sim_arm_chain.hpp"
#include "sim_beam.hpp"
#include "sim_board.hpp"
#include "sim_pacing.hpp"
#include "sim_params.hpp"

namespace {

using sf::sim::V3;

constexpr sf_param_desc kParams[] = {
    sf::param_double("rate_hz", "Hz", "1000", 0.001, 10e6,
                     "scans per second, real-time paced; 'max': as fast as possible", SF_PARAM_ALLOW_MAX),
    sf::param_enum("motion", "hold|sine|poses", "hold",
                   "hold: the joints at `joints`; sine: every moving joint swings about it by `amplitude`, each a "
                   "quarter period after the one before; poses: each of `poses` held for `pose_time`, in turn"),
    sf::param_map("joints", "JOINT: its value (rad, or m for a prismatic joint) at rest; the others at 0"),
    sf::param_double("amplitude", "rad", "0.3", 0, 3.2, "sine: swing amplitude (m for a prismatic joint)"),
    sf::param_double("frequency", "Hz", "0.2", 0, 1000, "sine: frequency"),
    sf::param_list("poses", "",
                   "motion: poses: 'q1 q2 ... [payload]' per pose, a value per moving joint in chain order (rad, "
                   "m), then the payload (kg) if it changes"),
    sf::param_double("pose_time", "s", "1", 0.001, 1e6, "motion: poses: how long each pose is held"),
    sf::param_double("payload", "kg", "0", 0, 1000, "mass at the EECP"),
    sf::param_list("payload_offset", "0,0,0",
                   "where the payload sits from the EECP, in the EECP link's frame (m): off the beams' axes it "
                   "twists them (torsion, simulated for tube sections)"),
    sf::param_list("gravity", "0,0,-9.81", "gravity in the base link's frame, m/s^2 (URDF: z up)"),
    sf::param_double("noise", "m/m", "0", 0, 1, "standard deviation of gage noise"),
    sf::param_int("seed", "", "1", 0, 4294967295.0, "noise seed (runs are deterministic)"),
    sf::param_double("signal_rate_hz", "Hz", "10000", 1, 1e9,
                     "rate_hz max: the signal's own scan rate (channel t advances 1/signal_rate_hz a scan)"),
    sf::param_double("ring", "m", "0", 0, 1,
                     "motion: poses: each flexible link's mode-1 tip amplitude along its y (bending about its z) "
                     "when a pose begins (0: no ringing)"),
    sf::param_double("ring_w", "m", "0", 0, 1, "the same along the link's z (bending about its y)"),
    sf::param_double("ring_ratio", "", "0.3", -10, 10, "mode 2's tip amplitude relative to mode 1's"),
    sf::param_double("damping", "", "0.02", 0, 1, "modal damping ratio of both modes"),
    SF_SIM_BOARD_PARAMS("strain"),
};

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

// One flexible link's loads, in its frame: the weight per length q along
// it, and at its tip the force and moment of everything beyond.
struct LinkLoad {
  V3 q, force, moment;
};

class SimArm : public sf::Node {
 public:
  SimArm(const sf::Params& p, const sf_robot& r) : robot_(r), board_(p, r, channels_of(r)) {
    max_rate_ = p.is_max("rate_hz");
    rate_ = max_rate_ ? 0 : p.num("rate_hz");
    const std::string motion = p.str("motion");
    sine_ = motion == "sine";
    poses_ = motion == "poses";
    amp_ = p.num("amplitude");
    freq_ = p.num("frequency");
    pose_time_ = p.num("pose_time");
    payload_ = p.num("payload");
    payload_offset_ = vector_param(p, "payload_offset");
    gravity_ = vector_param(p, "gravity");
    noise_ = p.num("noise");
    seed_ = static_cast<uint64_t>(p.integer("seed"));
    signal_rate_ = p.num("signal_rate_hz");
    ring_[0] = p.num("ring");
    ring_[1] = p.num("ring_w");
    ring_ratio_ = p.num("ring_ratio");
    damping_ = p.num("damping");
    if ((ring_[0] > 0 || ring_[1] > 0) && !poses_)
      throw sf::ParamError(ring_[0] > 0 ? "ring" : "ring_w", "the links ring after a pose change: motion: poses");
    for (const sf_joint* j : sf::joints(r))
      if (j->type != SF_JOINT_FIXED) names_.push_back(j->name);
    rest_.assign(names_.size(), 0.0);
    for (const auto& e : p.map("joints")) {
      size_t k = 0;
      while (k < names_.size() && names_[k] != e.name) ++k;
      if (k == names_.size()) throw sf::ParamError("joints." + e.name, "not a moving joint of the robot");
      const std::string* v = e.find("");
      char* end = nullptr;
      rest_[k] = v ? std::strtod(v->c_str(), &end) : NAN;
      if (!v || v->empty() || *end || !std::isfinite(rest_[k]) || std::fabs(rest_[k]) > 100)
        throw sf::ParamError("joints." + e.name, "expected a number (rad or m), found '" + (v ? *v : "a map") + "'");
    }
    read_poses(p.list("poses"));
    for (const sf_flexible_link* f : sf::flexible_links(r)) {
      sections_.push_back(sf::sim::section(f->geometry));
      kg_per_m_.push_back(f->material.density * sections_.back().area);
    }
    // Per-scan scratch, sized once.
    centre_.resize(r.n_flexible);
    loads_.resize(r.n_flexible);
    d_.resize(r.n_flexible);
    r_.resize(r.n_flexible);
    nominal_.link.reserve(r.n_joints);
    deflected_.link.reserve(r.n_joints);
    q_.reserve(rest_.size());
    outputs_ = channels_of(r);
    truth_col_ = sf::channels::robot_scan(r).size();
  }

  void start() override {
    board_.start(seed_);
    rng_.seed(seed_);
    normal_.reset();
    produced_ = 0;
    pacer_ = sf::sim::Pacer(rate_);
    dt_ = max_rate_ ? 1 / signal_rate_ : 1 / rate_;
    cols_.resize(outputs_.size());
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const uint64_t due = pacer_.due(produced_, max, timeout_ns);
    if (due == 0) return SF_OK;
    const int64_t taken = sf::mono_ns();
    const uint32_t first = b.n;
    for (size_t c = 0; c < outputs_.size(); ++c) cols_[c] = sf::column(b, out_col(c));
    for (uint64_t k = 0; k < due; ++k) write_scan(first + static_cast<uint32_t>(k), produced_ + k);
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
    for (const char* t : {"true_x", "true_y", "true_z", "true_dx", "true_dy", "true_dz"}) out.push_back(t);
    return out;
  }

  void read_poses(const std::vector<std::string>& list) {
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string key = "poses." + std::to_string(i);
      std::vector<double> v = sf::sim::pose_numbers(list[i], key);
      for (const double x : v)
        if (std::fabs(x) > 1000) throw sf::ParamError(key, "a value out of range: '" + list[i] + "'");
      if (v.size() != rest_.size() && v.size() != rest_.size() + 1)
        throw sf::ParamError(key, "expected " + std::to_string(rest_.size()) +
                                      " joint values (then a payload), found '" + list[i] + "'");
      if (v.size() > rest_.size() && !(v.back() >= 0)) throw sf::ParamError(key, "a payload is a mass >= 0 kg");
      if (v.size() == rest_.size()) v.push_back(-1);  // the node's payload
      poses_list_.push_back(v);
    }
    if (poses_ && poses_list_.empty()) throw sf::ParamError("poses", "motion: poses needs at least one pose");
  }

  // The joints and payload at time t; since: seconds into the pose (poses).
  void pose(double t, std::vector<double>& q, double& payload, double& since) const {
    since = poses_ ? t - std::floor(t / pose_time_) * pose_time_ : -1;
    q = rest_;
    payload = payload_;
    if (sine_)
      for (size_t k = 0; k < q.size(); ++k)
        q[k] += amp_ * std::sin(2 * M_PI * freq_ * t - static_cast<double>(k) * M_PI / 2);
    if (poses_) {
      const auto& ps = poses_list_[static_cast<size_t>(std::fmod(std::floor(t / pose_time_), poses_list_.size()))];
      std::copy(ps.begin(), ps.end() - 1, q.begin());
      if (ps.back() >= 0) payload = ps.back();
    }
  }

  // Statics in the nominal pose: each flexible link's loads in its frame,
  // into loads_ (sized at creation: read() allocates nothing).
  void compute_loads(const sf::sim::ArmPose& pose, double payload) {
    const uint32_t nf = robot_.n_flexible;
    for (uint32_t f = 0; f < nf; ++f) {
      const double L = sf_robot_flexible(&robot_, f)->geometry.length;
      centre_[f] = pose.link[sf_robot_flexible(&robot_, f)->joint] * V3(L / 2, 0, 0);
    }
    const V3 payload_at = pose.eecp * payload_offset_;
    for (uint32_t f = 0; f < nf; ++f) {
      const sf_flexible_link& fl = *sf_robot_flexible(&robot_, f);
      const sf::sim::Iso& frame = pose.link[fl.joint];
      const V3 tip = frame * V3(fl.geometry.length, 0, 0);
      // Everything beyond the tip: the payload, every later link at its centre.
      V3 force = payload * gravity_, moment = (payload_at - tip).cross(payload * gravity_);
      for (uint32_t g = f + 1; g < nf; ++g) {
        const V3 weight = kg_per_m_[g] * sf_robot_flexible(&robot_, g)->geometry.length * gravity_;
        force += weight;
        moment += (centre_[g] - tip).cross(weight);
      }
      const Eigen::Matrix3d to_local = frame.linear().transpose();
      loads_[f] = {to_local * (kg_per_m_[f] * gravity_), to_local * force, to_local * moment};
    }
  }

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
        if (since < 0 || ring_[plane] == 0) continue;
        const double w =
            sf::sim::kBetaL[r] * sf::sim::kBetaL[r] * std::sqrt(E * inertia[plane] / kg_per_m_[f]) / (L * L);
        const double wd = w * std::sqrt(1 - damping_ * damping_);
        q[plane][r] = ring_[plane] * (r ? ring_ratio_ : 1.0) * std::exp(-damping_ * w * since) * std::cos(wd * since);
      }
  }

  // One flexible link's gages from its loads (docs/model.md section 2's
  // faces and rosettes), and its closed-form tip values (u v w tx ty tz),
  // with the modes' shapes added where it rings.
  void write_link(uint32_t f, const LinkLoad& ld, double since, size_t i, V3& d, V3& r) {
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
    const double gamma = sec.torsion_j > 0 ? ld.moment.x() * sec.shear_per_torque / G : 0.0;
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
    r.x() = sec.torsion_j > 0 ? ld.moment.x() * L / (G * sec.torsion_j) : 0.0;
    r.y() = -(-ld.moment.y() * L + ld.force.z() * L2 / 2 + ld.q.z() * L3 / 6) / EIy - modes(1, L, 1);
    r.z() = (ld.moment.z() * L + ld.force.y() * L2 / 2 + ld.q.y() * L3 / 6) / EIz + modes(0, L, 1);
    const double tip[6] = {d.x(), d.y(), d.z(), r.x(), r.y(), r.z()};
    for (int k = 0; k < 6; ++k) cols_[truth_col_ + 6 * f + static_cast<size_t>(k)][i] = tip[k];
  }

  void write_scan(uint32_t i, uint64_t k) {
    const double t = static_cast<double>(k) * dt_;
    double payload, since;
    pose(t, q_, payload, since);
    board_.at_time(t);
    sf::sim::compose_arm(robot_, q_, nullptr, nullptr, nominal_);
    compute_loads(nominal_, payload);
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

  double gauss() { return noise_ > 0 ? noise_ * normal_(rng_) : 0.0; }

  sf_robot robot_;        // valid until destroy(): the host keeps what it points into
  sf::sim::Board board_;  // the gages' hardware (sim_board.hpp)
  bool max_rate_ = false, sine_ = false, poses_ = false;
  double rate_ = 0, amp_ = 0, freq_ = 0, pose_time_ = 1, payload_ = 0, noise_ = 0, signal_rate_ = 1e4, dt_ = 1e-3;
  double ring_[2] = {0, 0}, ring_ratio_ = 0.3, damping_ = 0.02;
  V3 payload_offset_, gravity_;
  uint64_t seed_ = 1, produced_ = 0;
  sf::sim::Pacer pacer_;
  std::vector<double> rest_, q_;
  std::vector<std::string> names_;
  std::vector<std::vector<double>> poses_list_;
  std::vector<sf::sim::Section> sections_;
  std::vector<double> kg_per_m_;    // each flexible link's mass per length
  std::vector<V3> centre_, d_, r_;  // per scan: links' centres of mass, tip values
  std::vector<LinkLoad> loads_;
  sf::sim::ArmPose nominal_, deflected_;
  std::vector<double*> cols_;
  size_t truth_col_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

}  // namespace

STRAINFLOW_PLUGIN(SimArm, SF_KIND_DRIVER, "sim_arm", "1.0", "simulation",
                  "any described arm as a loaded structure under gravity and a payload: gage strains and closed-form "
                  "truth (docs/robots.md)",
                  kParams)
