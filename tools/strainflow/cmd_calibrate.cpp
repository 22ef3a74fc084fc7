// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate: corrections to the robot file's and the board's
// nominal data (gains, offsets, gage stations, torsion lever arms, encoder
// offsets) fitted to reference measurements of held poses, with what the
// poses cannot determine named and held, standard errors,
// leave-one-pose-out cross-validation, and a calibration file with its
// provenance. The command: its arguments, the report and the files it
// writes; calibrate_fit.hpp has the fit, calibrate_model.hpp the model.
#include "cmd_calibrate.hpp"

#include <strainflow/version.h>
#include <sys/wait.h>
#include <unistd.h>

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
#include <vector>

#include "calibrate_fit.hpp"
#include "calibration.hpp"
#include "cli.hpp"
#include "files.hpp"
#include "robot.hpp"
#include "robot_abi.hpp"
#include "value.hpp"

namespace fs = std::filesystem;

namespace sf {
namespace {

using calib::FitResult;
using calib::Group;
using calib::Held;
using calib::Param;
using calib::Pose;
using calib::Problem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Args {
  std::string robot, recording, references, out = "calibration.yaml", report_json, plot;
  std::set<Group> fit = {Group::kGain, Group::kOffset};
  std::string fit_text = "gains,offsets";
  bool exact = true, quiet = false;
};

[[noreturn]] void refuse(const std::string& why) { throw ConfigError(why); }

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

// Where it writes, checked before the fit: never an input or another
// output (by any name), nor a FIFO, a folder or in no folder. An empty
// answer: all clear.
std::string output_problem(const Args& a) {
  const std::vector<FileUse> files = {
      {"--robot", a.robot, false},
      {"--recording", a.recording, false},
      {"--references", a.references, false},
      {"--out", a.out, true},
      {"--report-json", a.report_json, true},
      {"--plot", a.plot, true},
      {"--plot's data (--plot + .json)", a.report_json.empty() && !a.plot.empty() ? a.plot + ".json" : "", true}};
  if (std::string why = output_refusal(files); !why.empty()) return why;
  for (const auto& [flag, path, output] : files)
    if (!path.empty() && output && !fs::is_directory(fs::absolute(path).parent_path()))
      return flag + ": '" + path + "' is in a folder that does not exist";
  return "";
}

// The inputs as they were read: the fit's, and the provenance's.
struct Inputs {
  std::shared_ptr<const RobotAbi> abi;  // owns what `robot` points into
  sf_robot robot{};
  std::string robot_text, rec_sha, ref_sha;
  std::vector<Pose> poses;
  std::vector<Param> params;
  std::vector<bool> strain_ref;  // by strain channel: a pose gives a reference strain for it
};

Inputs load_inputs(const Args& a) {
  Inputs in;
  in.abi = std::make_shared<const RobotAbi>(load_robot_model(a.robot, &in.robot_text), a.robot);
  in.robot = in.abi->robot();
  for (const sf_flexible_link* f : flexible_links(in.robot))
    if (f->geometry.n_sets != 3)
      refuse(a.robot + ": flexible." + f->link + ": " + std::to_string(f->geometry.n_sets) +
             " gage sets; calibrate fits the lagrange estimator, which takes 3 per link");
  in.poses = calib::read_calibration_poses(a.references, a.recording, in.robot, a.quiet);
  in.params = calib::make_params(in.robot, a.fit);
  in.rec_sha = sha256_file(a.recording);
  in.ref_sha = sha256_file(a.references);
  in.strain_ref.assign(channels::all_strains(in.robot).size(), false);
  for (const auto& ps : in.poses)
    for (size_t c = 0; c < ps.ref_strain.size(); ++c)
      in.strain_ref[c] = in.strain_ref[c] || !std::isnan(ps.ref_strain[c]);
  return in;
}

// Enough poses for the parameters chosen (each pose gives m measurements):
// an empty answer, or why not.
std::string pose_shortage(const Args& a, const Problem& p) {
  const size_t m = p.count(), n = p.poses->size();
  const double per_pose = static_cast<double>(m) / static_cast<double>(n);
  const size_t need =
      std::max<size_t>(3, static_cast<size_t>(std::ceil((static_cast<double>(p.all.size()) + 1) / per_pose)));
  if (n >= need) return "";
  char b[400];
  std::snprintf(b, sizeof b,
                "--fit %s: %zu parameters need at least %zu poses (each of these gives %.0f measurements; leaving one "
                "out for cross-validation needs 3 or more); %s has %zu",
                a.fit_text.c_str(), p.all.size(), need, per_pose, a.references.c_str(), n);
  return b;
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

// The fit and what it says of itself.
struct Outcome {
  std::vector<Held> held;
  FitResult fit;
  std::vector<double> fitted, se;  // by parameter; se 0 where held
  Eigen::MatrixXd cov;             // of the free parameters, in z
  double chi2 = kNaN;
  std::vector<PoseReport> report;
  double rms_before = kNaN, rms_after = kNaN, rms_cv = kNaN, predicted = 0;
};

// Leave one pose out: fit without it, predict it.
void cross_validate(const Problem& p, Outcome& o) {
  const std::vector<Pose>& poses = *p.poses;
  double sb = 0, sa = 0, sc = 0;
  int npos = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    Problem q = p;
    q.use.erase(q.use.begin() + static_cast<long>(i));
    const FitResult loo = calib::solve(q, o.fit.z);
    const calib::Prediction before = p.model->predict(poses[i], p.all, p.base);
    const calib::Prediction after = p.model->predict(poses[i], p.all, o.fitted);
    const calib::Prediction cv = p.model->predict(poses[i], p.all, q.values(loo.z));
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
      ++npos;
    }
    o.report.push_back(r);
  }
  if (npos) o.rms_before = std::sqrt(sb / npos), o.rms_after = std::sqrt(sa / npos), o.rms_cv = std::sqrt(sc / npos);
}

// What the stated uncertainty predicts for a held-out pose's error: the
// reference's own (3 coordinates) plus the fit's, from the covariance.
double predicted_error(const Problem& p, const Outcome& o) {
  const std::vector<Pose>& poses = *p.poses;
  const size_t nfree = p.free.size();
  double pred = 0;
  int npos = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (std::isnan(o.report[i].before_mm)) continue;
    Eigen::MatrixXd jp(3, static_cast<Eigen::Index>(nfree));
    for (size_t k = 0; k < nfree; ++k) {
      std::vector<double> vp = o.fitted, vm = o.fitted;
      const Param& q = p.all[p.free[k]];
      vp[p.free[k]] += q.scale * 1e-3;
      vm[p.free[k]] -= q.scale * 1e-3;
      const calib::Prediction yp = p.model->predict(poses[i], p.all, vp), ym = p.model->predict(poses[i], p.all, vm);
      const bool by_pos = !std::isnan(poses[i].pos[0]);
      const Eigen::Vector3d dv = by_pos ? Eigen::Vector3d(yp.pos - ym.pos) : Eigen::Vector3d(yp.defl - ym.defl);
      jp.col(static_cast<Eigen::Index>(k)) = dv / 2e-3;
    }
    const double fit_var = nfree ? (jp * o.cov * jp.transpose()).trace() : 0.0;
    pred += 3 * poses[i].sigma_m * poses[i].sigma_m + fit_var;
    ++npos;
  }
  return npos ? std::sqrt(pred / npos) * 1e3 : 0.0;
}

// The fit of the free parameters from their nominal values, its standard
// errors and residuals. Empty error: done.
std::string fit_all(Problem& p, Outcome& o, const std::string& fit_text) {
  o.held = calib::select_free(p);
  const size_t nfree = p.free.size();
  if (nfree == 0)
    std::fprintf(stderr, "strainflow calibrate: the poses determine none of the parameters of --fit %s\n",
                 fit_text.c_str());
  o.fit = calib::solve(p, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(nfree)));
  if (o.fit.status < 0 || !std::isfinite(o.fit.cost)) return solver_failure(p, o.fit);
  o.fitted = p.values(o.fit.z);
  if (nfree) o.cov = calib::covariance(calib::jacobian(p, o.fit.z));
  o.se.assign(p.all.size(), 0.0);
  for (size_t k = 0; k < nfree; ++k)
    o.se[p.free[k]] =
        std::sqrt(o.cov(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k))) * p.all[p.free[k]].scale;
  const double dof = static_cast<double>(o.fit.m) - static_cast<double>(nfree);
  if (dof > 0) o.chi2 = o.fit.cost / dof;
  cross_validate(p, o);
  o.predicted = predicted_error(p, o);
  return "";
}

// A held parameter and what would determine it: its effect, the EECP's
// change for a change of its limit, at each pose.
void print_held(const Problem& p, const Outcome& o, const Inputs& in, const Held& h) {
  const Param& q = p.all[h.param];
  char se_text[96];
  if (h.se > 100 * q.limit)
    std::snprintf(se_text, sizeof se_text, "standard error over 100 times the %g %s allowed", q.limit, q.unit);
  else
    std::snprintf(se_text, sizeof se_text, "standard error %.3g %s, more than %g", h.se, q.unit, q.limit);
  std::printf("held at nominal: %s: the poses do not determine it (%s)%s\n", calib::param_label(q).c_str(), se_text,
              h.with.empty() ? "" : ("; confounded with " + h.with).c_str());
  double effect = 0, sigma = 0;
  for (const auto& ps : in.poses) {
    std::vector<double> vp = o.fitted, vm = o.fitted;
    vp[h.param] += q.limit / 2;
    vm[h.param] -= q.limit / 2;
    const calib::Prediction yp = p.model->predict(ps, p.all, vp), ym = p.model->predict(ps, p.all, vm);
    effect = std::max(effect, (yp.pos - ym.pos).norm() * 1e3);
    if (!std::isnan(ps.sigma_m)) sigma = std::max(sigma, ps.sigma_m * 1e3);
  }
  const bool gage = q.group == Group::kGain || q.group == Group::kOffset;
  std::printf("  to determine it: %s\n",
              calib::advice(q, gage && in.strain_ref[static_cast<size_t>(q.index)], effect, sigma, h.with).c_str());
}

void print_report(const Args& a, const Problem& p, const Outcome& o, const Inputs& in) {
  std::printf("strainflow calibrate: --fit %s, %zu poses, %zu measurements, %zu parameters fitted, %zu held\n",
              a.fit_text.c_str(), in.poses.size(), o.fit.m, p.free.size(), o.held.size());
  std::printf("%-14s %12s %12s %12s %12s %9s %9s\n", "pose", "deflection", "before mm", "after mm", "held-out mm",
              "before %", "after %");
  for (const auto& r : o.report)
    std::printf("%-14s %12.3f %12.4f %12.4f %12.4f %9.3f %9.3f\n", r.name.c_str(), r.deflection_mm, r.before_mm,
                r.after_mm, r.cv_mm, 100 * r.before_mm / r.deflection_mm, 100 * r.after_mm / r.deflection_mm);
  std::printf(
      "EECP error RMS: before %.4f mm, after %.4f mm, leave-one-pose-out %.4f mm (the stated uncertainty "
      "and the fit's covariance predict %.4f mm); chi2/dof %.3f; %d solver iterations\n",
      o.rms_before, o.rms_after, o.rms_cv, o.predicted, o.chi2, o.fit.iterations);
  for (const auto& h : o.held) print_held(p, o, in, h);
  if (a.quiet) return;
  for (int k : p.free) {
    const Param& q = p.all[k];
    if (q.group == Group::kGain || q.group == Group::kOffset) continue;
    std::printf("fitted: %-28s %.6g %s +- %.2g (nominal %.6g)\n", calib::param_label(q).c_str(), o.fitted[k], q.unit,
                o.se[k], q.nominal);
  }
}

// The calibration file: provenance, what was held, each link's fitted
// stations and lever arm, each strain channel's gain and offset, each
// encoder's offset (model/src/calibration.hpp writes it).
std::string calibration_yaml(const Args& a, const Inputs& in, const Outcome& o) {
  const std::vector<Param>& params = in.params;
  CalibrationFile c;
  c.created = now_utc();
  c.tool = std::string("strainflow ") + STRAINFLOW_VERSION_STRING + " calibrate";
  c.robot_file = fs::absolute(a.robot).string();
  c.robot_sha256 = sha256_hex(in.robot_text);
  c.recording = {fs::absolute(a.recording).string(), in.rec_sha};
  c.references = {fs::absolute(a.references).string(), in.ref_sha};
  for (const auto& f : split_keep_empty(a.fit_text, ',')) c.fit.push_back(f);
  c.estimator = "lagrange";
  c.chain = a.exact ? "exact" : "superposition";
  c.residuals = {{"poses", static_cast<double>(in.poses.size())},
                 {"eecp_rms_mm_before", o.rms_before},
                 {"eecp_rms_mm_after", o.rms_after},
                 {"eecp_rms_mm_held_out", o.rms_cv},
                 {"eecp_rms_mm_predicted", o.predicted},
                 {"chi2_per_dof", o.chi2}};
  for (const auto& h : o.held) c.held.push_back({calib::param_label(params[h.param]), h.se});
  for (int l = 0; l < channels::flexible_count(in.robot); ++l) {
    CalibrationFile::Link g;
    g.link = sf_robot_flexible(&in.robot, static_cast<uint32_t>(l))->link;
    for (size_t k = 0; k < params.size(); ++k) {
      const Param& q = params[k];
      if (q.group == Group::kStation && q.index / SF_MAX_GAGE_SETS == l) {
        g.gage_sets.push_back(o.fitted[k]);
        g.gage_sets_se.push_back(o.se[k]);
      }
      if (q.group == Group::kLeverArm && q.index == l) {
        g.torsion_depth = o.fitted[k];
        g.torsion_depth_se = o.se[k];
      }
    }
    if (!g.gage_sets.empty() || g.torsion_depth) c.geometry.push_back(std::move(g));
  }
  if (a.fit.count(Group::kGain) || a.fit.count(Group::kOffset)) {
    const std::vector<std::string> strains = channels::all_strains(in.robot);
    for (size_t ch = 0; ch < strains.size(); ++ch) {
      CalibrationFile::Channel e;
      e.name = strains[ch];
      for (size_t k = 0; k < params.size(); ++k) {
        const Param& q = params[k];
        if (q.index != static_cast<int>(ch)) continue;
        if (q.group == Group::kGain) e.gain = o.fitted[k], e.gain_se = o.se[k];
        if (q.group == Group::kOffset) e.offset = o.fitted[k], e.offset_se = o.se[k];
      }
      c.channels.push_back(std::move(e));
    }
  }
  if (a.fit.count(Group::kEncoder))
    for (size_t k = 0; k < params.size(); ++k)
      if (params[k].group == Group::kEncoder) c.joints.push_back({params[k].name, "", o.fitted[k], o.se[k]});
  return write_calibration(c);
}

// The report's data (--report-json, and what --plot draws).
std::string report_json(const Args& a, const std::vector<Param>& params, const Outcome& o) {
  std::ostringstream j;
  auto jnum = [](double v) { return std::isfinite(v) ? num(v) : std::string("null"); };
  j << "{\"fit\": \"" << a.fit_text << "\", \"calibration\": " << yaml_str(a.out)
    << ", \"rms_before_mm\": " << jnum(o.rms_before) << ", \"rms_after_mm\": " << jnum(o.rms_after)
    << ", \"rms_held_out_mm\": " << jnum(o.rms_cv) << ", \"rms_predicted_mm\": " << jnum(o.predicted)
    << ", \"chi2_per_dof\": " << jnum(o.chi2) << ",\n \"poses\": [\n";
  for (size_t i = 0; i < o.report.size(); ++i) {
    const auto& r = o.report[i];
    j << "  {\"name\": " << yaml_str(r.name) << ", \"deflection_mm\": " << jnum(r.deflection_mm)
      << ", \"before_mm\": " << jnum(r.before_mm) << ", \"after_mm\": " << jnum(r.after_mm)
      << ", \"held_out_mm\": " << jnum(r.cv_mm) << "}" << (i + 1 < o.report.size() ? "," : "") << "\n";
  }
  j << " ],\n \"parameters\": [\n";
  for (size_t k = 0; k < params.size(); ++k) {
    const bool is_held =
        std::any_of(o.held.begin(), o.held.end(), [&](const Held& h) { return h.param == static_cast<int>(k); });
    j << "  {\"name\": " << yaml_str(calib::param_label(params[k])) << ", \"group\": \""
      << calib::group_name(params[k].group) << "\", \"nominal\": " << jnum(params[k].nominal)
      << ", \"value\": " << jnum(o.fitted[k]) << ", \"se\": " << jnum(is_held ? kNaN : o.se[k])
      << ", \"held\": " << (is_held ? "true" : "false") << "}" << (k + 1 < params.size() ? "," : "") << "\n";
  }
  j << " ]}\n";
  return j.str();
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
  if (const std::string why = fit_all(p, o, a.fit_text); !why.empty()) {
    std::fprintf(stderr, "strainflow calibrate: %s\n", why.c_str());
    return cli::kExitFailed;
  }
  print_report(a, p, o, in);
  return write_outputs(a, in, o);
}

}  // namespace sf
