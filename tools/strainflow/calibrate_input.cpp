// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate's inputs: the references CSV and each pose's mean
// readings over its range of the recording.
#include <strainflow/open_scans.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "calibrate_fit.hpp"
#include "core/src/files.hpp"
#include "core/src/value.hpp"
#include "daq_drivers/sim/sim_motion.hpp"
#include "daq_drivers/sim/sim_statics.hpp"
#include "model/src/robot.hpp"

namespace sf::calib {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void refuse(const std::string& why) { throw ConfigError(why); }

struct RefRow {
  Pose pose;
  double from = kNaN, to = kNaN;  // t (s) or seq
  bool by_seq = false;
};

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\r')) cell.pop_back();
    while (!cell.empty() && cell.front() == ' ') cell.erase(cell.begin());
    out.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// The range a references column may hold, and how to say it.
struct Range {
  double lo, hi;
  const char* what;
};
Range reference_range(const std::string& column, const std::vector<std::string>& strains) {
  if (column == "pose") return {-INFINITY, INFINITY, ""};
  if (column == "t_start" || column == "t_end") return {-1e9, 1e9, "+-1e9 s"};
  if (column == "seq_start" || column == "seq_end") return {0, 9007199254740992.0, "0..2^53"};
  if (column == "sigma_m") return {1e-9, 1.0, "1 nm..1 m"};
  if (column == "sigma_strain") return {1e-12, 0.01, "1e-12..0.01 m/m"};
  if (column == "payload") return {0, 1e5, "0..1e5 kg"};
  if (std::find(strains.begin(), strains.end(), column) != strains.end())
    return {-0.1, 0.1, "+-0.1 m/m (10% strain; a gage fails long before)"};
  return {-100.0, 100.0, "+-100 m (no arm reaches further)"};
}

// The references' columns: what each is, from the header line.
struct RefColumns {
  std::vector<std::string> strains, pos = {"x", "y", "z"}, defl = {"dx", "dy", "dz"};
  std::vector<std::string> tips;  // each flexible link's <prefix>_u, _v, _w
  std::map<std::string, size_t> at;
  size_t count = 0;
  bool by_seq = false;
};

// The header line (comments and blank lines before it skipped); `no`
// counts the lines read.
RefColumns read_ref_header(std::istream& f, const std::string& path, const sf_robot& robot, int& no) {
  RefColumns rc;
  rc.strains = channels::all_strains(robot);
  for (int l = 0; l < channels::flexible_count(robot); ++l)
    for (const char* c : {"u", "v", "w"}) rc.tips.push_back(channels::link_prefix(robot, l) + c);
  std::vector<std::string> known = {"pose",    "t_start", "t_end",        "seq_start",
                                    "seq_end", "sigma_m", "sigma_strain", "payload"};
  for (const auto* v : {&rc.pos, &rc.defl, &rc.tips, &rc.strains})
    for (const auto& s : *v) known.push_back(s);
  std::string line;
  std::vector<std::string> cols;
  while (std::getline(f, line)) {
    ++no;
    if (line.empty() || line[0] == '#') continue;
    cols = split_csv(line);
    break;
  }
  if (cols.empty()) refuse(path + ": no header line (pose,t_start,t_end,x,y,z,sigma_m,...)");
  const std::string here = path + ":" + std::to_string(no);
  for (size_t c = 0; c < cols.size(); ++c) {
    if (std::find(known.begin(), known.end(), cols[c]) == known.end())
      refuse(here + ": column " + std::to_string(c + 1) + ": unknown column '" + cols[c] + "'" +
             did_you_mean(cols[c], known));
    if (rc.at.count(cols[c])) refuse(here + ": column '" + cols[c] + "' appears twice");
    rc.at[cols[c]] = c;
  }
  rc.count = cols.size();
  const bool by_t = rc.at.count("t_start") && rc.at.count("t_end");
  rc.by_seq = rc.at.count("seq_start") && rc.at.count("seq_end");
  if (!rc.at.count("pose") || by_t == rc.by_seq)
    refuse(here +
           ": the header needs 'pose' and either t_start,t_end (s, the recording's channel t) or "
           "seq_start,seq_end");
  for (const auto* group : {&rc.pos, &rc.defl}) {
    const size_t n =
        std::count_if(group->begin(), group->end(), [&](const std::string& s) { return rc.at.count(s) != 0; });
    if (n != 0 && n != 3)
      refuse(here + ": give all of " + (*group)[0] + "," + (*group)[1] + "," + (*group)[2] + " or none");
  }
  return rc;
}

// One pose's row (line `no`), its cells checked.
RefRow read_ref_row(const RefColumns& rc, const std::vector<std::string>& cells, const std::string& path, int no) {
  const std::string here = path + ":" + std::to_string(no);
  if (cells.size() != rc.count)
    refuse(here + ": " + std::to_string(cells.size()) + " cells, the header has " + std::to_string(rc.count));
  auto cell = [&](const std::string& name) -> double {
    const auto it = rc.at.find(name);
    if (it == rc.at.end() || cells[it->second].empty()) return kNaN;
    double v = 0;
    if (!parse_number(cells[it->second], v))
      refuse(here + ": column '" + name + "': '" + cells[it->second] + "' is not a finite number");
    // What a reference can be (a unit slip, or 1e308, would otherwise
    // reach the solver and fail it without a word about why).
    const auto [lo, hi, what] = reference_range(name, rc.strains);
    if (!(v >= lo && v <= hi))
      refuse(here + ": column '" + name + "': " + cells[it->second] + " is outside " + what + ": a unit slip?");
    return v;
  };
  RefRow r;
  r.pose.name = cells[rc.at.at("pose")];
  r.pose.line = no;
  const std::string where = here + ": pose '" + r.pose.name + "'";
  if (r.pose.name.empty()) refuse(here + ": column 'pose': a pose needs a name");
  r.by_seq = rc.by_seq;
  r.from = cell(rc.by_seq ? "seq_start" : "t_start");
  r.to = cell(rc.by_seq ? "seq_end" : "t_end");
  if (std::isnan(r.from) || std::isnan(r.to) || !(r.to > r.from))
    refuse(where + ": its range needs a start below its end");
  for (int k = 0; k < 3; ++k) r.pose.pos[k] = cell(rc.pos[k]), r.pose.defl[k] = cell(rc.defl[k]);
  for (const auto& c : rc.tips) r.pose.tip.push_back(cell(c));
  r.pose.sigma_m = cell("sigma_m");
  r.pose.sigma_strain = cell("sigma_strain");
  r.pose.payload = cell("payload");
  r.pose.ref_strain.assign(rc.strains.size(), kNaN);
  bool any_m = false, any_strain = false;
  for (int k = 0; k < 3; ++k) any_m |= !std::isnan(r.pose.pos[k]) || !std::isnan(r.pose.defl[k]);
  for (double v : r.pose.tip) any_m |= !std::isnan(v);
  for (size_t c = 0; c < rc.strains.size(); ++c) {
    r.pose.ref_strain[c] = cell(rc.strains[c]);
    any_strain |= !std::isnan(r.pose.ref_strain[c]);
  }
  if (!any_m && !any_strain) refuse(where + ": no reference measurement in it");
  if (any_m && !(r.pose.sigma_m > 0))
    refuse(where + ": column 'sigma_m': positions and deflections need their stated uncertainty (m, > 0)");
  if (any_strain && !(r.pose.sigma_strain > 0))
    refuse(where + ": column 'sigma_strain': reference strains need their stated uncertainty (m/m, > 0)");
  return r;
}

std::vector<RefRow> read_references(const std::string& path, const sf_robot& robot) {
  std::ifstream f(path);
  if (!f) refuse(path + ": cannot open the references: " + std::strerror(errno));
  int no = 0;
  const RefColumns rc = read_ref_header(f, path, robot, no);
  std::vector<RefRow> rows;
  std::set<std::string> names;
  std::string line;
  while (std::getline(f, line)) {
    ++no;
    if (line.empty() || line[0] == '#') continue;
    if (rows.size() >= 10000) refuse(path + ": more than 10000 poses");
    RefRow r = read_ref_row(rc, split_csv(line), path, no);
    if (!names.insert(r.pose.name).second)
      refuse(path + ":" + std::to_string(no) + ": pose '" + r.pose.name + "': named twice");
    rows.push_back(std::move(r));
  }
  if (rows.empty()) refuse(path + ": no poses after the header");
  return rows;
}

// What a gage (a tenth: past any gage's rupture) or a joint encoder (rad
// or m) can read.
constexpr double kMaxStrain = 0.1, kMaxJoint = 1000;

[[noreturn]] void bad_reading(const std::string& path, const std::string& channel, uint64_t seq, double v,
                              const char* unit, double bound) {
  char b[96];
  std::snprintf(b, sizeof b, "%.6g, beyond the +-%g %s any", v, bound, unit);
  refuse(path + ": channel " + channel + ", scan " + std::to_string(seq) + ": " + b +
         " reading can be (a board's garbage, or a channel in other units?)");
}

// Each pose's mean readings over its range. Scans that carry a quality flag
// are left out and counted; a pose left without scans is refused.
void read_poses(const std::string& path, const std::string& refs, const sf_robot& robot, std::vector<RefRow>& rows,
                bool quiet) {
  std::unique_ptr<rec::BlockSource> src = open_scans(path);
  const std::vector<std::string>& names = src->header().channels;
  const std::vector<std::string> strains = channels::all_strains(robot);
  auto column = [&](const std::string& ch) {
    const auto it = std::find(names.begin(), names.end(), ch);
    if (it == names.end())
      refuse(path + ": the recording has no channel '" + ch + "' (it has " + std::to_string(names.size()) + ")");
    return static_cast<size_t>(it - names.begin());
  };
  std::vector<size_t> sc;
  for (const auto& s : strains) sc.push_back(column(s));
  std::vector<size_t> qc;
  for (const auto& j : joint_channels(robot)) qc.push_back(column(j));
  const size_t t = rows[0].by_seq ? 0 : column("t");
  for (auto& r : rows) {
    r.pose.strain.assign(strains.size(), 0.0);
    r.pose.strain_sd.assign(strains.size(), 0.0);
    r.pose.q.assign(qc.size(), 0.0);
  }
  uint64_t flagged = 0, total = 0;
  double first = kNaN, last = kNaN;
  rec::BlockData b;
  rec::ReadStatus st;
  while ((st = src->next(b)) == rec::ReadStatus::kBlock) {
    for (uint32_t i = 0; i < b.n; ++i) {
      const double* s = b.samples.data() + static_cast<size_t>(i) * b.channels;
      const double key = rows[0].by_seq ? static_cast<double>(b.seq[i]) : s[t];
      if (std::isnan(first)) first = key;
      last = key;
      ++total;
      for (auto& r : rows) {
        if (key < r.from || key > r.to) continue;
        if (!b.flags.empty() && b.flags[i] != 0) {
          ++flagged;
          continue;
        }
        // A reading no gage or encoder gives (1e308 from a board's garbage)
        // is refused here, naming it, before its square overflows the
        // pose's spread and the solver fails on what no one can trace.
        for (size_t c = 0; c < sc.size(); ++c) {
          if (!(std::fabs(s[sc[c]]) <= kMaxStrain))
            bad_reading(path, strains[c], b.seq[i], s[sc[c]], "m/m", kMaxStrain);
          r.pose.strain[c] += s[sc[c]];
          r.pose.strain_sd[c] += s[sc[c]] * s[sc[c]];
        }
        for (size_t j = 0; j < qc.size(); ++j) {
          if (!(std::fabs(s[qc[j]]) <= kMaxJoint))
            bad_reading(path, names[qc[j]], b.seq[i], s[qc[j]], "rad or m", kMaxJoint);
          r.pose.q[j] += s[qc[j]];
        }
        ++r.pose.scans;
      }
    }
  }
  if (st == rec::ReadStatus::kTruncated)
    std::fprintf(stderr, "strainflow calibrate: %s: %s; using the scans before it\n", path.c_str(),
                 src->truncation().c_str());
  if (flagged)
    std::fprintf(stderr,
                 "strainflow calibrate: %llu scans in the poses' ranges carry a quality flag and are left out\n",
                 static_cast<unsigned long long>(flagged));
  for (auto& r : rows) {
    if (r.pose.scans == 0) {
      char range[160];
      std::snprintf(range, sizeof range, "%s %g..%g; the recording's %llu scans cover %g..%g", r.by_seq ? "seq" : "t",
                    r.from, r.to, static_cast<unsigned long long>(total), first, last);
      refuse(refs + ":" + std::to_string(r.pose.line) + ": pose '" + r.pose.name + "': no scans of " + path + " in " +
             range);
    }
    const double n = static_cast<double>(r.pose.scans);
    for (size_t c = 0; c < r.pose.strain.size(); ++c) {
      const double mean = r.pose.strain[c] / n;
      r.pose.strain[c] = mean;
      r.pose.strain_sd[c] = std::sqrt(std::max(0.0, r.pose.strain_sd[c] / n - mean * mean));
    }
    for (auto& v : r.pose.q) v /= n;
    for (size_t c = 0; c < r.pose.strain.size(); ++c)
      if (!std::isfinite(r.pose.strain[c]))
        refuse(refs + ":" + std::to_string(r.pose.line) + ": pose '" + r.pose.name + "': channel " + strains[c] +
               " of " + path + " is not finite over its range");
  }
  if (!quiet)
    std::fprintf(
        stderr, "strainflow calibrate: %s: %llu scans, %zu poses (%zu..%zu scans each)\n", path.c_str(),
        static_cast<unsigned long long>(total), rows.size(),
        std::min_element(rows.begin(), rows.end(), [](auto& a, auto& b) { return a.pose.scans < b.pose.scans; })
            ->pose.scans,
        std::max_element(rows.begin(), rows.end(), [](auto& a, auto& b) {
          return a.pose.scans < b.pose.scans;
        })->pose.scans);
}

}  // namespace

Zero read_zero(const std::string& path, const sf_robot& robot, bool quiet, const char* what) {
  std::vector<RefRow> rows(1);
  rows[0].pose.name = std::string("the ") + what + " recording";
  rows[0].by_seq = true;
  rows[0].from = 0;
  rows[0].to = INFINITY;
  read_poses(path, path, robot, rows, true);
  const Pose& z = rows[0].pose;
  if (z.scans < 10)
    refuse(path + ": " + std::to_string(z.scans) + " scans; a " + what + " recording needs at least 10");
  Zero out{path, z.scans, z.strain, {}, z.q};
  const std::vector<std::string> strains = channels::all_strains(robot);
  for (size_t c = 0; c < z.strain.size(); ++c) {
    if (std::abs(z.strain[c]) > 0.01)
      refuse(path + ": channel " + strains[c] + " reads " + std::to_string(z.strain[c]) + " m/m at the " + what +
             " pose: no bridge is that far out of balance (is it a strain channel, in m/m?)");
    out.se.push_back(z.strain_sd[c] / std::sqrt(static_cast<double>(z.scans)));
  }
  if (!quiet)
    std::fprintf(stderr, "strainflow calibrate: %s %s: %zu scans, readings %.3g..%.3g m/m\n", what, path.c_str(),
                 z.scans, *std::min_element(z.strain.begin(), z.strain.end()),
                 *std::max_element(z.strain.begin(), z.strain.end()));
  return out;
}

void apply_zero(std::vector<Param>& params, const Zero& z, double floor, double axial, const sf_robot& robot) {
  // The arm's weight in the zero pose, as sim_arm's statics give it: each
  // station's axial strain, the kZeroAxial priors' means.
  sf::sim::Statics statics(robot);
  const sf::sim::V3 none = sf::sim::V3::Zero();
  std::vector<sf::sim::LinkLoad> loads(robot.n_flexible, sf::sim::LinkLoad{none, none, none});
  if (z.q.size() == sf::joint_channels(robot).size())
    statics.loads(sf::sim::compose_arm(robot, z.q, nullptr, nullptr), sf::sim::gravity_down(robot, 9.81), 0,
                  sf::sim::V3::Zero(), 0, loads);
  // Each channel's station (a gage set, or the rosettes) and its share of
  // the axial strain there.
  std::vector<int> station;
  std::vector<double> share;
  for (int l = 0; l < channels::flexible_count(robot); ++l) {
    const sf_link_geometry& g = channels::link_geometry(robot, l);
    const sf_flexible_link* f = sf_robot_flexible(&robot, static_cast<uint32_t>(l));
    const double nu = f->material.poisson;
    const int first = static_cast<int>(params.size());
    for (uint32_t j = 0; j <= g.n_sets; ++j) {
      const std::string name = std::string(f->link) + (j < g.n_sets ? "_s" + std::to_string(j + 1) : "_rosettes");
      const double x = j < g.n_sets ? g.gage_x[j] : g.rosette_x;
      const double weight = sf::sim::Statics::axial_strain(loads[static_cast<size_t>(l)], *f, x);
      // (Its nominal stays 0: an offset's prior row reads offset + share x
      // (axial - nominal) = the zero's reading.)
      params.push_back({name, Group::kZeroAxial, 0.0, axial, 0, "m/m", weight, axial,
                        "the URDF's masses in the zero pose (--tolerance zero_axial)"});
    }
    for (uint32_t j = 0; j < g.n_sets; ++j)
      for (int k = 0; k < channels::kGagesPerSet; ++k) {
        station.push_back(first + static_cast<int>(j));
        share.push_back(1);
      }
    for (int r = 0; r < static_cast<int>(channels::kRosettes); ++r)
      for (const double s : {1.0, (1 - nu) / 2, -nu}) {
        station.push_back(first + static_cast<int>(g.n_sets));
        share.push_back(s);
      }
  }
  for (Param& q : params)
    if (q.group == Group::kOffset) {
      const size_t c = static_cast<size_t>(q.index);
      q.prior = z.mean[c];
      q.sigma = std::sqrt(z.se[c] * z.se[c] + floor * floor);
      q.scale = q.sigma;
      q.source = "--zero";
      q.axial = station[c];
      q.axial_share = share[c];
    }
}

void apply_shunt(std::vector<Param>& params, const Zero& zero, const Zero& shunt, double strain, double gage_factor,
                 const std::vector<std::string>& names) {
  for (Param& q : params) {
    if (q.group != Group::kGain) continue;
    const size_t c = static_cast<size_t>(q.index);
    const double e = (shunt.mean[c] - zero.mean[c]) / strain;
    const double se = std::hypot(shunt.se[c], zero.se[c]) / std::abs(strain);
    if (!(e > 0.5 && e < 2))
      refuse(shunt.path + ": channel " + names[c] + " steps " + std::to_string(shunt.mean[c] - zero.mean[c]) +
             " m/m from the zero recording, " + std::to_string(e) + " times --shunt-strain " + std::to_string(strain) +
             ": no channel's gain is that far off (the shunt's sign, its strain, or the zero pose?)");
    q.prior = 1 / e;
    q.sigma = std::hypot(se / (e * e), gage_factor);
    q.scale = q.sigma;
    q.source = "--shunt and the gage factor's tolerance";
  }
}

std::vector<Pose> read_calibration_poses(const std::string& references, const std::string& recording,
                                         const sf_robot& robot, bool quiet) {
  std::vector<RefRow> rows = read_references(references, robot);
  read_poses(recording, references, robot, rows, quiet);
  std::vector<Pose> poses;
  for (auto& r : rows) poses.push_back(std::move(r.pose));
  return poses;
}

}  // namespace sf::calib
