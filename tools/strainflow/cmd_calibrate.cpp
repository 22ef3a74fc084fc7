// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate: corrections to the robot file's and the board's
// nominal data (gains, offsets, gage stations, torsion lever arms, encoder
// offsets) fitted to reference measurements of held poses, every parameter
// with its prior (the drawing's tolerance, or a zero recording), standard
// errors from the posterior, cross-validation, and a calibration file with
// its provenance. The command: its arguments, the fit's steps and the files
// it writes; calibrate_report.cpp the report, calibrate_fit.hpp the fit,
// calibrate_model.hpp the model.
#include "cmd_calibrate.hpp"

#include <strainflow/version.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cerrno>
#include <charconv>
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
#include <vector>

#include "calibrate_fit.hpp"
#include "calibrate_report.hpp"
#include "cli.hpp"
#include "core/src/files.hpp"
#include "core/src/value.hpp"
#include "model/src/calibration.hpp"
#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"

namespace fs = std::filesystem;

namespace sf {
namespace {

using calib::Args;
using calib::FitResult;
using calib::Group;
using calib::Inputs;
using calib::num;
using calib::Outcome;
using calib::Param;
using calib::Pose;
using calib::PoseReport;
using calib::Problem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void refuse(const std::string& why) { throw ConfigError(why); }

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

// --fit's groups.
bool parse_fit(const std::string& text, Args& a, std::string& err) {
  a.fit_text = text;
  a.fit.clear();
  const std::vector<std::string> names = {"gains", "offsets", "stations", "lever_arm", "encoders"};
  for (const auto& g : split_keep_empty(text, ',')) {
    const auto it = std::find(names.begin(), names.end(), g);
    if (it == names.end()) return err = "--fit: unknown group '" + g + "'" + did_you_mean(g, names), false;
    a.fit.insert(static_cast<Group>(it - names.begin()));
  }
  if (a.fit.empty()) return err = "--fit: name at least one of gains,offsets,stations,lever_arm,encoders", false;
  return true;
}

// --tolerance GROUP=SIGMA[,GROUP=SIGMA...]: each group's prior standard
// deviation, within what the group can be.
bool parse_tolerance(const std::string& text, Args& a, std::string& err) {
  struct Entry {
    const char* name;
    double* into;
    double most;
    const char* unit;
  };
  const Entry entries[] = {{"gains", &a.tol.gain, 0.5, ""},
                           {"offsets", &a.tol.offset, 0.01, " m/m"},
                           {"stations", &a.tol.station, 1, " m"},
                           {"lever_arm", &a.tol.lever_arm, 1, " m"},
                           {"encoders", &a.tol.encoder, 1, " rad"},
                           {"zero", &a.tol.zero_floor, 1e-3, " m/m"},
                           {"gage_factor", &a.tol.gage_factor, 0.5, ""},
                           {"zero_axial", &a.tol.zero_axial, 1e-3, " m/m"}};
  std::vector<std::string> names;
  for (const auto& e : entries) names.emplace_back(e.name);
  for (const auto& item : split_keep_empty(text, ',')) {
    const size_t eq = item.find('=');
    const std::string g = item.substr(0, eq);
    const auto it = std::find(names.begin(), names.end(), g);
    if (eq == std::string::npos || it == names.end())
      return err =
                 "--tolerance: expected GROUP=SIGMA with GROUP one of gains, offsets, stations, lever_arm, "
                 "encoders, zero, gage_factor, zero_axial; found '" +
                 item + "'" + (eq == std::string::npos ? "" : did_you_mean(g, names)),
             false;
    const Entry& e = entries[it - names.begin()];
    double v = 0;
    if (!parse_number(item.substr(eq + 1), v) || !(v > 0 && v <= e.most))
      return err = "--tolerance " + g + ": a standard deviation above 0 and at most " + num(e.most) + e.unit +
                   ", not '" + item.substr(eq + 1) + "'",
             false;
    *e.into = v;
  }
  return true;
}

bool parse_args(int argc, char** argv, Args& a, std::string& err) {
  for (int i = 2; i < argc; ++i) {
    const std::string o = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) return err = o + " needs a value", false;
      out = argv[++i];
      return true;
    };
    std::string v;
    if (o == "--robot") {
      if (!value(a.robot)) return false;
    } else if (o == "--recording") {
      if (!value(a.recording)) return false;
    } else if (o == "--references") {
      if (!value(a.references)) return false;
    } else if (o == "--zero") {
      if (!value(a.zero)) return false;
    } else if (o == "--shunt") {
      if (!value(a.shunt)) return false;
    } else if (o == "--shunt-strain") {
      if (!value(v)) return false;
      if (!parse_number(v, a.shunt_strain) || a.shunt_strain == 0 || std::abs(a.shunt_strain) > 0.01)
        return err = "--shunt-strain: the strain the shunt stands for, m/m, nonzero and within +-0.01, not '" + v + "'",
               false;
    } else if (o == "--out") {
      if (!value(a.out)) return false;
    } else if (o == "--report-json") {
      if (!value(a.report_json)) return false;
    } else if (o == "--plot") {
      if (!value(a.plot)) return false;
    } else if (o == "--quiet") {
      a.quiet = true;
    } else if (o == "--chain") {
      if (!value(v)) return false;
      if (v != "exact" && v != "superposition") return err = "--chain: exact or superposition, not '" + v + "'", false;
      a.exact = v == "exact";
    } else if (o == "--fit") {
      if (!value(v) || !parse_fit(v, a, err)) return false;
    } else if (o == "--tolerance") {
      if (!value(v) || !parse_tolerance(v, a, err)) return false;
    } else if (o == "--cross-validate") {
      if (!value(v)) return false;
      const auto r = std::from_chars(v.data(), v.data() + v.size(), a.folds);
      if (v.empty() || r.ec != std::errc() || r.ptr != v.data() + v.size() || a.folds < 2 || a.folds > 10000)
        return err = "--cross-validate: a number of folds from 2 to 10000, not '" + v + "'", false;
    } else {
      return err = cli::unknown_option("calibrate", o), false;
    }
  }
  if (a.robot.empty() || a.recording.empty() || a.references.empty())
    return err = "--robot, --recording and --references are required", false;
  if (!a.shunt.empty() && (a.zero.empty() || std::isnan(a.shunt_strain)))
    return err = "--shunt needs --zero (the same pose with the shunt off) and --shunt-strain (what it stands for)",
           false;
  if (a.shunt.empty() && !std::isnan(a.shunt_strain)) return err = "--shunt-strain without --shunt", false;
  return true;
}

// Where it writes, checked before the fit: never an input or another
// output (by any name), nor a FIFO, a folder or in no folder. An empty
// answer: all clear.
std::string output_problem(const Args& a) {
  const std::vector<FileUse> files = {
      {"--robot", a.robot, false},
      {"--recording", a.recording, false},
      {"--references", a.references, false, 64u << 20},  // (10000 poses at most: a few MB)
      {"--zero", a.zero, false},
      {"--shunt", a.shunt, false},
      {"--out", a.out, true},
      {"--report-json", a.report_json, true},
      {"--plot", a.plot, true},
      {"--plot's data (--plot + .json)", a.report_json.empty() && !a.plot.empty() ? a.plot + ".json" : "", true}};
  if (std::string why = file_refusal(files); !why.empty()) return why;
  for (const auto& [flag, path, output, max_bytes] : files)
    if (!path.empty() && output && !fs::is_directory(fs::absolute(path).parent_path()))
      return flag + ": '" + path + "' is in a folder that does not exist";
  return "";
}

Inputs load_inputs(const Args& a) {
  Inputs in;
  in.abi = std::make_shared<const RobotAbi>(load_robot_model(a.robot, &in.robot_text), a.robot);
  in.robot = in.abi->robot();
  for (const sf_flexible_link* f : flexible_links(in.robot))
    if (f->geometry.n_sets != 3)
      refuse(a.robot + ": flexible." + f->link + ": " + std::to_string(f->geometry.n_sets) +
             " gage sets; calibrate fits the lagrange estimator, which takes 3 per link");
  in.poses = calib::read_calibration_poses(a.references, a.recording, in.robot, a.quiet);
  in.params = calib::make_params(in.robot, a.fit, a.tol);
  // A group the arm has nothing of (gains on a rigid arm, encoders on one
  // whose joints are all fixed) is refused, not fitted as an empty problem.
  for (const Group g : a.fit)
    if (std::none_of(in.params.begin(), in.params.end(), [g](const calib::Param& q) { return q.group == g; }))
      refuse("--fit " + std::string(calib::group_name(g)) + ": robot '" + in.robot.name + "' (" + a.robot + ") has " +
             (g == Group::kEncoder ? "no moving joint, so no encoder" : "no flexible link, so nothing of that kind") +
             " to fit; fit " +
             (g == Group::kEncoder ? "the gages' groups (gains, offsets, stations, lever_arm)" : "encoders") +
             " or nothing");
  if (!a.zero.empty()) {
    if (!a.fit.count(Group::kOffset))
      refuse("--zero " + a.zero + ": a zero recording gives the offsets; --fit " + a.fit_text + " has none");
    const calib::Zero zero = calib::read_zero(a.zero, in.robot, a.quiet, "zero");
    calib::apply_zero(in.params, zero, a.tol.zero_floor, a.tol.zero_axial, in.robot);
    in.zero_sha = sha256_file(a.zero);
    if (!a.shunt.empty()) {
      if (!a.fit.count(Group::kGain))
        refuse("--shunt " + a.shunt + ": a shunt calibration gives the gains; --fit " + a.fit_text + " has none");
      calib::apply_shunt(in.params, zero, calib::read_zero(a.shunt, in.robot, a.quiet, "shunt"), a.shunt_strain,
                         a.tol.gage_factor, channels::all_strains(in.robot));
      in.shunt_sha = sha256_file(a.shunt);
    }
  }
  in.rec_sha = sha256_file(a.recording);
  in.ref_sha = sha256_file(a.references);
  in.strain_ref.assign(channels::all_strains(in.robot).size(), false);
  for (const auto& ps : in.poses)
    for (size_t c = 0; c < ps.ref_strain.size(); ++c)
      in.strain_ref[c] = in.strain_ref[c] || !std::isnan(ps.ref_strain[c]);
  return in;
}

// Enough poses: three (every parameter has its prior, so fewer
// measurements than parameters still make a fit; cross-validation needs
// two poses to fit and one to hold out), and no more folds than poses. An
// empty answer, or why not.
std::string pose_shortage(const Args& a, const Problem& p) {
  const size_t n = p.poses->size();
  if (n < 3)
    return "--fit " + a.fit_text + ": calibrate needs at least 3 poses (two to fit and one to hold out); " +
           a.references + " has " + std::to_string(n);
  if (a.folds > n)
    return "--cross-validate " + std::to_string(a.folds) + ": more folds than the " + std::to_string(n) + " poses of " +
           a.references;
  return "";
}

// A failed solve: the free parameter that ran furthest, in its own scale,
// is where to look.
std::string solver_failure(const Problem& p, const FitResult& fit) {
  const std::vector<double> at = p.values(fit.z);
  const size_t nfree = p.free.size();
  size_t worst = nfree;
  double far = -1;
  for (size_t k = 0; k < nfree; ++k) {
    const Param& q = p.all[p.free[k]];
    const double d = std::isfinite(at[p.free[k]]) ? std::abs(at[p.free[k]] - q.nominal) / q.scale : INFINITY;
    if (d > far) far = d, worst = k;
  }
  std::string which = "no parameter was free";
  if (worst < nfree) {
    const Param& q = p.all[p.free[worst]];
    which = "the parameter furthest from its nominal value is " + q.name + " (" + q.unit +
            "): " + (std::isfinite(at[p.free[worst]]) ? num(at[p.free[worst]]) : std::string("not finite")) +
            " against " + num(q.nominal);
  }
  return "the solver failed (status " + std::to_string(fit.status) + ", cost " + num(fit.cost) + "); " + which +
         ": check the references and poses that move it, or leave it out of --fit";
}

// Cross-validation: the poses in K folds (pose i in fold i mod K; K 0:
// each pose its own), each fold predicted by a fit without it.
void cross_validate(const Problem& p, Outcome& o, size_t folds) {
  const std::vector<Pose>& poses = *p.poses;
  const size_t n = poses.size(), k_folds = folds ? folds : n;
  std::vector<std::vector<double>> cv(n);
  for (size_t f = 0; f < k_folds; ++f) {
    Problem q = p;
    q.use.clear();
    for (size_t i = 0; i < n; ++i)
      if (i % k_folds != f) q.use.push_back(static_cast<int>(i));
    const std::vector<double> v = q.values(calib::solve(q, o.fit.z).z);
    for (size_t i = f; i < n; i += k_folds) cv[i] = v;
  }
  double sb = 0, sa = 0, sc = 0;
  int npos = 0;
  for (size_t i = 0; i < n; ++i) {
    const calib::Prediction before = p.model->predict(poses[i], p.all, p.base);
    const calib::Prediction after = p.model->predict(poses[i], p.all, o.fitted);
    const calib::Prediction held = p.model->predict(poses[i], p.all, cv[i]);
    PoseReport r{poses[i].name,
                 calib::Model::eecp_error(poses[i], before) * 1e3,
                 calib::Model::eecp_error(poses[i], after) * 1e3,
                 calib::Model::eecp_error(poses[i], held) * 1e3,
                 kNaN,
                 poses[i].payload};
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
      ++npos;
      if (r.cv_mm > o.worst_cv_mm) o.worst_cv_mm = r.cv_mm;
      if (r.deflection_mm > 0) o.worst_cv_frac = std::max(o.worst_cv_frac, r.cv_mm / r.deflection_mm);
    }
    o.report.push_back(r);
  }
  if (npos) o.rms_before = std::sqrt(sb / npos), o.rms_after = std::sqrt(sa / npos), o.rms_cv = std::sqrt(sc / npos);
}

// What the stated uncertainty predicts for a held-out pose's error: the
// reference's own (3 coordinates) plus the fit's, from the covariance.
double predicted_error(const Problem& p, const Outcome& o) {
  double pred = 0;
  int npos = 0;
  for (size_t u = 0; u < p.use.size(); ++u) {
    const size_t i = static_cast<size_t>(p.use[u]);
    if (std::isnan(o.report[i].before_mm)) continue;
    const double s = (*p.poses)[i].sigma_m;
    pred += 3 * s * s + (o.jp[u] * o.cov * o.jp[u].transpose()).trace();
    ++npos;
  }
  return npos ? std::sqrt(pred / npos) * 1e3 : 0.0;
}

// A prior the poses contradict: a parameter fitted further than 5 of its
// prior's standard deviations from it (an offset a zero recording does not
// allow, a station off the drawing by more than its tolerance can be). An
// empty answer: none.
std::string prior_conflict(const Problem& p, const Outcome& o) {
  const Eigen::VectorXd pulls = p.prior_rows() * o.fit.z - p.at_prior();  // each prior's residual
  for (size_t f = 0; f < p.free.size(); ++f) {
    const int k = p.free[f];
    const Param& q = p.all[k];
    const double pull = pulls[static_cast<Eigen::Index>(f)];
    if (std::abs(pull) <= 5) continue;
    char b[480];
    std::snprintf(b, sizeof b,
                  "the poses pull %s to %.6g %s, %.1f standard deviations from its prior %.6g +- %.3g (%s): the "
                  "references and that prior disagree; check both (a pose's range, a unit, the zero pose), or widen "
                  "it with --tolerance",
                  calib::param_label(q).c_str(), o.fitted[k], q.unit, pull, o.fitted[k] - pull * q.sigma, q.sigma,
                  q.source);
    return b;
  }
  return "";
}

// The fit from every parameter's prior, its standard errors, residuals and
// predictions. Empty error: done.
std::string fit_all(Problem& p, Outcome& o, const Args& a) {
  const auto nfree = static_cast<Eigen::Index>(p.free.size());
  o.fit = calib::solve(p, p.at_prior());
  if (o.fit.status < 0 || !std::isfinite(o.fit.cost)) return solver_failure(p, o.fit);
  o.fitted = p.values(o.fit.z);
  const Eigen::MatrixXd j = calib::jacobian(p, o.fit.z);
  o.cov = calib::covariance(j);
  o.se.assign(p.all.size(), 0.0);
  for (Eigen::Index k = 0; k < nfree; ++k) o.se[p.free[k]] = std::sqrt(o.cov(k, k)) * p.all[p.free[k]].scale;
  o.open = calib::uninformed(p, o.cov, j);
  const double dof = static_cast<double>(o.fit.m) - static_cast<double>(nfree);
  if (dof > 0) o.chi2 = o.fit.cost / dof;
  if (std::string why = prior_conflict(p, o); !why.empty()) return why;
  o.jp = calib::eecp_jacobians(p, o.fitted);
  for (int i : p.use) o.deflection_m.push_back(p.model->predict((*p.poses)[i], p.all, o.fitted).defl.norm());
  cross_validate(p, o, a.folds);
  o.predicted = predicted_error(p, o);
  o.spread = calib::predicted_spread(o, o.cov);
  // What the steps not taken would add: the same fit with their priors.
  const bool zero = a.zero.empty() && a.fit.count(Group::kOffset), shunt = a.shunt.empty() && a.fit.count(Group::kGain);
  auto with = [&](bool offsets, bool gains) {
    std::vector<double> sigma(p.all.size(), kNaN);
    for (size_t k = 0; k < p.all.size(); ++k) {
      if (offsets && p.all[k].group == Group::kOffset) sigma[k] = a.tol.zero_floor;
      if (gains && p.all[k].group == Group::kGain) sigma[k] = a.tol.gage_factor;
    }
    return calib::predicted_spread(o, calib::covariance_with(p, j, sigma));
  };
  if (zero) o.with_zero = with(true, false);
  if (shunt) o.with_shunt = with(false, true);
  if (zero && shunt) o.with_both = with(true, true);
  return "";
}

// The calibration file, then the report's data and its plot.
int write_outputs(const Args& a, const Inputs& in, const Outcome& o) {
  std::string text;
  try {
    text = calibration_yaml(a, in, o);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr,
                 "strainflow calibrate: the fit is not a calibration strainflow can apply, %s not written: %s\n",
                 a.out.c_str(), e.what());
    return cli::kExitFailed;
  }
  if (!write_text(a.out, text)) {
    std::fprintf(stderr, "strainflow calibrate: cannot write %s: %s\n", a.out.c_str(), std::strerror(errno));
    return cli::kExitFailed;
  }
  std::printf("wrote %s\n", a.out.c_str());
  std::string json_path = a.report_json;
  if (json_path.empty() && !a.plot.empty()) json_path = a.plot + ".json";
  if (json_path.empty()) return cli::kExitCompleted;
  if (!write_text(json_path, report_json(a, in.params, o))) {
    std::fprintf(stderr, "strainflow calibrate: cannot write %s\n", json_path.c_str());
    return cli::kExitFailed;
  }
  if (!a.plot.empty()) {
    if (run_plot(json_path, a.plot) != 0) return cli::kExitFailed;
    std::printf("wrote %s\n", a.plot.c_str());
  }
  return cli::kExitCompleted;
}

}  // namespace

int cmd_calibrate(int argc, char** argv) {
  Args a;
  std::string err;
  if (!parse_args(argc, argv, a, err)) return cli::usage_error("calibrate", err);
  Inputs in;
  try {
    if (const std::string why = output_problem(a); !why.empty()) refuse(why);
    in = load_inputs(a);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow calibrate: %s\n", e.what());
    return cli::kExitUsage;
  }
  const calib::Model model(in.robot, a.exact);
  Problem p{&model, &in.poses, in.params, {}, {}, {}};
  for (const auto& q : in.params) p.base.push_back(q.nominal);
  for (size_t k = 0; k < in.params.size(); ++k) p.free.push_back(static_cast<int>(k));
  for (size_t i = 0; i < in.poses.size(); ++i) p.use.push_back(static_cast<int>(i));
  if (const std::string why = pose_shortage(a, p); !why.empty()) {
    std::fprintf(stderr, "strainflow calibrate: %s\n", why.c_str());
    return cli::kExitUsage;
  }
  Outcome o;
  if (const std::string why = fit_all(p, o, a); !why.empty()) {
    std::fprintf(stderr, "strainflow calibrate: %s\n", why.c_str());
    return cli::kExitFailed;
  }
  print_report(a, p, o, in);
  return write_outputs(a, in, o);
}

}  // namespace sf
