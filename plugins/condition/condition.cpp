// SPDX-License-Identifier: Apache-2.0
// condition: the filter stage. Per strain channel: the board's value (a
// strain, or a bridge ratio in V/V) nulled by its mean over the first
// zero_scans scans or by a calibration file's offset, converted to strain
// for quarter, half or full bridges (conditioning.hpp), times the
// shunt-calibration gain, then low-passed (Butterworth) and notched
// (50/60 Hz), and decimated. Scans get quality flags: NaN, saturated
// (|input| at the board's limit), out of range (|strain| beyond range: an
// open or shorted gage). Conditioned strains keep their names but get
// columns of their own, so a recorder upstream still sees the raw values.
//
// A channel map names the board's channels: each one's role (a channel of
// docs/model.md section 2), unit and scale, so a logger's microstrain
// columns or a board's AI0..AI35 feed the estimator as they are.
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/simd.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "conditioning.hpp"
#include "core/src/files.hpp"
#include "model/src/calibration.hpp"

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_enum("source", "bridge|volts|strain", "bridge",
                   "what the board gives: bridge ratios (V/V), bridge outputs in volts (divided by excitation), or "
                   "strains (m/m: a Scan CSV)"),
    sf::param_double("excitation", "V", "2.5", 0.001, 100, "bridge excitation, for source: volts and units V, mV"),
    sf::param_enum("bridge", "quarter|half|full", "quarter", "bridge type, for source: bridge (NI-DAQmx formulas)"),
    sf::param_double("gage_factor", "", "2.0", 0.1, 10, "gage factor"),
    sf::param_double("gage_resistance", "ohm", "350", 1, 1e6, "nominal gage resistance"),
    sf::param_double("lead_resistance", "ohm", "0", 0, 1e4,
                     "lead-wire resistance (desensitizes quarter and half bridges)"),
    sf::param_double("scale", "", "1", -1e9, 1e9,
                     "multiplies every input first (1e-6 for a logger writing microstrain)"),
    sf::param_double("gain", "", "1", -1e3, 1e3,
                     "shunt-calibration gain on every channel (a calibration file may set it per channel)"),
    sf::param_int("zero_scans", "scans", "0", 0, 10000000,
                  "null each channel's offset with its mean over the first N scans (0: off)"),
    sf_param_desc{
        "calibration", SF_PARAM_STRING, "", "", 0, 0, nullptr,
        "CSV 'channel,offset,gain' (offset in the board's units after scale and unit: V/V or m/m): per-channel "
        "offsets and shunt gains; or a .yaml from strainflow calibrate (a graph's top-level calibration: "
        "sets it): strain = gain * (strain - offset) after everything else, and encoder offsets",
        SF_PARAM_INPUT_FILE},
    sf::param_double("sample_rate_hz", "Hz", "0", 0, 1e7, "the board's scan rate; needed by the filters"),
    sf::param_double("lowpass_hz", "Hz", "0", 0, 1e7, "Butterworth low-pass cutoff (-3 dB); 0: off"),
    sf::param_int("lowpass_order", "", "4", 2, 12, "Butterworth order (even)"),
    sf::param_double("notch_hz", "Hz", "0", 0, 1e7, "notch frequency (50 or 60 for mains); 0: off"),
    sf::param_double("notch_q", "", "30", 0.5, 1000, "notch quality factor (bandwidth = f / Q)"),
    sf::param_double(
        "saturation", "", "0", 0, 1e9,
        "|board value| (its own units, before scale or map) at or above this flags the scan saturated (0: off)"),
    sf::param_double("range", "m/m", "0.05", 0, 1e9, "a |strain| above this flags the scan out of range"),
    sf::param_int("decimate", "", "1", 1, 100000,
                  "keep one scan in N after the filters (needs lowpass_hz below the new Nyquist frequency)"),
    sf::param_map("channel_map",
                  "the board's channels: NAME: {role: l2_s1_g1, unit: ue, scale: 1, offset: 0} (unit: m/m, ue, V/V, "
                  "mV/V, V, mV; rad, deg; s, ms, us; m, mm)"),
};

// Units a channel map may name, and what they multiply by to reach SI.
struct Unit {
  const char* name;
  const char* kind;  // strain | bridge | volts | angle | time | length
  double factor;
};
constexpr Unit kUnits[] = {
    {"m/m", "strain", 1},     {"strain", "strain", 1},      {"ue", "strain", 1e-6},   {"microstrain", "strain", 1e-6},
    {"um/m", "strain", 1e-6}, {"V/V", "bridge", 1},         {"mV/V", "bridge", 1e-3}, {"rad", "angle", 1},
    {"mrad", "angle", 1e-3},  {"deg", "angle", M_PI / 180}, {"s", "time", 1},         {"ms", "time", 1e-3},
    {"us", "time", 1e-6},     {"ns", "time", 1e-9},         {"m", "length", 1},       {"mm", "length", 1e-3},
    {"V", "volts", 1},        {"mV", "volts", 1e-3},
};

// What a map entry turns its board channel into.
struct Mapped {
  std::string board, role;
  double factor = 1, offset = 0;  // si = raw * factor + offset
  int bridge = -1;                // strain roles: 1 a bridge ratio, 0 a strain, -1 as `source` says
};

// The robot's channels by kind.
struct RobotChannels {
  std::vector<std::string> strains, joints, actuators;
};

bool has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// The role's kind: strain for the robot's strain channels, else by name:
// its joints' channels are angles (or, prismatic, lengths: the map's
// units say which it takes), its actuators' strokes lengths.
std::string role_kind(const std::string& role, const RobotChannels& rc) {
  if (has(rc.strains, role)) return "strain";
  if (role == "t") return "time";
  if (has(rc.actuators, role)) return "length";
  if (has(rc.joints, role)) return "angle";
  return "";
}

std::vector<Mapped> parse_channel_map(const std::vector<sf::MapEntry>& entries, const RobotChannels& rc,
                                      double excitation) {
  std::vector<Mapped> out;
  for (const auto& e : entries) {
    const std::string at = "channel_map." + e.name;
    Mapped m;
    m.board = e.name;
    m.role = e.name;
    for (const auto& field : e.fields) {
      const std::string& key = field.first;  // (not a structured binding: lambdas below capture them)
      const std::string& value = field.second;
      const std::string kp = key.empty() ? at : at + "." + key;
      auto number = [&] {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (value.empty() || *end || !std::isfinite(v))
          throw sf::ParamError(kp, "expected a number, found '" + value + "'");
        return v;
      };
      if (key.empty() || key == "role") {
        m.role = value;
      } else if (key == "unit") {
      } else if (key == "scale") {
        m.factor *= number();
      } else if (key == "offset") {
        m.offset = number();
      } else {
        throw sf::ParamError(kp, "unknown field '" + key + "' (role, unit, scale, offset)");
      }
    }
    const std::string kind = role_kind(m.role, rc);
    if (kind.empty())
      throw sf::ParamError(at + (e.find("role") ? ".role" : ""),
                           "'" + m.role +
                               "' is not a channel of the robot (a strain such as l2_s1_g1, t, yaw, shoulder, "
                               "elbow, act_ab or act_de)");
    if (const std::string* u = e.find("unit")) {
      const Unit* unit = nullptr;
      for (const auto& c : kUnits)
        if (*u == c.name) unit = &c;
      if (!unit) {
        std::string known;
        for (const auto& c : kUnits) known += std::string(known.empty() ? "" : ", ") + c.name;
        throw sf::ParamError(at + ".unit", "unknown unit '" + *u + "' (known: " + known + ")");
      }
      const std::string uk = unit->kind;
      const bool bridge_unit = uk == "bridge" || uk == "volts";
      if (uk != kind && !(kind == "strain" && bridge_unit))
        throw sf::ParamError(at + ".unit", "'" + *u + "' is a" + (uk == "angle" ? "n " : " ") + uk + " unit, but '" +
                                               m.role + "' is a" + (kind == "angle" ? "n " : " ") + kind);
      m.factor *= unit->factor / (uk == "volts" ? excitation : 1.0);
      if (kind == "strain") m.bridge = bridge_unit ? 1 : 0;
    }
    for (const auto& o : out) {
      if (o.role == m.role)
        throw sf::ParamError(at, "'" + m.board + "' and '" + o.board + "' both have role '" + m.role + "'");
    }
    out.push_back(m);
  }
  return out;
}

class Condition : public sf::Node {
 public:
  Condition(const sf::Params& p, const sf_robot& robot) {
    bridge_input_ = p.str("source") != "strain";
    bridge_ = sf::cond::parse_bridge(p.str("bridge"));
    gf_ = p.num("gage_factor");
    rl_rg_ = p.num("lead_resistance") / p.num("gage_resistance");
    scale_ = p.num("scale") / (p.str("source") == "volts" ? p.num("excitation") : 1.0);
    zero_scans_ = static_cast<uint64_t>(p.integer("zero_scans"));
    saturation_ = p.num("saturation");
    range_ = p.num("range");
    // Strain channels first (outputs 0..n-1: the filters run over them),
    // then the mapped time, joint and actuator channels. A strain the map
    // does not name is read under its own name.
    outputs_ = sf::channels::all_strains(robot);
    joints_ = sf::joint_channels(robot);
    const size_t n = outputs_.size();
    const std::vector<Mapped> map =
        parse_channel_map(p.map("channel_map"), {outputs_, joints_, sf::actuator_channels(robot)}, p.num("excitation"));
    inputs_ = outputs_;
    factor_.assign(n, 1.0);
    add_.assign(n, 0.0);
    bridge_in_.assign(n, bridge_input_ ? 1 : 0);
    for (const auto& m : map) {
      const auto it = std::find(outputs_.begin(), outputs_.end(), m.role);
      if (it != outputs_.end()) {
        const size_t k = static_cast<size_t>(it - outputs_.begin());
        inputs_[k] = m.board;
        factor_[k] = m.factor;
        add_[k] = m.offset;
        if (m.bridge >= 0) bridge_in_[k] = static_cast<char>(m.bridge);
      } else {
        others_.push_back(m);
      }
    }
    offset_.assign(n, 0.0);
    gain_.assign(n, p.num("gain"));
    post_.assign(n, 0.0);
    have_file_offset_.assign(n, false);
    const std::string cal = p.str("calibration");
    if (cal.size() > 5 && (cal.compare(cal.size() - 5, 5, ".yaml") == 0 || cal.compare(cal.size() - 4, 4, ".yml") == 0))
      read_fitted_calibration(cal);
    else if (!cal.empty())
      read_calibration(cal);
    for (const auto& e : encoder_offsets_) {
      const std::string& joint = e.first;
      const double offset = e.second;
      auto it = std::find_if(others_.begin(), others_.end(), [&](const Mapped& m) { return m.role == joint; });
      if (it == others_.end()) {
        Mapped m;
        m.board = m.role = joint;
        others_.push_back(m);
        it = others_.end() - 1;
      }
      it->offset += offset;
    }
    for (const auto& m : others_) {
      inputs_.push_back(m.board);
      outputs_.push_back(m.role);
    }
    const double fs = p.num("sample_rate_hz"), lp = p.num("lowpass_hz"), notch = p.num("notch_hz");
    if ((lp > 0 || notch > 0) && fs <= 0)
      throw sf::ParamError("sample_rate_hz", "the filters need the board's scan rate (lowpass_hz or notch_hz is set)");
    const long long dec = p.integer("decimate");
    if (dec > 1) {
      if (fs <= 0)
        throw sf::ParamError("decimate", "needs sample_rate_hz (the board's scan rate) for its anti-alias check");
      const double nyquist = fs / static_cast<double>(dec) / 2;
      if (!(lp > 0 && lp < nyquist)) {
        char why[256];
        std::snprintf(why, sizeof why,
                      "keeping 1 in %lld of %g Hz leaves %g Hz; set lowpass_hz below its Nyquist frequency, "
                      "%g Hz, so nothing aliases",
                      dec, fs, fs / static_cast<double>(dec), nyquist);
        throw sf::ParamError("decimate", why);
      }
      decimation_ = static_cast<uint32_t>(dec);
    }
    std::vector<sf::cond::Biquad> chain;
    if (lp > 0) chain = sf::cond::butterworth_lowpass(static_cast<int>(p.integer("lowpass_order")), lp, fs);
    if (notch > 0) {
      if (notch >= fs / 2) throw sf::ParamError("notch_hz", "must be below half the sample rate");
      chain.push_back(sf::cond::rbj_notch(notch, fs, p.num("notch_q")));
    }
    sections_ = chain;
    state_.assign(sections_.size() * 2 * n, 0.0);
    sum_.assign(n, 0.0);
  }

  void start() override {
    seen_ = 0;
    std::fill(sum_.begin(), sum_.end(), 0.0);
    for (size_t k = 0; k < offset_.size(); ++k)
      if (!have_file_offset_[k]) offset_[k] = 0;
    std::fill(state_.begin(), state_.end(), 0.0);
  }

  // The loops below run in AVX2 where the CPU has it (strainflow/simd.hpp).
  int process(sf_block& b) override {
    return sf::simd::run(simd_, [&]() SF_KERNEL { return convert(b); });
  }

 private:
  SF_KERNEL int convert(sf_block& b) {
    uint32_t* flags = sf::flag_column(b, binding_.flag_col);
    const uint64_t need = zero_scans_ > seen_ ? zero_scans_ - seen_ : 0;
    const uint32_t learn = static_cast<uint32_t>(std::min<uint64_t>(need, b.n));
    const size_t nch = offset_.size();  // strain channels
    for (size_t k = 0; k < nch; ++k) {
      const double* raw = sf::column(b, in_col(k));
      double* x = sf::column(b, out_col(k));
      const double scale = scale_ * factor_[k], add = add_[k];
      // Offset nulling in the board's units, before any nonlinear conversion.
      if (learn && !have_file_offset_[k]) {
        for (uint32_t i = 0; i < learn; ++i) sum_[k] += raw[i] * scale + add;
        if (seen_ + learn == zero_scans_) offset_[k] = sum_[k] / static_cast<double>(zero_scans_);
      }
      const double off = offset_[k], g = gain_[k], post = post_[k];
      // The conversion, one loop per bridge (the same arithmetic as
      // bridge_strain, without a branch per sample, so that it vectorizes),
      // counting samples that are not a number within range (NaN fails the
      // comparison); the flags loop runs only for a channel that has one, or
      // when a saturation level is set.
      const uint32_t n = b.n;
      const double gf = gf_, rl = rl_rg_, range = range_;
      uint32_t suspect = 0;
      if (bridge_in_[k] == 0) {
        for (uint32_t i = 0; i < n; ++i) {
          const double e = g * ((raw[i] * scale + add) - off) - post;
          x[i] = e;
          suspect += !(std::abs(e) <= range);
        }
      } else if (bridge_ == sf::cond::Bridge::kQuarter) {
        for (uint32_t i = 0; i < n; ++i) {
          const double v = (raw[i] * scale + add) - off;
          const double e = g * (-4 * v / (gf * (1 + 2 * v)) * (1 + rl)) - post;
          x[i] = e;
          suspect += !(std::abs(e) <= range);
        }
      } else {
        for (uint32_t i = 0; i < n; ++i) {
          const double e = g * sf::cond::bridge_strain(bridge_, (raw[i] * scale + add) - off, gf, rl) - post;
          x[i] = e;
          suspect += !(std::abs(e) <= range);
        }
      }
      if (suspect || saturation_ > 0) {
        const double sat = saturation_ > 0 ? saturation_ : std::numeric_limits<double>::quiet_NaN();
        for (uint32_t i = 0; i < n; ++i) {
          const double in = raw[i] * scale + add;
          flags[i] |= (in != in ? SF_FLAG_NAN : 0u) | (std::abs(raw[i]) >= sat ? SF_FLAG_SATURATED : 0u) |
                      (std::abs(x[i]) > range ? SF_FLAG_RANGE : 0u);
        }
      }
    }
    // Mapped time, joint and actuator channels: units to SI.
    for (size_t j = 0; j < others_.size(); ++j) {
      const double* raw = sf::column(b, in_col(nch + j));
      double* x = sf::column(b, out_col(nch + j));
      const double fct = others_[j].factor, add = others_[j].offset;
      for (uint32_t i = 0; i < b.n; ++i) x[i] = raw[i] * fct + add;
    }
    // Filters: every section over every strain channel, four at a time.
    for (size_t s = 0; s < sections_.size(); ++s) {
      double* st = state_.data() + s * 2 * nch;
      size_t k = 0;
      for (; k + 4 <= nch; k += 4) {
        double* cols[4] = {sf::column(b, out_col(k)), sf::column(b, out_col(k + 1)), sf::column(b, out_col(k + 2)),
                           sf::column(b, out_col(k + 3))};
        sf::cond::biquad_lanes<4>(sections_[s], cols, st + 2 * k, b.n);
      }
      for (; k < nch; ++k) {
        double* cols[1] = {sf::column(b, out_col(k))};
        sf::cond::biquad_lanes<1>(sections_[s], cols, st + 2 * k, b.n);
      }
    }
    seen_ += learn;
    return SF_OK;
  }

  // A calibration from `strainflow calibrate` (the graph's loader has
  // checked it against the robot file; a node's own is checked here for
  // its names and numbers): each strain channel's e = gain (e - offset),
  // after the bridge, shunt gain and any CSV calibration; encoder offsets
  // added to the joints.
  void read_fitted_calibration(const std::string& path) {
    const sf::CalibrationFile c = sf::parse_calibration(sf::read_config_file(path, "calibration"), path);
    const std::vector<std::string> strains(outputs_.begin(), outputs_.begin() + static_cast<long>(offset_.size()));
    sf::check_calibration_names(c, strains, joints_);
    for (const auto& e : c.channels) {
      const size_t k = static_cast<size_t>(std::find(strains.begin(), strains.end(), e.name) - strains.begin());
      const double gc = e.gain.value_or(1.0), oc = e.offset.value_or(0.0);
      gain_[k] *= gc;
      post_[k] += gc * oc;
    }
    for (const auto& j : c.joints)
      if (j.offset) encoder_offsets_.emplace_back(j.name, *j.offset);
  }

  void read_calibration(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw sf::ParamError("calibration", "cannot open '" + path + "'");
    std::string line;
    int no = 0;
    while (std::getline(f, line)) {
      ++no;
      if (line.empty() || line[0] == '#' || line.rfind("channel", 0) == 0) continue;
      std::stringstream ss(line);
      std::string ch, off, gain;
      std::getline(ss, ch, ',');
      std::getline(ss, off, ',');
      std::getline(ss, gain, ',');
      // A strain channel by its role, or by the board's name for it.
      size_t k = 0;
      while (k < offset_.size() && outputs_[k] != ch && inputs_[k] != ch) ++k;
      if (k == offset_.size())
        throw std::invalid_argument(path + ":" + std::to_string(no) + ": no strain channel named '" + ch + "'");
      // Finite numbers only: a NaN or infinite offset or gain would turn
      // every scan of the channel into garbage without a word.
      auto number = [&](const std::string& text, const char* what) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || *end || !std::isfinite(v))
          throw std::invalid_argument(path + ":" + std::to_string(no) + ": " + what + " '" + text +
                                      "' is not a finite number");
        return v;
      };
      offset_[k] = number(off, "offset");
      have_file_offset_[k] = true;
      if (!gain.empty()) gain_[k] = number(gain, "gain");
    }
  }

  sf::simd::Level simd_ = sf::simd::detect();
  bool bridge_input_ = false;
  sf::cond::Bridge bridge_ = sf::cond::Bridge::kQuarter;
  double gf_ = 2, rl_rg_ = 0, scale_ = 1, saturation_ = 0, range_ = 0.05;
  uint64_t zero_scans_ = 0, seen_ = 0;
  std::vector<double> offset_, gain_, sum_;  // per strain channel
  std::vector<double> post_;                 // per strain channel: a fitted calibration's gain * offset
  std::vector<std::pair<std::string, double>> encoder_offsets_;  // a fitted calibration's, rad
  std::vector<std::string> joints_;                              // the robot's joint channels
  std::vector<double> factor_, add_;                             // the channel map's unit and scale, offset
  std::vector<char> bridge_in_;                                  // per strain channel: a bridge ratio
  std::vector<Mapped> others_;                                   // mapped non-strain channels
  std::vector<bool> have_file_offset_;
  std::vector<sf::cond::Biquad> sections_;  // the same filter for every channel
  std::vector<double> state_;               // per section, per channel: z1, z2
};

}  // namespace

STRAINFLOW_PLUGIN(Condition, SF_KIND_STAGE, "condition", "1.0", "filter",
                  "bridge conversion, offset nulling, shunt gain, Butterworth low-pass, notch, quality flags", kParams)
