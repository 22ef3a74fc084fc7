// SPDX-License-Identifier: Apache-2.0
// The board both simulators read their gages through (sim, sim_arm): what
// the robot file's drawing does not know about the hardware, as
// `strainflow calibrate` learns it back. Each gage's strain e becomes
//   e' = (e * gage_factor_error + shunt) * gage_gain + zero + drift t
// (its zero: offset_spread's seeded draw plus gage_offset), and the board
// reports e' itself (output: strain), or the ratio of a quarter bridge,
// inverting NI's e = -4 vr (1 + RL/Rg) / (GF (1 + 2 vr)), plus
// bridge_offset (bridge), times excitation (volts). station_x moves a gage
// set or a link's rosettes off their drawn places.
#pragma once

#include <strainflow/arm.hpp>
#include <strainflow/channels.hpp>
#include <strainflow/params.hpp>
#include <strainflow/schema.hpp>

#include "sim_params.hpp"

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <utility>
#include <vector>

// The board's parameters, for a simulator's parameter table; OUTPUT: the
// default of `output` ("bridge" for sim, "strain" for sim_arm).
#define SF_SIM_BOARD_PARAMS(OUTPUT)                                                                                   \
  sf::param_enum("output", "bridge|volts|strain", OUTPUT,                                                             \
                 "bridge: quarter-bridge ratios (V/V) as a board reads them; volts: the same times excitation; "      \
                 "strain: the gage strains themselves (m/m)"),                                                        \
      sf::param_double("gage_factor", "", "2.0", 0.1, 10, "gage factor of the simulated quarter bridges"),            \
      sf::param_double("excitation", "V", "2.5", 0.001, 100, "bridge excitation (output: volts)"),                    \
      sf::param_double("gage_resistance", "ohm", "350", 1, 1e6, "nominal gage resistance"),                           \
      sf::param_double("lead_resistance", "ohm", "0", 0, 1e4, "lead-wire resistance in series with each gage"),       \
      sf::param_double("bridge_offset", "V/V", "0", -1, 1, "unstrained ratio every bridge reads"),                    \
      sf::param_double("offset_spread", "m/m", "0", 0, 1, "per-gage zero offsets, normal with this spread (seeded)"), \
      sf::param_double("drift", "m/m/s", "0", -1, 1, "slow thermal drift of every gage's zero"),                      \
      sf::param_map("gage_gain",                                                                                      \
                    "the board's hardware as it is, not as the robot file draws it: CHANNEL: gain, each channel's "   \
                    "sensitivity relative to nominal as a shunt calibration sees it (board, bridge, leads), e.g. "    \
                    "l2_s1_g1: 1.03"),                                                                                \
      sf::param_map("gage_factor_error",                                                                              \
                    "CHANNEL: the part of a gage's sensitivity no shunt sees (its gage factor's error, bonding), "    \
                    "times gage_gain's"),                                                                             \
      sf::param_double("shunt_strain", "m/m", "0", -0.01, 0.01,                                                       \
                       "a shunt resistor across every gage, as the strain it stands for: each channel reads it "      \
                       "times its gage_gain (not its gage_factor_error); 0: no shunt"),                               \
      sf::param_map("gage_offset", "CHANNEL: zero offset (m/m) of that gage, added to offset_spread's"),              \
      sf::param_map("station_x",                                                                                      \
                    "where gage sets and rosettes really sit: l2_s2: 0.405 (set 2 of flexible link l2), l3_r: 0.46 "  \
                    "(l3's rosettes), m from the clamped end")

namespace sf::sim {

class Board {
 public:
  // `outputs`: the driver's channels; the robot's strain channels among
  // them are what the maps may name.
  Board(const sf::Params& p, const sf_robot& r, const std::vector<std::string>& outputs) {
    strain_out_ = p.str("output") == "strain";
    volts_ = p.str("output") == "volts" ? p.num("excitation") : 1.0;
    gf_ = p.num("gage_factor");
    desens_ = 1 + p.num("lead_resistance") / p.num("gage_resistance");
    bridge_offset_ = p.num("bridge_offset");
    offset_spread_ = p.num("offset_spread");
    drift_ = p.num("drift");
    shunt_ = p.num("shunt_strain");
    gains_.assign(outputs.size(), 1.0);
    gf_error_.assign(outputs.size(), 1.0);
    extra_offset_.assign(outputs.size(), 0.0);
    const std::vector<std::string> strains = sf::channels::all_strains(r);
    auto channel = [&](const sf::MapEntry& e, const std::string& key) {
      bool strain = false;
      for (const auto& s : strains) strain = strain || s == e.name;
      for (size_t c = 0; strain && c < outputs.size(); ++c)
        if (outputs[c] == e.name) return c;
      throw sf::ParamError(key, "'" + e.name + "' is not a strain channel of the robot (" + strains.front() + " ... " +
                                    strains.back() + ")");
    };
    // gage_gain, gage_factor_error: factors between 0.5 and 2.
    for (auto [name, into] : {std::pair{"gage_gain", &gains_}, std::pair{"gage_factor_error", &gf_error_}})
      for (const auto& e : p.map(name)) {
        const std::string key = std::string(name) + "." + e.name;
        const double g = map_number(e, key);
        if (!(g > 0.5 && g < 2))
          throw sf::ParamError(
              key, std::string("a gage's ") + name + " is a factor between 0.5 and 2, not " + std::to_string(g));
        (*into)[channel(e, key)] = g;
      }
    for (const auto& e : p.map("gage_offset")) {
      const std::string key = "gage_offset." + e.name;
      extra_offset_[channel(e, key)] = map_number(e, key);
    }
    read_stations(p, r);
  }

  // At a run's start: every gage's zero (offset_spread's draw from `seed`,
  // then gage_offset's).
  void start(uint64_t seed) {
    offsets_.assign(gains_.size(), 0.0);
    if (offset_spread_ > 0) {
      std::mt19937_64 orng(seed ^ 0x5eedull);
      std::normal_distribution<double> normal(0.0, 1.0);
      for (auto& o : offsets_) o = offset_spread_ * normal(orng);
    }
    for (size_t c = 0; c < offsets_.size(); ++c) offsets_[c] += extra_offset_[c];
  }
  bool drifts() const { return drift_ != 0; }
  // The drift so far, at signal time t (before the scan's readings).
  void at_time(double t) { drift_now_ = drift_ * t; }

  // Where flexible link f's gage set k (k < n_sets) or its rosettes (k =
  // n_sets) sit, m from its clamped end.
  double station(size_t f, size_t k) const { return station_[f][k]; }

  // What the board reads on output channel `out` for a gage strain e.
  double reading(double e, size_t out) const {
    e = (e * gf_error_[out] + shunt_) * gains_[out] + offsets_[out] + drift_now_;
    if (strain_out_) return e;
    const double es = e / desens_;
    return volts_ * (bridge_offset_ - es * gf_ / (4 + 2 * es * gf_));
  }

 private:
  // station_x: <prefix>_s<k> (gage set k, from 1) or <prefix>_r (the
  // rosettes) of a flexible link, within the link.
  void read_stations(const sf::Params& p, const sf_robot& r) {
    const std::vector<const sf_flexible_link*> links = sf::flexible_links(r);
    for (const sf_flexible_link* f : links) {
      const sf_link_geometry& g = f->geometry;
      station_.emplace_back(g.gage_x, g.gage_x + g.n_sets);
      station_.back().push_back(g.rosette_x);
    }
    for (const auto& e : p.map("station_x")) {
      const std::string key = "station_x." + e.name;
      size_t l = 0;
      std::string rest;
      for (; l < links.size(); ++l) {
        const std::string pre = std::string(links[l]->prefix) + "_";
        if (e.name.rfind(pre, 0) == 0) {
          rest = e.name.substr(pre.size());
          break;
        }
      }
      const size_t n = l < links.size() ? station_[l].size() - 1 : 0;  // its gage sets; [n]: its rosettes
      size_t k = n + 1;                                                // none
      if (rest == "r") {
        k = n;
      } else if (rest.size() >= 2 && rest.size() < 5 && rest[0] == 's' &&
                 rest.find_first_not_of("0123456789", 1) == std::string::npos) {
        const size_t set = std::stoul(rest.substr(1));  // from 1
        if (set >= 1 && set <= n) k = set - 1;
      }
      if (l == links.size() || k > n) {
        const std::string p0 = links.empty() ? "l" : links.front()->prefix;
        throw sf::ParamError(key, "'" + e.name + "' is no gage set or rosette of the robot (" + p0 + "_s1 .. " + p0 +
                                      "_s" + std::to_string(links.empty() ? 0 : station_[0].size() - 1) + ", " + p0 +
                                      "_r; each flexible link's likewise)");
      }
      const double x = map_number(e, key), len = links[l]->geometry.length;
      if (!(x > 0 && x <= len))
        throw sf::ParamError(key, "must lie on the link, in (0, " + std::to_string(len) + "] m");
      station_[l][k] = x;
    }
  }

  bool strain_out_ = false;
  double volts_ = 1, gf_ = 2, desens_ = 1, bridge_offset_ = 0, offset_spread_ = 0, drift_ = 0, drift_now_ = 0;
  double shunt_ = 0;
  std::vector<double> gains_, gf_error_, extra_offset_, offsets_;  // per output channel
  std::vector<std::vector<double>> station_;                       // per flexible link: its sets' x, its rosettes'
};

}  // namespace sf::sim
