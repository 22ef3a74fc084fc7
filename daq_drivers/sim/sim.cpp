// sim: the default robot as a loaded structure. Each flexible link is a
// cantilever from its clamped end, loaded by its own weight and by
// everything beyond it (the next link, the end-effector link, a payload),
// in the pose the joint motion gives; the gages read the beam-theory strains
// at their positions (shared/MODEL.md section 2 layout), plus optional noise.
//
// This is deliberately independent of the estimator code: strains come from
// internal forces, not from the estimator's matrices, so a run of sim ->
// lagrange is a real check. Truth channels carry the simulator's own
// closed-form local tip deflections. (Bridge outputs, vibration modes and
// drift are the physical simulator of issue 4.) Truth also includes the
// EECP position and deflection in G (true_x.., true_dx..).
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>
#include <sys/prctl.h>

#include <cmath>
#include <ctime>
#include <random>
#include <vector>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_double("rate_hz", "Hz", "1000", 0.001, 10e6, "scans per second, real-time paced; 'max': as fast as possible",
                     SF_PARAM_ALLOW_MAX),
    sf::param_enum("motion", "hold|sine|moves", "hold",
                   "hold: fixed pose; sine: shoulder and elbow swing; moves: point-to-point moves, then the links ring"),
    sf::param_double("shoulder", "rad", "0", -3.2, 3.2, "shoulder angle phi1 (centre of the sine)"),
    sf::param_double("elbow", "rad", "0", -3.2, 3.2, "elbow angle phi2 - phi1 (centre of the sine)"),
    sf::param_double("yaw", "rad", "0", -7, 7, "base yaw"),
    sf::param_double("amplitude", "rad", "0.3", 0, 3.2, "sine amplitude of shoulder and elbow"),
    sf::param_double("frequency", "Hz", "0.2", 0, 1000, "sine frequency"),
    sf::param_double("payload", "kg", "0", 0, 1000, "mass at the EECP"),
    sf::param_double("ee_mass", "kg", "2", 0, 1000, "end-effector link mass, at its middle"),
    sf::param_double("gravity", "m/s^2", "9.81", 0, 100, "gravity, along -Y"),
    sf::param_double("noise", "m/m", "0", 0, 1, "standard deviation of gage noise"),
    sf::param_int("seed", "", "1", 0, 4294967295.0, "noise seed (runs are deterministic)"),
    sf::param_enum("output", "strain|bridge", "strain",
                   "strain: gage strains (m/m); bridge: quarter-bridge ratio changes (V/V) as a board reads them"),
    sf::param_double("gage_factor", "", "2.0", 0.1, 10, "gage factor of the simulated quarter bridges"),
    sf::param_double("bridge_offset", "V/V", "0", -1, 1, "unstrained ratio every bridge reads (output: bridge)"),
    sf::param_double("move_period", "s", "2", 0.01, 1e6, "moves: time from the start of one move to the next"),
    sf::param_double("move_time", "s", "0.3", 0.001, 1e6, "moves: duration of a move (cosine profile)"),
    sf::param_double("ring", "m", "0", 0, 1, "moves: tip amplitude of mode 1 when a move ends (0: no ringing)"),
    sf::param_double("ring_ratio", "", "0.3", -10, 10, "moves: mode 2's tip amplitude relative to mode 1's"),
    sf::param_double("damping", "", "0.02", 0, 1, "modal damping ratio of both modes"),
    sf::param_double("offset_spread", "m/m", "0", 0, 1, "per-gage zero offsets, normal with this spread (seeded)"),
    sf::param_double("drift", "m/m/s", "0", -1, 1, "slow thermal drift of every gage's zero"),
};

struct Section {
  double area, inertia;  // m^2, m^4 (bending in the arm plane)
};

Section section(const sf_link_geometry& g) {
  const double bi = g.wall > 0 ? g.b - 2 * g.wall : 0, hi = g.wall > 0 ? g.h - 2 * g.wall : 0;
  return {g.b * g.h - bi * hi, (g.b * g.h * g.h * g.h - bi * hi * hi * hi) / 12};
}

class Sim : public sf::Node {
 public:
  Sim(const sf::Params& p, const sf_robot& r) : robot_(r) {
    max_rate_ = p.is_max("rate_hz");
    rate_ = max_rate_ ? 0 : p.num("rate_hz");
    sine_ = p.str("motion") == "sine";
    moves_ = p.str("motion") == "moves";
    move_period_ = p.num("move_period");
    move_time_ = std::min(p.num("move_time"), move_period_);
    ring_ = p.num("ring");
    ring_ratio_ = p.num("ring_ratio");
    damping_ = p.num("damping");
    offset_spread_ = p.num("offset_spread");
    drift_ = p.num("drift");
    shoulder_ = p.num("shoulder");
    elbow_ = p.num("elbow");
    yaw_ = p.num("yaw");
    amp_ = p.num("amplitude");
    freq_ = p.num("frequency");
    payload_ = p.num("payload");
    ee_mass_ = p.num("ee_mass");
    g_ = p.num("gravity");
    noise_ = p.num("noise");
    seed_ = static_cast<uint64_t>(p.integer("seed"));
    bridge_ = p.str("output") == "bridge";
    gf_ = p.num("gage_factor");
    bridge_offset_ = p.num("bridge_offset");
    outputs_ = sf::channels::robot_scan(r);
    truth_col_ = outputs_.size();
    for (const char* t : {"true_l2_u", "true_l2_v", "true_l2_w", "true_l3_u", "true_l3_v", "true_l3_w", "true_x",
                          "true_y", "true_z", "true_dx", "true_dy", "true_dz"})
      outputs_.push_back(t);
    sec_[0] = section(r.link2);
    sec_[1] = section(r.link3);
  }

  void start() override {
    rng_.seed(seed_);
    // Per-gage zero offsets, drawn once per run from the seed.
    offsets_.assign(outputs_.size(), 0.0);
    if (offset_spread_ > 0) {
      std::mt19937_64 orng(seed_ ^ 0x5eedull);
      for (auto& o : offsets_) o = offset_spread_ * normal_(orng);
    }
    produced_ = 0;
    t0_ns_ = 0;
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const int64_t now = sf::mono_ns();
    if (t0_ns_ == 0) {
      prctl(PR_SET_TIMERSLACK, 1UL);  // sub-100 us sleeps at 10 kHz
      t0_ns_ = now;
    }
    uint64_t due = max;
    if (!max_rate_) {
      const uint64_t total = static_cast<uint64_t>(static_cast<double>(now - t0_ns_) * 1e-9 * rate_) + 1;
      due = total > produced_ ? total - produced_ : 0;
      if (due == 0) {
        const int64_t next = t0_ns_ + static_cast<int64_t>(static_cast<double>(produced_) / rate_ * 1e9);
        const int64_t until = std::min(next, now + timeout_ns);
        if (until > now) {
          sf::sleep_until_ns(until);
        }
        return SF_OK;
      }
      if (due > max) due = max;
    }
    // The acquisition timestamp is when the scan is taken from the board,
    // as a real driver stamps a sample when it reads it (the signal itself
    // is evaluated at the scan's nominal time, t = k / rate_hz).
    const int64_t taken = sf::mono_ns();
    for (uint64_t k = 0; k < due; ++k) write_scan(b, b.n++, taken);
    return SF_OK;
  }

 private:

  // Loads on a cantilever, local frame: uniform q (x: axial, y: transverse)
  // and, at the tip, force (px, py) and moment mz.
  struct Load {
    double qx, qy, px, py, mz;
  };

  void write_scan(sf_block& b, uint32_t i, int64_t t_ns) {
    const uint64_t k = produced_++;
    const double t = max_rate_ ? static_cast<double>(t_ns - t0_ns_) * 1e-9 : static_cast<double>(k) / rate_;
    double sh = shoulder_, el = elbow_;
    ring_time_ = -1;  // seconds since the last move ended; < 0: none yet
    if (sine_) {
      const double s = amp_ * std::sin(2 * M_PI * freq_ * t);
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
      if (in >= move_time_) ring_time_ = in - move_time_;
    }
    drift_now_ = drift_ * t;
    const double phi1 = sh, phi2 = sh + el, phi3 = phi2 + robot_.ee_angle;
    // Weights (N, along -Y of P) and where they act.
    const double rho = robot_.density;
    const double w2 = rho * sec_[0].area * g_, w3 = rho * sec_[1].area * g_;  // N/m
    const double L3 = robot_.link3.length, L4 = robot_.ee_length;
    const double wee = ee_mass_ * g_, wpl = payload_ * g_;
    // Loads beyond joint 3 on link 3's tip: EE weight at L4/2, payload at L4
    // along e(phi3). Moment about joint 3 (z): r x F with F = (0, -W).
    const double c3 = std::cos(phi3);
    const double m3 = -(wee * L4 / 2 + wpl * L4) * c3;
    const double f3 = wee + wpl;  // downward
    Load l3 = local_load(phi2, w3, f3, m3);
    // Link 2's tip carries link 3, the EE and the payload: force and moment
    // about joint 2.
    const double c2 = std::cos(phi2);
    const double m2 = m3 - f3 * L3 * c2 - w3 * L3 * L3 / 2 * c2;
    Load l2 = local_load(phi1, w2, f3 + w3 * L3, m2);

    // outputs_ is robot_scan(): t, yaw, shoulder, elbow, act_ab, act_de,
    // then each link's strains, then the truth channels.
    const double head[6] = {t, yaw_, sh, el, 0.0, 0.0};
    for (int c = 0; c < 6; ++c) sf::column(b, out_col(c))[i] = head[c];
    const Tip t2 = write_link(b, i, 0, robot_.link2, sec_[0], l2);
    const Tip t3 = write_link(b, i, 1, robot_.link3, sec_[1], l3);
    write_eecp_truth(b, i, phi1, phi2, phi3, t2, t3);
    b.seq[i] = k;
    b.t_ns[i] = t_ns;
  }

  // Weight per length w and tip weight f (both downward, -Y of P), tip
  // moment mz, for a link at absolute angle phi: components in its local
  // frame (x along the link, y 90 deg counter-clockwise).
  static Load local_load(double phi, double w, double f, double mz) {
    const double c = std::cos(phi), s = std::sin(phi);
    // Gravity (0, -1) in local coordinates: x = -s, y = -c.
    return {-w * s, -w * c, -f * s, -f * c, mz};
  }

  struct Tip {
    double u, v, slope;  // local axial and transverse tip deflection, tip slope
  };

  // The EECP, deflected, by this simulator's own geometry (exact rotations,
  // the joint assumptions of MODEL.md section 5; not the estimator's code):
  // a pinned joint 2 leaves link 3 at its encoder angle, a rigid one turns
  // it by link 2's tip slope; the rigid wrist turns with link 3's tip.
  void write_eecp_truth(sf_block& b, uint32_t i, double phi1, double phi2, double phi3, const Tip& t2, const Tip& t3) {
    const double L2 = robot_.link2.length, L3 = robot_.link3.length, L4 = robot_.ee_length;
    auto along = [](double phi, double a, double n, double& x, double& y) {  // a along e(phi), n along its normal
      x += a * std::cos(phi) - n * std::sin(phi);
      y += a * std::sin(phi) + n * std::cos(phi);
    };
    const double turn2 = robot_.joint2_rigid ? t2.slope : 0.0;
    double x = robot_.base[0], y = robot_.base[1];
    along(phi1, L2 + t2.u, t2.v, x, y);
    along(phi2 + turn2, L3 + t3.u, t3.v, x, y);
    along(phi3 + turn2 + t3.slope, L4, 0, x, y);
    double nx = robot_.base[0], ny = robot_.base[1];
    along(phi1, L2, 0, nx, ny);
    along(phi2, L3, 0, nx, ny);
    along(phi3, L4, 0, nx, ny);
    // In G: Ry(yaw) of an in-plane point (x, y, 0).
    const double c = std::cos(yaw_), s = std::sin(yaw_);
    const double out[6] = {c * x, y, -s * x, c * (x - nx), y - ny, -s * (x - nx)};
    for (int k = 0; k < 6; ++k) sf::column(b, out_col(truth_col_ + 6 + k))[i] = out[k];
  }

  // Clamped-free mode r of a link of length L, in the textbook form:
  // phi = cosh bx - cos bx - sigma (sinh bx - sin bx), normalised so that
  // phi(L) = 1 (its tip deflection); d = 0, 1, 2 for phi, phi', phi''.
  static double mode(int r, double L, double x, int d) {
    static constexpr double kBetaL[2] = {1.875104068711961, 4.694091132974175};
    const double bl = kBetaL[r], b = bl / L, z = b * x;
    const double sg = (std::cosh(bl) + std::cos(bl)) / (std::sinh(bl) + std::sin(bl));
    const double tip = std::cosh(bl) - std::cos(bl) - sg * (std::sinh(bl) - std::sin(bl));
    double v;
    if (d == 0) v = std::cosh(z) - std::cos(z) - sg * (std::sinh(z) - std::sin(z));
    else if (d == 1) v = b * (std::sinh(z) + std::sin(z) - sg * (std::cosh(z) - std::cos(z)));
    else v = b * b * (std::cosh(z) + std::cos(z) - sg * (std::sinh(z) + std::sin(z)));
    return v / tip;
  }

  // Modal tip amplitudes of a link ringing after a move: mode 1 starts at
  // `ring`, mode 2 at ring * ring_ratio, each decaying at its own natural
  // frequency, omega_r = (beta_r L)^2 sqrt(EI / (rho A)) / L^2.
  void modal_amplitudes(const sf_link_geometry& g, const Section& sec, double q[2]) const {
    q[0] = q[1] = 0;
    if (ring_time_ < 0 || ring_ == 0) return;
    static constexpr double kBetaL[2] = {1.875104068711961, 4.694091132974175};
    const double EI = robot_.youngs_modulus * sec.inertia, mass = robot_.density * sec.area, L = g.length;
    for (int r = 0; r < 2; ++r) {
      const double w = kBetaL[r] * kBetaL[r] * std::sqrt(EI / mass) / (L * L);
      const double wd = w * std::sqrt(1 - damping_ * damping_);
      q[r] = ring_ * (r ? ring_ratio_ : 1.0) * std::exp(-damping_ * w * ring_time_) * std::cos(wd * ring_time_);
    }
  }

  Tip write_link(sf_block& b, uint32_t i, int link, const sf_link_geometry& g, const Section& sec, const Load& ld) {
    const double E = robot_.youngs_modulus, L = g.length;
    const double EI = E * sec.inertia, EA = E * sec.area;
    double q[2];
    modal_amplitudes(g, sec, q);
    auto curvature = [&](double x) {
      const double r = L - x;
      return (ld.qy * r * r / 2 + ld.py * r + ld.mz) / EI + q[0] * mode(0, L, x, 2) + q[1] * mode(1, L, x, 2);
    };
    auto axial = [&](double x) { return (ld.qx * (L - x) + ld.px) / EA; };
    const int n = static_cast<int>(g.n_sets);
    const int first = 6 + (link == 0 ? 0 : sf::channels::strains_per_link(robot_.link2));
    double* base[4 * SF_MAX_GAGE_SETS + sf::channels::kRosetteStrains];
    for (int c = 0; c < sf::channels::strains_per_link(g); ++c) base[c] = sf::column(b, out_col(first + c));
    for (int j = 0; j < n; ++j) {
      const double x = g.gage_x[j];
      const double ea = axial(x), bend = curvature(x) * g.h / 2;
      const size_t o = static_cast<size_t>(first + 4 * j);
      base[4 * j + 0][i] = reading(ea - bend + gauss(), o);      // +y face
      base[4 * j + 1][i] = reading(ea + gauss(), o + 1);         // +z face: no out-of-plane bending here
      base[4 * j + 2][i] = reading(ea + bend + gauss(), o + 2);  // -y face
      base[4 * j + 3][i] = reading(ea + gauss(), o + 3);         // -z face
    }
    const double xr = g.rosette_x;
    const double ea = axial(xr), bend = curvature(xr) * g.h / 2;
    const double nu = robot_.poisson;
    for (int face = 0; face < 2; ++face) {
      const double ex = face == 0 ? ea - bend : ea + bend;
      const double ez = -nu * ex;
      // No twist: e45 is the mean of e0 and e90 (zero shear strain).
      const size_t o = static_cast<size_t>(first + 4 * n + 3 * face);
      base[4 * n + 3 * face + 0][i] = reading(ex + gauss(), o);
      base[4 * n + 3 * face + 1][i] = reading((ex + ez) / 2 + gauss(), o + 1);
      base[4 * n + 3 * face + 2][i] = reading(ez + gauss(), o + 2);
    }
    // Truth: closed-form cantilever tip deflections, plus the ringing modes.
    const double v = ld.qy * L * L * L * L / (8 * EI) + ld.py * L * L * L / (3 * EI) + ld.mz * L * L / (2 * EI) +
                     q[0] + q[1];
    const double u = (ld.qx * L * L / 2 + ld.px * L) / EA;
    sf::column(b, out_col(truth_col_ + 3 * link + 0))[i] = u;
    sf::column(b, out_col(truth_col_ + 3 * link + 1))[i] = v;
    sf::column(b, out_col(truth_col_ + 3 * link + 2))[i] = 0;
    const double slope = ld.qy * L * L * L / (6 * EI) + ld.py * L * L / (2 * EI) + ld.mz * L / EI +
                         q[0] * mode(0, L, L, 1) + q[1] * mode(1, L, L, 1);
    return {u, v, slope};
  }

  double gauss() { return noise_ > 0 ? noise_ * normal_(rng_) : 0.0; }

  // What the board reads for a gage strain e: the strain itself, or the
  // ratio of a quarter bridge, inverting NI's e = -4 vr / (GF (1 + 2 vr)).
  double reading(double e) const {
    if (!bridge_) return e;
    return bridge_offset_ - e * gf_ / (4 + 2 * e * gf_);
  }
  // The same with the gage's zero offset and the drift so far added to the
  // strain it sees (what nulling and a calibration file remove).
  double reading(double e, size_t out) const { return reading(e + offsets_[out] + drift_now_); }

  sf_robot robot_;
  size_t truth_col_ = 0;  // first truth channel in outputs_
  Section sec_[2];
  bool max_rate_ = false, sine_ = false;
  double rate_ = 0, shoulder_ = 0, elbow_ = 0, yaw_ = 0, amp_ = 0, freq_ = 0, payload_ = 0, ee_mass_ = 0, g_ = 9.81;
  double noise_ = 0;
  bool bridge_ = false;
  double gf_ = 2, bridge_offset_ = 0;
  bool moves_ = false;
  double move_period_ = 2, move_time_ = 0.3, ring_ = 0, ring_ratio_ = 0.3, damping_ = 0.02;
  double offset_spread_ = 0, drift_ = 0, drift_now_ = 0, ring_time_ = -1;
  std::vector<double> offsets_;  // per output channel
  uint64_t seed_ = 1, produced_ = 0;
  int64_t t0_ns_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace

STRAINFLOW_PLUGIN(Sim, SF_KIND_DRIVER, "sim", "0.2", "driver",
                  "simulated board: beam-theory strains of the robot under gravity and payload, paced or max rate",
                  kParams)
