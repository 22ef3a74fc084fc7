// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate: corrections to the robot file's and the board's
// nominal data (gains, offsets, gage stations, torsion lever arms, encoder
// offsets) fitted by Levenberg-Marquardt (Eigen's unsupported module, a
// port of MINPACK's lmder) to reference measurements of held poses, with
// what the poses cannot determine named and held, standard errors,
// leave-one-pose-out cross-validation, and a calibration file with its
// provenance (calibrate_model.hpp is the model).
#include "cmd_calibrate.hpp"

#include <strainflow/version.h>
#include <sys/wait.h>
#include <unistd.h>
#include <strainflow/open_scans.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <unsupported/Eigen/NonLinearOptimization>
#include <vector>

#include "calibrate_model.hpp"
#include "calibration.hpp"
#include "cli.hpp"
#include "files.hpp"
#include "robot.hpp"
#include "value.hpp"

namespace fs = std::filesystem;

namespace sf {
namespace {

using calib::Group;
using calib::Param;
using calib::Pose;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Args {
  std::string robot, recording, references, out = "calibration.yaml", report_json, plot;
  std::set<Group> fit = {Group::kGain, Group::kOffset};
  std::string fit_text = "gains,offsets";
  bool exact = true, quiet = false;
};

[[noreturn]] void refuse(const std::string& why) { throw ConfigError(why); }

// --- the references ----------------------------------------------------------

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
  if (std::find(strains.begin(), strains.end(), column) != strains.end())
    return {-0.1, 0.1, "+-0.1 m/m (10% strain; a gage fails long before)"};
  return {-100.0, 100.0, "+-100 m (no arm reaches further)"};
}

std::vector<RefRow> read_references(const std::string& path, const std::vector<std::string>& strains) {
  std::ifstream f(path);
  if (!f) refuse(path + ": cannot open the references: " + std::strerror(errno));
  const std::vector<std::string> pos = {"x", "y", "z"}, defl = {"dx", "dy", "dz"},
                                 tips = {"l2_u", "l2_v", "l2_w", "l3_u", "l3_v", "l3_w"};
  std::vector<std::string> known = {"pose", "t_start", "t_end", "seq_start", "seq_end", "sigma_m", "sigma_strain"};
  for (const auto* v : {&pos, &defl, &tips})
    for (const auto& s : *v) known.push_back(s);
  for (const auto& s : strains) known.push_back(s);
  std::string line;
  int no = 0;
  std::vector<std::string> cols;
  while (std::getline(f, line)) {
    ++no;
    if (line.empty() || line[0] == '#') continue;
    cols = split_csv(line);
    break;
  }
  if (cols.empty()) refuse(path + ": no header line (pose,t_start,t_end,x,y,z,sigma_m,...)");
  std::map<std::string, size_t> at;
  for (size_t c = 0; c < cols.size(); ++c) {
    if (std::find(known.begin(), known.end(), cols[c]) == known.end())
      refuse(path + ":" + std::to_string(no) + ": column " + std::to_string(c + 1) + ": unknown column '" + cols[c] +
             "'" + did_you_mean(cols[c], known));
    if (at.count(cols[c])) refuse(path + ":" + std::to_string(no) + ": column '" + cols[c] + "' appears twice");
    at[cols[c]] = c;
  }
  const bool by_t = at.count("t_start") && at.count("t_end"), by_seq = at.count("seq_start") && at.count("seq_end");
  if (!at.count("pose") || by_t == by_seq)
    refuse(path + ":" + std::to_string(no) +
           ": the header needs 'pose' and either t_start,t_end (s, the recording's channel t) or seq_start,seq_end");
  for (const auto* group : {&pos, &defl}) {
    const size_t n =
        std::count_if(group->begin(), group->end(), [&](const std::string& s) { return at.count(s) != 0; });
    if (n != 0 && n != 3)
      refuse(path + ":" + std::to_string(no) + ": give all of " + (*group)[0] + "," + (*group)[1] + "," + (*group)[2] +
             " or none");
  }
  std::vector<RefRow> rows;
  std::set<std::string> names;
  while (std::getline(f, line)) {
    ++no;
    if (line.empty() || line[0] == '#') continue;
    if (rows.size() >= 10000) refuse(path + ": more than 10000 poses");
    const std::vector<std::string> cells = split_csv(line);
    if (cells.size() != cols.size())
      refuse(path + ":" + std::to_string(no) + ": " + std::to_string(cells.size()) + " cells, the header has " +
             std::to_string(cols.size()));
    auto cell = [&](const std::string& name) -> double {
      const auto it = at.find(name);
      if (it == at.end() || cells[it->second].empty()) return kNaN;
      double v = 0;
      if (!parse_number(cells[it->second], v))
        refuse(path + ":" + std::to_string(no) + ": column '" + name + "': '" + cells[it->second] +
               "' is not a finite number");
      // What a reference can be (a unit slip, or 1e308, would otherwise
      // reach the solver and fail it without a word about why).
      const auto [lo, hi, what] = reference_range(name, strains);
      if (!(v >= lo && v <= hi))
        refuse(path + ":" + std::to_string(no) + ": column '" + name + "': " + cells[it->second] + " is outside " +
               what + ": a unit slip?");
      return v;
    };
    RefRow r;
    r.pose.name = cells[at["pose"]];
    r.pose.line = no;
    const std::string where = path + ":" + std::to_string(no) + ": pose '" + r.pose.name + "'";
    if (r.pose.name.empty()) refuse(path + ":" + std::to_string(no) + ": column 'pose': a pose needs a name");
    if (!names.insert(r.pose.name).second) refuse(where + ": named twice");
    r.by_seq = by_seq;
    r.from = cell(by_seq ? "seq_start" : "t_start");
    r.to = cell(by_seq ? "seq_end" : "t_end");
    if (std::isnan(r.from) || std::isnan(r.to) || !(r.to > r.from))
      refuse(where + ": its range needs a start below its end");
    for (int k = 0; k < 3; ++k) r.pose.pos[k] = cell(pos[k]), r.pose.defl[k] = cell(defl[k]);
    for (int k = 0; k < 6; ++k) r.pose.tip[k] = cell(tips[k]);
    r.pose.sigma_m = cell("sigma_m");
    r.pose.sigma_strain = cell("sigma_strain");
    r.pose.ref_strain.assign(strains.size(), kNaN);
    bool any_m = false, any_strain = false;
    for (int k = 0; k < 3; ++k) any_m |= !std::isnan(r.pose.pos[k]) || !std::isnan(r.pose.defl[k]);
    for (int k = 0; k < 6; ++k) any_m |= !std::isnan(r.pose.tip[k]);
    for (size_t c = 0; c < strains.size(); ++c) {
      r.pose.ref_strain[c] = cell(strains[c]);
      any_strain |= !std::isnan(r.pose.ref_strain[c]);
    }
    if (!any_m && !any_strain) refuse(where + ": no reference measurement in it");
    if (any_m && !(r.pose.sigma_m > 0))
      refuse(where + ": column 'sigma_m': positions and deflections need their stated uncertainty (m, > 0)");
    if (any_strain && !(r.pose.sigma_strain > 0))
      refuse(where + ": column 'sigma_strain': reference strains need their stated uncertainty (m/m, > 0)");
    rows.push_back(std::move(r));
  }
  if (rows.empty()) refuse(path + ": no poses after the header");
  return rows;
}

// --- the recording -------------------------------------------------------------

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
  const size_t yaw = column("yaw"), sh = column("shoulder"), el = column("elbow");
  const size_t t = rows[0].by_seq ? 0 : column("t");
  for (auto& r : rows) {
    r.pose.strain.assign(strains.size(), 0.0);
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
        for (size_t c = 0; c < sc.size(); ++c) r.pose.strain[c] += s[sc[c]];
        r.pose.yaw += s[yaw], r.pose.shoulder += s[sh], r.pose.elbow += s[el];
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
    for (auto& v : r.pose.strain) v /= n;
    r.pose.yaw /= n, r.pose.shoulder /= n, r.pose.elbow /= n;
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

// --- the parameters --------------------------------------------------------------

std::vector<Param> make_params(const sf_robot& robot, const std::set<Group>& fit) {
  std::vector<Param> p;
  const std::vector<std::string> strains = channels::all_strains(robot);
  if (fit.count(Group::kGain))
    for (size_t c = 0; c < strains.size(); ++c) p.push_back({strains[c], Group::kGain, 1.0, 0.01, int(c), 0.02, ""});
  if (fit.count(Group::kOffset))
    for (size_t c = 0; c < strains.size(); ++c)
      p.push_back({strains[c], Group::kOffset, 0.0, 1e-5, int(c), 2e-4, "m/m"});
  for (int l = 0; l < 2; ++l) {
    const sf_link_geometry& g = channels::link_geometry(robot, l);
    const std::string ln = l ? "l3" : "l2";
    if (fit.count(Group::kStation))
      for (uint32_t j = 0; j < g.n_sets; ++j)
        p.push_back({ln + "_s" + std::to_string(j + 1), Group::kStation, g.gage_x[j], 1e-3, l * 8 + int(j), 0.01, "m"});
    if (fit.count(Group::kLeverArm)) p.push_back({ln, Group::kLeverArm, g.torsion_depth, 1e-3, l, 0.005, "m"});
  }
  if (fit.count(Group::kEncoder))
    for (int j = 0; j < 3; ++j) p.push_back({channels::kJointNames[j], Group::kEncoder, 0.0, 1e-3, j, 0.02, "rad"});
  return p;
}

std::string param_label(const Param& q) {
  switch (q.group) {
    case Group::kGain:
      return q.name + " gain";
    case Group::kOffset:
      return q.name + " offset";
    case Group::kStation:
      return q.name + " station";
    case Group::kLeverArm:
      return q.name + " torsion lever arm";
    case Group::kEncoder:
      return q.name + " encoder offset";
  }
  return q.name;
}

// What would determine a parameter the poses leave open, from what it does
// at these poses: `effect_mm`, the most a change of its limit moves any
// pose's EECP; `sigma_mm`, the references' stated uncertainty.
std::string advice(const Param& q, bool has_strain_ref, double effect_mm, double sigma_mm, const std::string& with) {
  char moves[160], sig[32];
  std::snprintf(moves, sizeof moves, "at these poses a change of %g %s moves the EECP by at most %.3g mm", q.limit,
                q.unit, effect_mm);
  std::snprintf(sig, sizeof sig, "%.3g", sigma_mm);
  const std::string link = q.name.substr(1, 1);
  if ((q.group == Group::kGain || q.group == Group::kOffset) && !has_strain_ref && effect_mm < sigma_mm)
    return std::string(moves) + ": a reference strain for " + q.name + " (a column '" + q.name +
           "' in the references) at poses that strain it by different amounts";
  if (effect_mm < 0.05 * sigma_mm)
    return std::string(moves) + ", far below the references' +-" + sig + " mm: no reference here sees it" +
           (q.group == Group::kLeverArm
                ? " (link " + link +
                      "'s twist moves the EECP only as far as the end effector lies off that link's axis)"
                : std::string());
  if (!with.empty())
    return std::string(moves) + ", as some combination of " + with +
           " does: poses that load the link in other ways (other payloads and angles) would tell them apart";
  return std::string(moves) + ", against references of +-" + sig +
         " mm: heavier payloads (larger deflections), more precise references or more poses";
}

// --- the fit ---------------------------------------------------------------------

struct Problem {
  const calib::Model* model;
  const std::vector<Pose>* poses;
  std::vector<Param> all;    // every parameter of the chosen groups
  std::vector<int> free;     // indices into all that the solver moves
  std::vector<int> use;      // poses in the fit
  std::vector<double> base;  // every parameter's value when not free

  std::vector<double> values(const Eigen::VectorXd& z) const {
    std::vector<double> v = base;
    for (size_t k = 0; k < free.size(); ++k) v[free[k]] = all[free[k]].nominal + all[free[k]].scale * z[k];
    return v;
  }
  void residuals(const Eigen::VectorXd& z, std::vector<double>& r) const {
    r.clear();
    const std::vector<double> v = values(z);
    for (int i : use) model->residuals((*poses)[i], model->predict((*poses)[i], all, v), r);
  }
  size_t count() const {
    std::vector<double> r;
    residuals(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(free.size())), r);
    return r.size();
  }
};

// Eigen's LevenbergMarquardt functor: residuals and a central-difference
// Jacobian (the model is smooth; one unit of z is a plausible correction).
struct Functor {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  const Problem& p;
  int m;
  int inputs() const { return static_cast<int>(p.free.size()); }
  int values() const { return m; }
  int operator()(const Eigen::VectorXd& z, Eigen::VectorXd& f) const {
    std::vector<double> r;
    p.residuals(z, r);
    f = Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
    return 0;
  }
  int df(const Eigen::VectorXd& z, Eigen::MatrixXd& j) const {
    constexpr double h = 1e-3;
    j.resize(m, inputs());
    Eigen::VectorXd zp = z, fp(m), fm(m);
    for (int k = 0; k < inputs(); ++k) {
      zp[k] = z[k] + h;
      (*this)(zp, fp);
      zp[k] = z[k] - h;
      (*this)(zp, fm);
      zp[k] = z[k];
      j.col(k) = (fp - fm) / (2 * h);
    }
    return 0;
  }
};

struct FitResult {
  Eigen::VectorXd z;
  int status = 0, iterations = 0;
  double cost = 0;  // sum of squared normalized residuals
  size_t m = 0;
};

FitResult solve(const Problem& p, Eigen::VectorXd z0) {
  FitResult out;
  out.m = p.count();
  if (z0.size() == 0) {  // nothing free: the nominal values' cost
    std::vector<double> r;
    p.residuals(z0, r);
    for (double v : r) out.cost += v * v;
    return out;
  }
  Functor f{p, static_cast<int>(out.m)};
  Eigen::LevenbergMarquardt<Functor> lm(f);
  lm.parameters.xtol = 1e-12;
  lm.parameters.ftol = 1e-14;
  lm.parameters.maxfev = 400;
  out.status = lm.minimize(z0);
  out.iterations = static_cast<int>(lm.iter);
  out.z = z0;
  std::vector<double> r;
  p.residuals(z0, r);
  for (double v : r) out.cost += v * v;
  return out;
}

Eigen::MatrixXd jacobian(const Problem& p, const Eigen::VectorXd& z) {
  Functor f{p, static_cast<int>(p.count())};
  Eigen::MatrixXd j;
  f.df(z, j);
  return j;
}

// Covariance of z, (J^T J)^-1 through the SVD, a singular direction's
// variance made huge rather than infinite.
Eigen::MatrixXd covariance(const Eigen::MatrixXd& j) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  const double floor = std::max(s.size() ? s[0] : 1.0, 1e-300) * 1e-12;
  Eigen::VectorXd inv(s.size());
  for (Eigen::Index k = 0; k < s.size(); ++k) inv[k] = 1 / std::pow(std::max(s[k], floor), 2);
  return svd.matrixV() * inv.asDiagonal() * svd.matrixV().transpose();
}

struct Held {
  int param;
  double se;         // what its standard error would have been
  std::string with;  // the parameters it is confounded with
};

// Greedy: while some free parameter's standard error exceeds its limit,
// hold the worst at its nominal value. The rest are what the poses
// determine.
std::vector<Held> select_free(Problem& p) {
  std::vector<Held> held;
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(p.free.size()));
  const Eigen::MatrixXd j_all = jacobian(p, z0);
  std::vector<int> cols(p.free.size());
  for (size_t k = 0; k < cols.size(); ++k) cols[k] = static_cast<int>(k);
  while (!cols.empty()) {
    Eigen::MatrixXd j(j_all.rows(), static_cast<Eigen::Index>(cols.size()));
    for (size_t k = 0; k < cols.size(); ++k) j.col(static_cast<Eigen::Index>(k)) = j_all.col(cols[k]);
    const Eigen::MatrixXd cov = covariance(j);
    int worst = -1;
    double ratio = 1;
    for (size_t k = 0; k < cols.size(); ++k) {
      const Param& q = p.all[p.free[cols[k]]];
      const double r = std::sqrt(cov(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k))) * q.scale / q.limit;
      if (r > ratio) ratio = r, worst = static_cast<int>(k);
    }
    if (worst < 0) break;
    // Its partners: the parameters most correlated with it.
    const Eigen::Index w = worst;
    std::vector<std::pair<double, int>> corr;
    for (size_t k = 0; k < cols.size(); ++k) {
      if (static_cast<Eigen::Index>(k) == w) continue;
      const double c = cov(w, static_cast<Eigen::Index>(k)) /
                       std::sqrt(cov(w, w) * cov(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)));
      if (std::abs(c) > 0.9) corr.emplace_back(-std::abs(c), cols[k]);
    }
    std::sort(corr.begin(), corr.end());
    std::string with;
    for (size_t k = 0; k < corr.size() && k < 3; ++k)
      with += (k ? ", " : "") + param_label(p.all[p.free[corr[k].second]]);
    const Param& q = p.all[p.free[cols[worst]]];
    held.push_back({p.free[cols[worst]], std::sqrt(cov(w, w)) * q.scale, with});
    cols.erase(cols.begin() + worst);
  }
  std::vector<int> keep;
  for (int c : cols) keep.push_back(p.free[c]);
  p.free = keep;
  return held;
}

// --- output ----------------------------------------------------------------------

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string yaml_str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

struct PoseReport {
  std::string name;
  double before_mm, after_mm, cv_mm, deflection_mm;
};

bool write_text(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    f.flush();
    if (!f) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

// The plot: matplotlib, from the report's JSON, by calibrate_plot.py.
std::string plot_script() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (const fs::path& p :
       {exe.parent_path() / "calibrate_plot.py", exe.parent_path() / "../share/strainflow/calibrate_plot.py",
        fs::path(STRAINFLOW_SOURCE_DIR) / "tools/strainflow/calibrate_plot.py"})
    if (fs::exists(p, ec)) return p.string();
  return "";
}

int run_plot(const std::string& json, const std::string& png) {
  const std::string script = plot_script();
  if (script.empty()) {
    std::fprintf(stderr, "strainflow calibrate: --plot: calibrate_plot.py is not installed beside strainflow\n");
    return 1;
  }
  const char* py = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
  const pid_t pid = fork();
  if (pid == 0) {
    execlp(py, py, script.c_str(), json.c_str(), png.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int st = 0;
  if (pid < 0 || waitpid(pid, &st, 0) < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
    std::fprintf(stderr, "strainflow calibrate: --plot: %s %s failed (python3-matplotlib installed?)\n", py,
                 script.c_str());
    return 1;
  }
  return 0;
}

bool parse_args(int argc, char** argv, Args& a, std::string& err) {
  for (int i = 2; i < argc; ++i) {
    const std::string o = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) return err = o + " needs a value", false;
      out = argv[++i];
      return true;
    };
    if (o == "--robot") {
      if (!value(a.robot)) return false;
    } else if (o == "--recording") {
      if (!value(a.recording)) return false;
    } else if (o == "--references") {
      if (!value(a.references)) return false;
    } else if (o == "--out") {
      if (!value(a.out)) return false;
    } else if (o == "--report-json") {
      if (!value(a.report_json)) return false;
    } else if (o == "--plot") {
      if (!value(a.plot)) return false;
    } else if (o == "--quiet")
      a.quiet = true;
    else if (o == "--chain") {
      std::string c;
      if (!value(c)) return false;
      if (c != "exact" && c != "superposition") return err = "--chain: exact or superposition, not '" + c + "'", false;
      a.exact = c == "exact";
    } else if (o == "--fit") {
      if (!value(a.fit_text)) return false;
      a.fit.clear();
      std::stringstream ss(a.fit_text);
      std::string g;
      const std::vector<std::string> names = {"gains", "offsets", "stations", "lever_arm", "encoders"};
      while (std::getline(ss, g, ',')) {
        const auto it = std::find(names.begin(), names.end(), g);
        if (it == names.end()) return err = "--fit: unknown group '" + g + "'" + did_you_mean(g, names), false;
        a.fit.insert(static_cast<Group>(it - names.begin()));
      }
      if (a.fit.empty()) return err = "--fit: name at least one of gains,offsets,stations,lever_arm,encoders", false;
    } else {
      return err = cli::unknown_option("calibrate", o), false;
    }
  }
  if (a.robot.empty() || a.recording.empty() || a.references.empty())
    return err = "--robot, --recording and --references are required", false;
  return true;
}

}  // namespace

int cmd_calibrate(int argc, char** argv) {
  Args a;
  std::string err;
  if (!parse_args(argc, argv, a, err)) return cli::usage_error("calibrate", err);
  // Where it writes, checked before the fit: never an input or another
  // output (by any name), nor a FIFO, a folder or in no folder.
  const std::vector<FileUse> files = {
      {"--robot", a.robot, false},
      {"--recording", a.recording, false},
      {"--references", a.references, false},
      {"--out", a.out, true},
      {"--report-json", a.report_json, true},
      {"--plot", a.plot, true},
      {"--plot's data (--plot + .json)", a.report_json.empty() && !a.plot.empty() ? a.plot + ".json" : "", true}};
  if (const std::string why = output_refusal(files); !why.empty()) {
    std::fprintf(stderr, "strainflow calibrate: %s\n", why.c_str());
    return cli::kExitUsage;
  }
  for (const auto& [flag, path, output] : files) {
    if (path.empty() || !output || fs::is_directory(fs::absolute(path).parent_path())) continue;
    std::fprintf(stderr, "strainflow calibrate: %s: '%s' is in a folder that does not exist\n", flag.c_str(),
                 path.c_str());
    return cli::kExitUsage;
  }
  std::vector<Pose> poses;
  sf_robot robot{};
  std::string robot_text;
  std::vector<Param> params;
  std::string rec_sha, ref_sha;
  try {
    robot = load_robot(a.robot, &robot_text);
    if (robot.link2.n_sets != 3 || robot.link3.n_sets != 3)
      refuse(a.robot + ": calibrate fits the lagrange estimator, which takes 3 gage sets per link");
    const std::vector<std::string> strains = channels::all_strains(robot);
    std::vector<RefRow> rows = read_references(a.references, strains);
    read_poses(a.recording, a.references, robot, rows, a.quiet);
    for (auto& r : rows) poses.push_back(std::move(r.pose));
    params = make_params(robot, a.fit);
    rec_sha = sha256_file(a.recording);  // the inputs as they were read, for the provenance
    ref_sha = sha256_file(a.references);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow calibrate: %s\n", e.what());
    return cli::kExitUsage;
  }
  const calib::Model model(robot, a.exact);
  Problem p{&model, &poses, params, {}, {}, {}};
  for (const auto& q : params) p.base.push_back(q.nominal);
  for (size_t k = 0; k < params.size(); ++k) p.free.push_back(static_cast<int>(k));
  for (size_t i = 0; i < poses.size(); ++i) p.use.push_back(static_cast<int>(i));
  // Enough poses for the parameters chosen: each pose gives m measurements.
  const size_t m = p.count();
  const double per_pose = static_cast<double>(m) / static_cast<double>(poses.size());
  const size_t need =
      std::max<size_t>(3, static_cast<size_t>(std::ceil((static_cast<double>(params.size()) + 1) / per_pose)));
  if (poses.size() < need) {
    std::fprintf(stderr,
                 "strainflow calibrate: --fit %s: %zu parameters need at least %zu poses (each of these gives %.0f "
                 "measurements; leaving one out for cross-validation needs 3 or more); %s has %zu\n",
                 a.fit_text.c_str(), params.size(), need, per_pose, a.references.c_str(), poses.size());
    return cli::kExitUsage;
  }
  std::vector<bool> strain_ref(channels::all_strains(robot).size(), false);
  for (const auto& ps : poses)
    for (size_t c = 0; c < ps.ref_strain.size(); ++c) strain_ref[c] = strain_ref[c] || !std::isnan(ps.ref_strain[c]);

  const std::vector<Held> held = select_free(p);
  const size_t nfree = p.free.size();
  if (nfree == 0)
    std::fprintf(stderr, "strainflow calibrate: the poses determine none of the parameters of --fit %s\n",
                 a.fit_text.c_str());
  const FitResult fit = solve(p, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(nfree)));
  if (fit.status < 0 || !std::isfinite(fit.cost)) {
    // The free parameter that ran furthest, in its own scale, is where to look.
    const std::vector<double> at = p.values(fit.z);
    size_t worst = nfree;
    double far = -1;
    for (size_t k = 0; k < nfree; ++k) {
      const Param& q = params[p.free[k]];
      const double d = std::isfinite(at[p.free[k]]) ? std::abs(at[p.free[k]] - q.nominal) / q.scale : INFINITY;
      if (d > far) far = d, worst = k;
    }
    std::string which = "no parameter was free";
    if (worst < nfree) {
      const Param& q = params[p.free[worst]];
      which = "the parameter furthest from its nominal value is " + q.name + " (" + q.unit +
              "): " + (std::isfinite(at[p.free[worst]]) ? num(at[p.free[worst]]) : std::string("not finite")) +
              " against " + num(q.nominal);
    }
    std::fprintf(stderr,
                 "strainflow calibrate: the solver failed (status %d, cost %s); %s: check the references and poses "
                 "that move it, or leave it out of --fit\n",
                 fit.status, num(fit.cost).c_str(), which.c_str());
    return cli::kExitFailed;
  }
  const std::vector<double> fitted = p.values(fit.z);
  const Eigen::MatrixXd cov = nfree ? covariance(jacobian(p, fit.z)) : Eigen::MatrixXd();
  std::vector<double> se(params.size(), 0.0);
  for (size_t k = 0; k < nfree; ++k)
    se[p.free[k]] =
        std::sqrt(cov(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k))) * params[p.free[k]].scale;
  const double dof = static_cast<double>(fit.m) - static_cast<double>(nfree);
  const double chi2 = dof > 0 ? fit.cost / dof : kNaN;

  // Leave one pose out: fit without it, predict it.
  std::vector<PoseReport> report;
  double sb = 0, sa = 0, sc = 0, sp = 0;
  int npos = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    Problem q = p;
    q.use.erase(q.use.begin() + static_cast<long>(i));
    const FitResult loo = solve(q, fit.z);
    const calib::Prediction before = model.predict(poses[i], params, p.base);
    const calib::Prediction after = model.predict(poses[i], params, fitted);
    const calib::Prediction cv = model.predict(poses[i], params, q.values(loo.z));
    PoseReport r{poses[i].name, calib::Model::eecp_error(poses[i], before) * 1e3,
                 calib::Model::eecp_error(poses[i], after) * 1e3, calib::Model::eecp_error(poses[i], cv) * 1e3, kNaN};
    // The deflection: measured, or the measured position less the nominal one.
    Eigen::Vector3d d;
    bool have = true;
    for (int k = 0; k < 3; ++k) {
      if (!std::isnan(poses[i].defl[k]))
        d[k] = poses[i].defl[k];
      else if (!std::isnan(poses[i].pos[k]))
        d[k] = poses[i].pos[k] - (after.pos[k] - after.defl[k]);
      else
        have = false;
    }
    if (have) r.deflection_mm = d.norm() * 1e3;
    if (!std::isnan(r.before_mm)) {
      sb += r.before_mm * r.before_mm, sa += r.after_mm * r.after_mm, sc += r.cv_mm * r.cv_mm;
      sp += poses[i].sigma_m * poses[i].sigma_m * 1e6;
      ++npos;
    }
    report.push_back(r);
  }
  const double rms_before = npos ? std::sqrt(sb / npos) : kNaN, rms_after = npos ? std::sqrt(sa / npos) : kNaN,
               rms_cv = npos ? std::sqrt(sc / npos) : kNaN;
  // What the stated uncertainty predicts for a held-out pose's error: the
  // reference's own (3 coordinates) plus the fit's, from the covariance.
  double pred = 0;
  if (npos) {
    for (size_t i = 0; i < poses.size(); ++i) {
      if (std::isnan(report[i].before_mm)) continue;
      Eigen::MatrixXd jp(3, static_cast<Eigen::Index>(nfree));
      for (size_t k = 0; k < nfree; ++k) {
        std::vector<double> vp = fitted, vm = fitted;
        const Param& q = params[p.free[k]];
        vp[p.free[k]] += q.scale * 1e-3;
        vm[p.free[k]] -= q.scale * 1e-3;
        const calib::Prediction yp = model.predict(poses[i], params, vp), ym = model.predict(poses[i], params, vm);
        const bool by_pos = !std::isnan(poses[i].pos[0]);
        const Eigen::Vector3d dv = by_pos ? Eigen::Vector3d(yp.pos - ym.pos) : Eigen::Vector3d(yp.defl - ym.defl);
        jp.col(static_cast<Eigen::Index>(k)) = dv / 2e-3;
      }
      const double fit_var = nfree ? (jp * cov * jp.transpose()).trace() : 0.0;
      pred += 3 * poses[i].sigma_m * poses[i].sigma_m + fit_var;
    }
    pred = std::sqrt(pred / npos) * 1e3;
  }

  // The table.
  std::printf("strainflow calibrate: --fit %s, %zu poses, %zu measurements, %zu parameters fitted, %zu held\n",
              a.fit_text.c_str(), poses.size(), fit.m, nfree, held.size());
  std::printf("%-14s %12s %12s %12s %12s %9s %9s\n", "pose", "deflection", "before mm", "after mm", "held-out mm",
              "before %", "after %");
  for (const auto& r : report)
    std::printf("%-14s %12.3f %12.4f %12.4f %12.4f %9.3f %9.3f\n", r.name.c_str(), r.deflection_mm, r.before_mm,
                r.after_mm, r.cv_mm, 100 * r.before_mm / r.deflection_mm, 100 * r.after_mm / r.deflection_mm);
  std::printf(
      "EECP error RMS: before %.4f mm, after %.4f mm, leave-one-pose-out %.4f mm (the stated uncertainty "
      "and the fit's covariance predict %.4f mm); chi2/dof %.3f; %d solver iterations\n",
      rms_before, rms_after, rms_cv, pred, chi2, fit.iterations);
  for (const auto& h : held) {
    const Param& q = params[h.param];
    char se_text[96];
    if (h.se > 100 * q.limit)
      std::snprintf(se_text, sizeof se_text, "standard error over 100 times the %g %s allowed", q.limit, q.unit);
    else
      std::snprintf(se_text, sizeof se_text, "standard error %.3g %s, more than %g", h.se, q.unit, q.limit);
    std::printf("held at nominal: %s: the poses do not determine it (%s)%s\n", param_label(q).c_str(), se_text,
                h.with.empty() ? "" : ("; confounded with " + h.with).c_str());
    // Its effect: the EECP's change per unit of it, at each pose.
    double effect = 0, sigma = 0;
    for (const auto& ps : poses) {
      std::vector<double> vp = fitted, vm = fitted;
      vp[h.param] += q.limit / 2;
      vm[h.param] -= q.limit / 2;
      const calib::Prediction yp = model.predict(ps, params, vp), ym = model.predict(ps, params, vm);
      effect = std::max(effect, (yp.pos - ym.pos).norm() * 1e3);
      if (!std::isnan(ps.sigma_m)) sigma = std::max(sigma, ps.sigma_m * 1e3);
    }
    const bool gage = q.group == Group::kGain || q.group == Group::kOffset;
    std::printf("  to determine it: %s\n",
                advice(q, gage && strain_ref[static_cast<size_t>(q.index)], effect, sigma, h.with).c_str());
  }
  if (!a.quiet)
    for (size_t k = 0; k < nfree; ++k) {
      const Param& q = params[p.free[k]];
      if (q.group == Group::kGain || q.group == Group::kOffset) continue;
      std::printf("fitted: %-28s %.6g %s +- %.2g (nominal %.6g)\n", param_label(q).c_str(), fitted[p.free[k]], q.unit,
                  se[p.free[k]], q.nominal);
    }

  // The calibration file.
  std::ostringstream y;
  y << "# strainflow calibration: apply it with the graph's top-level `calibration:` key.\n"
    << "strainflow_calibration: 1\n"
    << "created: " << now_utc() << "\n"
    << "tool: " << yaml_str(std::string("strainflow ") + STRAINFLOW_VERSION_STRING + " calibrate") << "\n"
    << "robot: {file: " << yaml_str(fs::absolute(a.robot).string()) << ", sha256: " << sha256_hex(robot_text) << "}\n"
    << "inputs:\n"
    << "  recording: {file: " << yaml_str(fs::absolute(a.recording).string()) << ", sha256: " << rec_sha << "}\n"
    << "  references: {file: " << yaml_str(fs::absolute(a.references).string()) << ", sha256: " << ref_sha << "}\n"
    << "fit: [" << a.fit_text << "]\n"
    << "estimator: lagrange\n"
    << "chain: " << (a.exact ? "exact" : "superposition") << "\n"
    << "residuals: {poses: " << poses.size() << ", eecp_rms_mm_before: " << num(rms_before)
    << ", eecp_rms_mm_after: " << num(rms_after) << ", eecp_rms_mm_held_out: " << num(rms_cv)
    << ", eecp_rms_mm_predicted: " << num(pred) << ", chi2_per_dof: " << num(chi2) << "}\n";
  y << "held:" << (held.empty() ? " []\n" : "\n");
  for (const auto& h : held)
    y << "  - {parameter: " << yaml_str(param_label(params[h.param])) << ", standard_error: " << num(h.se) << "}\n";
  bool geo = false;
  for (int l = 0; l < 2; ++l) {
    std::string sets, sets_se, td;
    for (size_t k = 0; k < params.size(); ++k) {
      const Param& q = params[k];
      if (q.group == Group::kStation && q.index / 8 == l) {
        sets += (sets.empty() ? "" : ", ") + num(fitted[k]);
        sets_se += (sets_se.empty() ? "" : ", ") + num(se[k]);
      }
      if (q.group == Group::kLeverArm && q.index == l)
        td = "torsion_depth: " + num(fitted[k]) + ", torsion_depth_se: " + num(se[k]);
    }
    if (sets.empty() && td.empty()) continue;
    if (!geo) y << "geometry:\n";
    geo = true;
    y << "  " << (l ? "l3" : "l2") << ": {";
    if (!sets.empty())
      y << "gage_sets: [" << sets << "], gage_sets_se: [" << sets_se << "]" << (td.empty() ? "" : ", ");
    y << td << "}\n";
  }
  if (a.fit.count(Group::kGain) || a.fit.count(Group::kOffset)) {
    y << "channels:\n";
    const std::vector<std::string> strains = channels::all_strains(robot);
    for (size_t c = 0; c < strains.size(); ++c) {
      y << "  " << strains[c] << ": {";
      std::string sep;
      for (size_t k = 0; k < params.size(); ++k) {
        const Param& q = params[k];
        if (q.index != static_cast<int>(c) || (q.group != Group::kGain && q.group != Group::kOffset)) continue;
        const char* n = q.group == Group::kGain ? "gain" : "offset";
        y << sep << n << ": " << num(fitted[k]) << ", " << n << "_se: " << num(se[k]);
        sep = ", ";
      }
      y << "}\n";
    }
  }
  if (a.fit.count(Group::kEncoder)) {
    y << "joints:\n";
    for (size_t k = 0; k < params.size(); ++k)
      if (params[k].group == Group::kEncoder)
        y << "  " << params[k].name << ": {offset: " << num(fitted[k]) << ", se: " << num(se[k]) << "}\n";
  }
  if (!write_text(a.out, y.str())) {
    std::fprintf(stderr, "strainflow calibrate: cannot write %s: %s\n", a.out.c_str(), std::strerror(errno));
    return cli::kExitFailed;
  }
  std::printf("wrote %s\n", a.out.c_str());

  // The report's data, and its plot.
  std::string json_path = a.report_json;
  if (json_path.empty() && !a.plot.empty()) json_path = a.plot + ".json";
  if (!json_path.empty()) {
    std::ostringstream j;
    auto jnum = [](double v) { return std::isfinite(v) ? num(v) : std::string("null"); };
    j << "{\"fit\": \"" << a.fit_text << "\", \"calibration\": " << yaml_str(a.out)
      << ", \"rms_before_mm\": " << jnum(rms_before) << ", \"rms_after_mm\": " << jnum(rms_after)
      << ", \"rms_held_out_mm\": " << jnum(rms_cv) << ", \"rms_predicted_mm\": " << jnum(pred)
      << ", \"chi2_per_dof\": " << jnum(chi2) << ",\n \"poses\": [\n";
    for (size_t i = 0; i < report.size(); ++i) {
      const auto& r = report[i];
      j << "  {\"name\": " << yaml_str(r.name) << ", \"deflection_mm\": " << jnum(r.deflection_mm)
        << ", \"before_mm\": " << jnum(r.before_mm) << ", \"after_mm\": " << jnum(r.after_mm)
        << ", \"held_out_mm\": " << jnum(r.cv_mm) << "}" << (i + 1 < report.size() ? "," : "") << "\n";
    }
    j << " ],\n \"parameters\": [\n";
    for (size_t k = 0; k < params.size(); ++k) {
      const bool is_held =
          std::any_of(held.begin(), held.end(), [&](const Held& h) { return h.param == static_cast<int>(k); });
      j << "  {\"name\": " << yaml_str(param_label(params[k])) << ", \"group\": \""
        << calib::group_name(params[k].group) << "\", \"nominal\": " << jnum(params[k].nominal)
        << ", \"value\": " << jnum(fitted[k]) << ", \"se\": " << jnum(is_held ? kNaN : se[k])
        << ", \"held\": " << (is_held ? "true" : "false") << "}" << (k + 1 < params.size() ? "," : "") << "\n";
    }
    j << " ]}\n";
    if (!write_text(json_path, j.str())) {
      std::fprintf(stderr, "strainflow calibrate: cannot write %s\n", json_path.c_str());
      return cli::kExitFailed;
    }
    if (!a.plot.empty()) {
      if (run_plot(json_path, a.plot) != 0) return cli::kExitFailed;
      std::printf("wrote %s\n", a.plot.c_str());
    }
  }
  return cli::kExitCompleted;
}

}  // namespace sf
