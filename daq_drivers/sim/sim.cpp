// SPDX-License-Identifier: Apache-2.0
// sim: the default robot as a loaded structure, read through quarter
// bridges. Each flexible link is a cantilever from its clamped end, loaded
// by its own weight and by everything beyond it (the next link, the
// end-effector link, a payload that may sit off the arm plane), in the pose
// the joint motion gives; the gages read the beam-theory strains at their
// positions (docs/model.md section 2 layout): axial force, in-plane and
// out-of-plane bending, Bredt torsion of the tube on the rosettes, the first
// two bending modes ringing after a move, noise, per-gage zero offsets and
// a thermal drift. The board reports quarter-bridge ratios (V/V, or volts).
//
// This is deliberately independent of the estimator code: strains come from
// internal forces, not from the estimator's matrices, and the truth channels
// (local tip values, the EECP position and deflection in G) come from the
// closed-form cantilever formulas and this file's own rotation algebra, so
// a run of sim -> condition -> lagrange -> chain is a real check.
#include <strainflow/channels.hpp>
#include <strainflow/paper_arm.hpp>
#include <strainflow/plugin.hpp>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "sim_beam.hpp"
#include "sim_board.hpp"
#include "sim_pacing.hpp"
#include "sim_params.hpp"

namespace {

using sf::sim::apply;
using sf::sim::kBetaL;
using sf::sim::Load;
using sf::sim::local_load;
using sf::sim::Mat3;
using sf::sim::mode;
using sf::sim::mul;
using sf::sim::rot_vec;
using sf::sim::rot_z;
using sf::sim::section;
using sf::sim::Section;
using sf::sim::Tip;
using sf::sim::Vec3;

constexpr sf_param_desc kParams[] = {
    sf::param_double("rate_hz", "Hz", "1000", 0.001, 10e6,
                     "scans per second, real-time paced; 'max': as fast as possible", SF_PARAM_ALLOW_MAX),
    sf::param_enum("motion", "hold|sine|sweep|moves|poses", "hold",
                   "hold: fixed pose; sine: shoulder and elbow swing; sweep: the swing's frequency rises linearly "
                   "from `frequency` to `sweep_to` over `sweep_time`, then starts again; moves: point-to-point "
                   "moves, then the links ring; poses: each of `poses` held for `pose_time`, in turn"),
    sf::param_double("shoulder", "rad", "0", -3.2, 3.2, "shoulder angle phi1 (centre of the motion)"),
    sf::param_double("elbow", "rad", "0", -3.2, 3.2, "elbow angle phi2 - phi1 (centre of the motion)"),
    sf::param_double("yaw", "rad", "0", -7, 7, "base yaw"),
    sf::param_double("amplitude", "rad", "0.3", 0, 3.2, "swing amplitude (sine, sweep) or move size (moves)"),
    sf::param_double("frequency", "Hz", "0.2", 0, 1000, "sine frequency; sweep: start frequency"),
    sf::param_double("sweep_to", "Hz", "5", 0, 1000, "sweep: end frequency"),
    sf::param_double("sweep_time", "s", "10", 0.001, 1e6, "sweep: duration of one sweep"),
    sf::param_double("payload", "kg", "0", 0, 1000, "mass at the EECP"),
    sf::param_double("payload_offset", "m", "0", -10, 10,
                     "the payload's offset from the EECP along +Z of the arm plane: twists the links (torsion on "
                     "the rosettes) and bends them out of the plane"),
    sf::param_double("ee_mass", "kg", "2", 0, 1000, "end-effector link mass, at its middle"),
    sf::param_double("gravity", "m/s^2", "9.81", 0, 100, "gravity, along -Y"),
    sf::param_double("noise", "m/m", "0", 0, 1, "standard deviation of gage noise"),
    sf::param_int("seed", "", "1", 0, 4294967295.0, "noise and offset seed (runs are deterministic)"),
    sf::param_double("move_period", "s", "2", 0.01, 1e6, "moves: time from the start of one move to the next"),
    sf::param_double("move_time", "s", "0.3", 0.001, 1e6, "moves: duration of a move (cosine profile)"),
    sf::param_double("ring", "m", "0", 0, 1, "moves: tip amplitude of mode 1 when a move ends (0: no ringing)"),
    sf::param_double("ring_ratio", "", "0.3", -10, 10, "moves: mode 2's tip amplitude relative to mode 1's"),
    sf::param_double("damping", "", "0.02", 0, 1, "modal damping ratio of both modes"),
    sf::param_list("poses", "",
                   "motion: poses: 'shoulder elbow [yaw [payload [payload_offset]]]' per pose (rad, kg, m; what "
                   "is left out takes the node's own value)"),
    sf::param_double("pose_time", "s", "1", 0.001, 1e6, "motion: poses: how long each pose is held"),
    SF_SIM_BOARD_PARAMS("bridge"),
    sf::param_double("signal_rate_hz", "Hz", "10000", 1, 1e9,
                     "rate_hz max: the signal's own scan rate (channel t advances 1/signal_rate_hz a scan)"),
    sf::param_bool("precompute", "true",
                   "rate_hz max: compute whole periods of the motion once and cycle them (noise then repeats "
                   "with the table; off, or with drift, every scan is computed)"),
};

// Table bounds for rate_hz: max: whole periods filling at least kTableMin
// scans (kNoisyTableMin with noise, which repeats no sooner), and one period
// of at most kTableMax scans (the table stays under 2 kNoisyTableMin scans,
// about 60 MB for the default robot).
constexpr size_t kTableMin = 4096, kNoisyTableMin = 65536, kTableMax = 131072;

class Sim : public sf::Node {
 public:
  Sim(const sf::Params& p, const sf_robot& arm) : Sim(p, arm, sf::paper_arm(arm)) {}
  Sim(const sf::Params& p, const sf_robot& arm, const sf_paper_arm& r) : robot_(r), board_(p, arm, channels_of(r)) {
    max_rate_ = p.is_max("rate_hz");
    rate_ = max_rate_ ? 0 : p.num("rate_hz");
    const std::string motion = p.str("motion");
    sine_ = motion == "sine";
    sweep_ = motion == "sweep";
    moves_ = motion == "moves";
    poses_ = motion == "poses";
    pose_time_ = p.num("pose_time");
    move_period_ = p.num("move_period");
    move_time_ = std::min(p.num("move_time"), move_period_);
    ring_ = p.num("ring");
    ring_ratio_ = p.num("ring_ratio");
    damping_ = p.num("damping");
    shoulder_ = p.num("shoulder");
    elbow_ = p.num("elbow");
    yaw_ = p.num("yaw");
    amp_ = p.num("amplitude");
    freq_ = p.num("frequency");
    sweep_to_ = p.num("sweep_to");
    sweep_time_ = p.num("sweep_time");
    payload_ = p.num("payload");
    payload_offset_ = p.num("payload_offset");
    ee_mass_ = p.num("ee_mass");
    g_ = p.num("gravity");
    noise_ = p.num("noise");
    seed_ = static_cast<uint64_t>(p.integer("seed"));
    signal_rate_ = p.num("signal_rate_hz");
    precompute_ = p.flag("precompute");
    outputs_ = channels_of(r);
    truth_col_ = sf::channels::robot_scan(r).size();
    sec_[0] = section(r.link2);
    sec_[1] = section(r.link3);
    read_poses(p);
    if (payload_offset_ != 0 && payload_ > 0)
      for (int l = 0; l < 2; ++l)
        if (sec_[l].torsion_j <= 0)
          throw std::invalid_argument(
              std::string("payload_offset: torsion is simulated for tube sections (Bredt); link ") + (l ? "l3" : "l2") +
              " is solid (section.wall: 0)");
  }

  void start() override {
    board_.start(seed_);
    rng_.seed(seed_);
    normal_.reset();  // (it caches a draw: a restart must begin afresh)
    produced_ = 0;
    pacer_ = sf::sim::Pacer(rate_);
    dt_ = max_rate_ ? 1 / signal_rate_ : 1 / rate_;
    table_n_ = 0;
    if (max_rate_) plan_table();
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
      double* cols[kMaxOutputs];
      for (size_t c = 0; c < outputs_.size(); ++c) cols[c] = sf::column(b, out_col(c));
      for (uint64_t k = 0; k < due; ++k) write_scan(cols, first + k, produced_ + k);
    }
    sf::sim::hand_over(b, first, due, produced_, taken);
    return SF_OK;
  }

 private:
  static constexpr size_t kMaxOutputs = 6 + 2 * (4 * SF_MAX_GAGE_SETS + sf::channels::kRosetteStrains) + 14;

  // The scan (robot_scan()) and the truth channels.
  static std::vector<std::string> channels_of(const sf_paper_arm& r) {
    std::vector<std::string> out = sf::channels::robot_scan(r);
    for (const char* t : sf::channels::kTruthNames) out.push_back(t);
    return out;
  }

  // --- the poses ---------------------------------------------------------------

  struct Pose {
    double shoulder, elbow, yaw, payload, payload_offset;
  };

  void read_poses(const sf::Params& p) {
    const std::vector<std::string> list = p.list("poses");
    if (!poses_) {
      if (!list.empty()) throw sf::ParamError("poses", "is read with motion: poses only");
      return;
    }
    if (list.empty()) throw sf::ParamError("poses", "motion: poses needs at least one pose");
    for (size_t k = 0; k < list.size(); ++k) {
      const std::vector<double> v = sf::sim::pose_numbers(list[k], "poses." + std::to_string(k));
      if (v.size() < 2 || v.size() > 5)
        throw sf::ParamError("poses." + std::to_string(k),
                             "expected 'shoulder elbow [yaw [payload [payload_offset]]]', found '" + list[k] + "'");
      Pose ps{v[0], v[1], v.size() > 2 ? v[2] : yaw_, v.size() > 3 ? v[3] : payload_,
              v.size() > 4 ? v[4] : payload_offset_};
      if (ps.payload < 0) throw sf::ParamError("poses." + std::to_string(k), "a payload is not negative");
      if (ps.payload_offset != 0 && ps.payload > 0)
        for (int l = 0; l < 2; ++l)
          if (sec_[l].torsion_j <= 0)
            throw sf::ParamError("poses." + std::to_string(k),
                                 "payload_offset: torsion is simulated for tube sections (Bredt) only");
      pose_list_.push_back(ps);
    }
  }

  // --- rate_hz: max ----------------------------------------------------------

  // The motion's period, 0 for one that never changes, < 0 for none.
  double motion_period() const {
    if (sine_ && freq_ > 0) return 1 / freq_;
    if (sweep_) return sweep_time_;
    if (moves_) return 2 * move_period_;
    if (poses_) return pose_time_ * static_cast<double>(pose_list_.size());
    return 0;
  }

  // Whole periods, sampled so that a period is a whole number of scans (dt
  // is the period over its scan count: within half a scan of
  // 1/signal_rate_hz), computed once into a table the reads cycle through.
  void plan_table() {
    const double period = motion_period();
    if (!precompute_ || board_.drifts()) {
      if (precompute_)
        std::fprintf(stderr, "sim: rate_hz max: drift makes every scan different; computing each one live\n");
      return;
    }
    const size_t per = period > 0 ? std::max<size_t>(1, static_cast<size_t>(std::llround(period * signal_rate_))) : 1;
    if (per > kTableMax) {
      std::fprintf(stderr,
                   "sim: rate_hz max: one period of the motion is %zu scans at %g Hz, more than the %zu-scan table; "
                   "computing each scan live\n",
                   per, signal_rate_, kTableMax);
      return;
    }
    if (period > 0) dt_ = period / static_cast<double>(per);
    const size_t least = noise_ > 0 ? kNoisyTableMin : kTableMin;
    const size_t periods = per >= least ? 1 : (least + per - 1) / per;
    table_n_ = per * periods;
    table_.assign(outputs_.size() * table_n_, 0.0);
    double* cols[kMaxOutputs];
    for (size_t c = 0; c < outputs_.size(); ++c) cols[c] = table_.data() + c * table_n_;
    for (size_t k = 0; k < table_n_; ++k) write_scan(cols, k, k);
    char what[128];
    if (period > 0)
      std::snprintf(what, sizeof what, "%zu period%s of %zu scans", periods, periods == 1 ? "" : "s", per);
    else
      std::snprintf(what, sizeof what, "a held pose");
    std::fprintf(stderr, "sim: rate_hz max: cycling a precomputed table of %zu scans (%s, signal at %.6g Hz)%s\n",
                 table_n_, what, 1 / dt_, noise_ > 0 ? "; the noise repeats with it" : "");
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
    double* t = sf::column(b, out_col(sf::channels::kScanTime));  // t keeps advancing across cycles
    for (uint32_t i = 0; i < due; ++i) t[first + i] = static_cast<double>(produced_ + i) * dt_;
  }

  // --- the structure ---------------------------------------------------------

  // Joint angles at signal time t; ring_time: seconds since the last move
  // ended (< 0: none yet).
  void pose(double t, double& sh, double& el, double& ring_time) const {
    sh = shoulder_, el = elbow_;
    ring_time = -1;
    if (sine_) {
      const double s = amp_ * std::sin(2 * M_PI * freq_ * t);
      sh += s;
      el -= s;
    } else if (sweep_) {
      // Linear chirp: the phase's rate rises from frequency to sweep_to.
      const double tau = std::fmod(t, sweep_time_);
      const double s = amp_ * std::sin(2 * M_PI * (freq_ * tau + (sweep_to_ - freq_) * tau * tau / (2 * sweep_time_)));
      sh += s;
      el -= s;
    } else if (moves_) {
      // Moves alternate between the centre pose and centre + amplitude
      // (shoulder up, elbow down), each a cosine blend over move_time.
      const double k = std::floor(t / move_period_), in = t - k * move_period_;
      const bool out = static_cast<long long>(k) % 2 == 0;
      const double blend = in < move_time_ ? (1 - std::cos(M_PI * in / move_time_)) / 2 : 1.0;
      const double frac = out ? blend : 1 - blend;
      sh += amp_ * frac;
      el -= amp_ * frac;
      if (in >= move_time_) ring_time = in - move_time_;
    }
  }

  // Scan k into row i of the output columns.
  void write_scan(double* const* cols, size_t i, uint64_t k) {
    const double t = static_cast<double>(k) * dt_;
    double sh, el, ring_time;
    pose(t, sh, el, ring_time);
    double yaw = yaw_, payload = payload_, payload_offset = payload_offset_;
    if (poses_) {
      const Pose& ps = pose_list_[static_cast<size_t>(std::fmod(std::floor(t / pose_time_), pose_list_.size()))];
      sh = ps.shoulder, el = ps.elbow, yaw = ps.yaw, payload = ps.payload, payload_offset = ps.payload_offset;
    }
    board_.at_time(t);
    const double phi1 = sh, phi2 = sh + el, phi3 = phi2 + robot_.ee_angle;
    // Weights (N, along -Y of P) and where they act.
    const double rho = robot_.density;
    const double w2 = rho * sec_[0].area * g_, w3 = rho * sec_[1].area * g_;  // N/m
    const double L3 = robot_.link3.length, L4 = robot_.ee_length;
    const double wee = ee_mass_ * g_, wpl = payload * g_;
    // Loads beyond joint 3 on link 3's tip: EE weight at L4/2, payload at L4
    // along e(phi3). Moment about joint 3 (z): r x F with F = (0, -W).
    const double m3 = -(wee * L4 / 2 + wpl * L4) * std::cos(phi3);
    const double f3 = wee + wpl;  // downward
    // The payload's offset e along +Z adds the couple (e W, 0, 0) in P
    // (e z x -W y = e W x) to every section of both links.
    const double couple = payload_offset * wpl;
    const Load l3 = local_load(phi2, w3, f3, m3, couple);
    // Link 2's tip carries link 3, the EE and the payload.
    const double c2 = std::cos(phi2);
    const double m2 = m3 - f3 * L3 * c2 - w3 * L3 * L3 / 2 * c2;
    const Load l2 = local_load(phi1, w2, f3 + w3 * L3, m2, couple);

    // outputs_ is robot_scan(): t, yaw, shoulder, elbow, act_ab, act_de,
    // then each link's strains, then the truth channels.
    namespace ch = sf::channels;
    cols[ch::kScanTime][i] = t;
    const double joints[ch::kJoints] = {yaw, sh, el};  // kJointNames' order
    for (int c = 0; c < ch::kJoints; ++c) cols[ch::kScanFirstJoint + c][i] = joints[c];
    for (int c = 0; c < ch::kActuators; ++c) cols[ch::kScanFirstActuator + c][i] = 0.0;
    const Tip t2 = write_link(cols, i, 0, robot_.link2, sec_[0], l2, ring_time);
    const Tip t3 = write_link(cols, i, 1, robot_.link3, sec_[1], l3, ring_time);
    write_eecp_truth(cols, i, yaw, phi1, phi2, phi3, t2, t3);
  }

  // The EECP, deflected, by this simulator's own rotation algebra (exact
  // rotations, the joint assumptions of docs/model.md section 5): link 3 is
  // turned by link 2's tip rotation except, at a pinned joint 2, its
  // in-plane part; the rigid wrist turns with link 3's tip.
  void write_eecp_truth(double* const* cols, size_t i, double yaw, double phi1, double phi2, double phi3, const Tip& t2,
                        const Tip& t3) {
    const double L2 = robot_.link2.length, L3 = robot_.link3.length, L4 = robot_.ee_length;
    const Vec3 base{robot_.base[0], robot_.base[1], robot_.base[2]};
    auto add = [](const Vec3& a, const Vec3& b) { return Vec3{a.x + b.x, a.y + b.y, a.z + b.z}; };
    const Mat3 r2 = rot_z(phi1);
    const Vec3 p2 = add(base, apply(r2, {L2 + t2.u, t2.v, t2.w}));
    const Mat3 r3 = mul(mul(r2, rot_vec({t2.tx, t2.ty, robot_.joint2_rigid ? t2.tz : 0.0})), rot_z(phi2 - phi1));
    const Vec3 p3 = add(p2, apply(r3, {L3 + t3.u, t3.v, t3.w}));
    const Mat3 r4 = mul(mul(r3, rot_vec({t3.tx, t3.ty, t3.tz})), rot_z(phi3 - phi2));
    const Vec3 p4 = add(p3, apply(r4, {L4, 0, 0}));
    Vec3 n = base;  // nominal
    n = add(n, apply(rot_z(phi1), {L2, 0, 0}));
    n = add(n, apply(rot_z(phi2), {L3, 0, 0}));
    n = add(n, apply(rot_z(phi3), {L4, 0, 0}));
    // In G: Ry(yaw), right-handed about +Y.
    const double c = std::cos(yaw), s = std::sin(yaw);
    auto in_g = [&](const Vec3& v) { return Vec3{c * v.x + s * v.z, v.y, -s * v.x + c * v.z}; };
    const Vec3 pg = in_g(p4), dg = in_g({p4.x - n.x, p4.y - n.y, p4.z - n.z});
    namespace ch = sf::channels;
    const double out[6] = {pg.x, pg.y, pg.z, dg.x, dg.y, dg.z};  // kTrueX .. kTrueDz
    for (int k = 0; k < 6; ++k) cols[truth_col_ + ch::kTrueX + k][i] = out[k];
    cols[truth_col_ + ch::kTrueL2Tx][i] = t2.tx;
    cols[truth_col_ + ch::kTrueL3Tx][i] = t3.tx;
  }

  // Modal tip amplitudes of a link ringing after a move: mode 1 starts at
  // `ring`, mode 2 at ring * ring_ratio, each decaying at its own natural
  // frequency, omega_r = (beta_r L)^2 sqrt(EI / (rho A)) / L^2.
  void modal_amplitudes(const sf_link_geometry& g, const Section& sec, double ring_time, double q[2]) const {
    q[0] = q[1] = 0;
    if (ring_time < 0 || ring_ == 0) return;
    const double EI = robot_.youngs_modulus * sec.inertia_z, mass = robot_.density * sec.area, L = g.length;
    for (int r = 0; r < 2; ++r) {
      const double w = kBetaL[r] * kBetaL[r] * std::sqrt(EI / mass) / (L * L);
      const double wd = w * std::sqrt(1 - damping_ * damping_);
      q[r] = ring_ * (r ? ring_ratio_ : 1.0) * std::exp(-damping_ * w * ring_time) * std::cos(wd * ring_time);
    }
  }

  Tip write_link(double* const* cols, size_t i, int link, const sf_link_geometry& g, const Section& sec, const Load& ld,
                 double ring_time) {
    const double E = robot_.youngs_modulus, G = robot_.shear_modulus, L = g.length;
    const double EI = E * sec.inertia_z, EIy = E * sec.inertia_y, EA = E * sec.area;
    double q[2];
    modal_amplitudes(g, sec, ring_time, q);
    // In-plane curvature v'' and out-of-plane w'' = -my / EIy (constant).
    const bool ringing = q[0] != 0 || q[1] != 0;
    auto curvature = [&](double x) {
      const double r = L - x;
      const double quasi_static = (ld.qy * r * r / 2 + ld.py * r + ld.mz) / EI;
      return ringing ? quasi_static + q[0] * mode(0, L, x, 2) + q[1] * mode(1, L, x, 2) : quasi_static;
    };
    const double wpp = -ld.my / EIy;
    auto axial = [&](double x) { return (ld.qx * (L - x) + ld.px) / EA; };
    // Surface shear strain of the twist on the +y face (the -y face: minus).
    const double gamma = sec.torsion_j > 0 ? ld.tx * sec.shear_per_torque / G : 0.0;
    const int n = static_cast<int>(g.n_sets);
    namespace ch = sf::channels;
    const size_t first = static_cast<size_t>(ch::scan_first_strain(robot_, link));
    for (int j = 0; j < n; ++j) {
      const double x = board_.station(static_cast<size_t>(link), static_cast<size_t>(j));
      const auto on_face = sf::sim::gage_set_strains(axial(x), curvature(x) * g.h / 2, wpp * g.b / 2);
      for (int f = 0; f < ch::kGagesPerSet; ++f) {
        const size_t o = first + static_cast<size_t>(ch::gage_index(j, f));
        cols[o][i] = board_.reading(on_face[f] + gauss(), o);
      }
    }
    // Rosettes on the +-y faces (sim_beam.hpp).
    const double xr = board_.station(static_cast<size_t>(link), static_cast<size_t>(n));
    const double ea = axial(xr), bend = curvature(xr) * g.h / 2;
    for (int face = 0; face < ch::kRosettes; ++face) {
      const auto element = sf::sim::rosette_strains(face == ch::kRosettePlusY, ea, bend, robot_.poisson, gamma);
      for (int e = 0; e < ch::kRosetteElements; ++e) {
        const size_t o = first + static_cast<size_t>(ch::rosette_index(n, face, e));
        cols[o][i] = board_.reading(element[e] + gauss(), o);
      }
    }
    // Truth: closed-form cantilever tip values, plus the ringing modes.
    Tip tip;
    tip.u = (ld.qx * L * L / 2 + ld.px * L) / EA;
    tip.v = ld.qy * L * L * L * L / (8 * EI) + ld.py * L * L * L / (3 * EI) + ld.mz * L * L / (2 * EI) + q[0] + q[1];
    tip.w = wpp * L * L / 2;
    tip.tx = sec.torsion_j > 0 ? ld.tx * L / (G * sec.torsion_j) : 0.0;
    tip.ty = -wpp * L;
    tip.tz = ld.qy * L * L * L / (6 * EI) + ld.py * L * L / (2 * EI) + ld.mz * L / EI +
             (ringing ? q[0] * mode(0, L, L, 1) + q[1] * mode(1, L, L, 1) : 0.0);
    const double truth[3] = {tip.u, tip.v, tip.w};
    const size_t link_truth = link == 0 ? ch::kTrueL2U : ch::kTrueL3U;
    for (int c = 0; c < 3; ++c) cols[truth_col_ + link_truth + static_cast<size_t>(c)][i] = truth[c];
    return tip;
  }

  double gauss() { return noise_ > 0 ? noise_ * normal_(rng_) : 0.0; }

  sf_paper_arm robot_;    // the sim builds the paper's arm (sim_arm: any arm)
  sf::sim::Board board_;  // the gages' hardware (sim_board.hpp)
  size_t truth_col_ = 0;  // first truth channel in outputs_
  Section sec_[2];
  bool max_rate_ = false, sine_ = false, sweep_ = false, moves_ = false, precompute_ = true;
  double rate_ = 0, shoulder_ = 0, elbow_ = 0, yaw_ = 0, amp_ = 0, freq_ = 0, sweep_to_ = 0, sweep_time_ = 10;
  double payload_ = 0, payload_offset_ = 0, ee_mass_ = 0, g_ = 9.81, noise_ = 0;
  double signal_rate_ = 1e4, dt_ = 1e-3;
  double move_period_ = 2, move_time_ = 0.3, ring_ = 0, ring_ratio_ = 0.3, damping_ = 0.02;
  std::vector<Pose> pose_list_;
  bool poses_ = false;
  double pose_time_ = 1;
  std::vector<double> table_;  // rate_hz max: table_n_ scans, column-major
  size_t table_n_ = 0;
  uint64_t seed_ = 1, produced_ = 0;
  sf::sim::Pacer pacer_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace

STRAINFLOW_PLUGIN(Sim, SF_KIND_DRIVER, "sim", "0.3", "driver",
                  "simulated board: quarter bridges on the robot under gravity and an off-axis payload, joint "
                  "motion, ringing, noise, offsets, drift; truth channels; paced or max rate",
                  kParams)
