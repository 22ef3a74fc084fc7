// SPDX-License-Identifier: Apache-2.0
// strainflow calibrate's report: the table of poses, the predictions and
// their spread, the parameters the poses leave near their priors and what
// would determine them, the calibration file and the report's JSON.
#include "calibrate_report.hpp"

#include <strainflow/version.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/src/files.hpp"
#include "core/src/value.hpp"
#include "model/src/calibration.hpp"
#include "model/src/robot.hpp"

namespace fs = std::filesystem;

namespace sf::calib {
namespace {

constexpr int kDraws = 2000;

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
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

bool is_open(const Outcome& o, size_t k) {
  return std::any_of(o.open.begin(), o.open.end(), [&](const Uninformed& h) { return h.param == static_cast<int>(k); });
}

// A parameter the poses leave near its prior, and what would determine
// it: its effect, the EECP's change for one prior standard deviation, at
// each pose.
void print_open(const Problem& p, const Outcome& o, const Inputs& in, const Uninformed& h) {
  const Param& q = p.all[h.param];
  std::printf("  %s: the poses narrow its +-%.3g %s (%s) only to +-%.3g%s\n", param_label(q).c_str(), q.sigma, q.unit,
              q.source, h.se, h.with.empty() ? "" : ("; confounded with " + h.with).c_str());
  double effect = 0, sigma = 0;
  for (const auto& ps : in.poses) {
    std::vector<double> vp = o.fitted, vm = o.fitted;
    vp[h.param] += q.sigma / 2;
    vm[h.param] -= q.sigma / 2;
    const Prediction yp = p.model->predict(ps, p.all, vp), ym = p.model->predict(ps, p.all, vm);
    effect = std::max(effect, (yp.pos - ym.pos).norm() * 1e3);
    if (!std::isnan(ps.sigma_m)) sigma = std::max(sigma, ps.sigma_m * 1e3);
  }
  const bool gage = q.group == Group::kGain || q.group == Group::kOffset;
  std::printf("    to determine it: %s\n",
              advice(q, gage && in.strain_ref[static_cast<size_t>(q.index)], effect, sigma, h.with).c_str());
}

// The gages' gains and offsets the poses leave near their priors, a line
// for each group; every other parameter with its own advice.
void print_open_all(const Args& a, const Problem& p, const Outcome& o, const Inputs& in) {
  if (o.open.empty()) return;
  std::printf("near their priors (the poses narrow each by less than a tenth):\n");
  for (const Group g : {Group::kGain, Group::kOffset}) {
    std::string names;
    const Param* any = nullptr;
    int n = 0;
    for (const auto& h : o.open)
      if (p.all[h.param].group == g) {
        any = &p.all[h.param];
        names += (n++ ? ", " : "") + any->name;
      }
    if (!any) continue;
    const bool gain = g == Group::kGain;
    const bool step = gain ? !a.shunt.empty() : !a.zero.empty();
    std::printf("  %d %s (prior +-%.3g%s, %s): %s\n", n, group_name(g), any->sigma, gain ? "" : " m/m", any->source,
                names.c_str());
    std::printf(
        "    to determine them%s: %sa reference strain for each (a column named for the channel in the "
        "references) at poses that strain it by different amounts\n",
        step ? " better" : "",
        step ? "" : (gain ? "a shunt calibration (--shunt), or " : "a zero recording (--zero), or "));
  }
  for (const auto& h : o.open)
    if (p.all[h.param].group != Group::kGain && p.all[h.param].group != Group::kOffset) print_open(p, o, in, h);
}

}  // namespace

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

Spread predicted_spread(const Outcome& o, const Eigen::MatrixXd& cov) {
  Spread s;
  if (cov.rows() == 0 || o.jp.empty()) return s;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov);
  const Eigen::MatrixXd l = es.eigenvectors() * es.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal();
  std::mt19937_64 rng(20261221);
  std::normal_distribution<double> normal;
  // The poses deflected at least a quarter of the most (a % of a small
  // deflection says little).
  const double least = 0.25 * *std::max_element(o.deflection_m.begin(), o.deflection_m.end());
  std::vector<double> worst(kDraws, 0.0);
  Eigen::VectorXd g(cov.rows());
  for (double& w : worst) {
    for (Eigen::Index k = 0; k < g.size(); ++k) g[k] = normal(rng);
    const Eigen::VectorXd d = l * g;
    for (size_t i = 0; i < o.jp.size(); ++i)
      if (o.deflection_m[i] >= least && o.deflection_m[i] > 0)
        w = std::max(w, (o.jp[i] * d).norm() / o.deflection_m[i]);
  }
  std::sort(worst.begin(), worst.end());
  s.median = worst[kDraws / 2];
  s.p90 = worst[kDraws * 9 / 10];
  return s;
}

Eigen::MatrixXd covariance_with(const Problem& p, const Eigen::MatrixXd& j, const std::vector<double>& sigma) {
  // j's last rows are the priors' (p.prior_rows()): the poses'
  // information plus the priors', a row scaled by sigma / sigma' where its
  // prior is replaced (those rows are the identity's).
  const Eigen::Index n = j.cols();
  const Eigen::MatrixXd data = j.topRows(j.rows() - n);
  Eigen::MatrixXd rows = p.prior_rows();
  for (Eigen::Index k = 0; k < n; ++k)
    if (const double s = sigma[p.free[k]]; !std::isnan(s)) rows.row(k) *= p.all[p.free[k]].sigma / s;
  const Eigen::MatrixXd info = data.transpose() * data + rows.transpose() * rows;
  return info.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
}

void print_report(const Args& a, const Problem& p, const Outcome& o, const Inputs& in) {
  std::printf(
      "strainflow calibrate: --fit %s, %zu poses, %zu measurements, %zu parameters (each with its prior), %zu of "
      "them near their priors\n",
      a.fit_text.c_str(), in.poses.size(), o.fit.m - p.free.size(), p.free.size(), o.open.size());
  std::printf("%-14s %8s %12s %12s %12s %12s %9s %9s\n", "pose", "payload", "deflection", "before mm", "after mm",
              "held-out mm", "before %", "after %");
  for (const auto& r : o.report)
    std::printf("%-14s %8.3g %12.3f %12.4f %12.4f %12.4f %9.3f %9.3f\n", r.name.c_str(), r.payload, r.deflection_mm,
                r.before_mm, r.after_mm, r.cv_mm, 100 * r.before_mm / r.deflection_mm,
                100 * r.after_mm / r.deflection_mm);
  const std::string cv = a.folds ? std::to_string(a.folds) + "-fold cross-validation" : "leave-one-pose-out";
  std::printf(
      "EECP error RMS: before %.4f mm, after %.4f mm, %s %.4f mm (the stated uncertainty and the fit's covariance "
      "predict %.4f mm); chi2/dof %.3f; %d solver iterations\n",
      o.rms_before, o.rms_after, cv.c_str(), o.rms_cv, o.predicted, o.chi2, o.fit.iterations);
  std::printf("held out (%s): worst %.4f mm, %.3f%% of that pose's deflection (the references' own noise included)\n",
              cv.c_str(), o.worst_cv_mm, 100 * o.worst_cv_frac);
  std::printf(
      "predicted against the truth at these poses (those deflected a quarter of the most or more): worst %.3f%% of "
      "the deflection (median of %d draws of the fit's error; 90%% of draws below %.3f%%)\n",
      100 * o.spread.median, kDraws, 100 * o.spread.p90);
  // A step the campaign lacks, where it would narrow the prediction.
  auto adds = [&](const Spread& s) { return s.median > 0 && s.median < 0.9 * o.spread.median; };
  if (adds(o.with_zero))
    std::printf(
        "a zero recording (--zero: offsets to +-%.2g m/m) would predict %.3f%% (90%%: %.3f%%): hold the arm where "
        "its links carry no bending (straight up, no payload) and record it\n",
        a.tol.zero_floor, 100 * o.with_zero.median, 100 * o.with_zero.p90);
  if (adds(o.with_shunt))
    std::printf(
        "a shunt calibration (--shunt: gains to the gage factor's +-%.2g) would predict %.3f%% (90%%: %.3f%%)%s\n",
        a.tol.gage_factor, 100 * o.with_shunt.median, 100 * o.with_shunt.p90,
        a.zero.empty() ? " (it steps from the zero recording, so it needs one)" : "");
  if (adds(o.with_both))
    std::printf("both would predict %.3f%% (90%%: %.3f%%)\n", 100 * o.with_both.median, 100 * o.with_both.p90);
  print_open_all(a, p, o, in);
  if (a.quiet) return;
  for (int k : p.free) {
    const Param& q = p.all[k];
    if (q.group == Group::kGain || q.group == Group::kOffset) continue;
    if (q.group == Group::kZeroAxial && o.se[k] >= 0.9 * q.sigma) continue;  // what no pose saw
    std::printf("fitted: %-28s %.6g %s +- %.2g (prior %.6g +- %.2g, %s)\n", param_label(q).c_str(), o.fitted[k], q.unit,
                o.se[k], q.prior, q.sigma, q.source);
  }
}

// The calibration file: provenance, what stayed near its prior, each
// link's fitted stations and lever arm, each strain channel's gain and
// offset, each encoder's offset (model/src/calibration.hpp writes it).
std::string calibration_yaml(const Args& a, const Inputs& in, const Outcome& o) {
  const std::vector<Param>& params = in.params;
  CalibrationFile c;
  c.created = now_utc();
  c.tool = std::string("strainflow ") + STRAINFLOW_VERSION_STRING + " calibrate";
  c.robot_file = fs::absolute(a.robot).string();
  c.robot_sha256 = sha256_hex(in.robot_text);
  c.recording = {fs::absolute(a.recording).string(), in.rec_sha};
  c.references = {fs::absolute(a.references).string(), in.ref_sha};
  if (!a.zero.empty()) c.zero = {fs::absolute(a.zero).string(), in.zero_sha};
  if (!a.shunt.empty()) c.shunt = {fs::absolute(a.shunt).string(), in.shunt_sha};
  for (const auto& f : split_keep_empty(a.fit_text, ',')) c.fit.push_back(f);
  c.estimator = "lagrange";
  c.chain = a.exact ? "exact" : "superposition";
  c.residuals = {{"poses", static_cast<double>(in.poses.size())},
                 {"eecp_rms_mm_before", o.rms_before},
                 {"eecp_rms_mm_after", o.rms_after},
                 {"eecp_rms_mm_held_out", o.rms_cv},
                 {"eecp_worst_mm_held_out", o.worst_cv_mm},
                 {"eecp_rms_mm_predicted", o.predicted},
                 {"worst_fraction_predicted", o.spread.median},
                 {"worst_fraction_predicted_p90", o.spread.p90},
                 {"chi2_per_dof", o.chi2}};
  for (const auto& h : o.open) c.at_prior.push_back({param_label(params[h.param]), h.se});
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
    << ", \"rms_held_out_mm\": " << jnum(o.rms_cv) << ", \"worst_held_out_mm\": " << jnum(o.worst_cv_mm)
    << ", \"rms_predicted_mm\": " << jnum(o.predicted) << ", \"worst_fraction_predicted\": " << jnum(o.spread.median)
    << ", \"worst_fraction_predicted_p90\": " << jnum(o.spread.p90) << ", \"chi2_per_dof\": " << jnum(o.chi2)
    << ",\n \"poses\": [\n";
  for (size_t i = 0; i < o.report.size(); ++i) {
    const auto& r = o.report[i];
    j << "  {\"name\": " << yaml_str(r.name) << ", \"payload\": " << jnum(r.payload)
      << ", \"deflection_mm\": " << jnum(r.deflection_mm) << ", \"before_mm\": " << jnum(r.before_mm)
      << ", \"after_mm\": " << jnum(r.after_mm) << ", \"held_out_mm\": " << jnum(r.cv_mm) << "}"
      << (i + 1 < o.report.size() ? "," : "") << "\n";
  }
  j << " ],\n \"parameters\": [\n";
  for (size_t k = 0; k < params.size(); ++k) {
    j << "  {\"name\": " << yaml_str(param_label(params[k])) << ", \"group\": \"" << group_name(params[k].group)
      << "\", \"nominal\": " << jnum(params[k].nominal) << ", \"prior\": " << jnum(params[k].prior)
      << ", \"prior_sigma\": " << jnum(params[k].sigma) << ", \"value\": " << jnum(o.fitted[k])
      << ", \"se\": " << jnum(o.se[k]) << ", \"near_prior\": " << (is_open(o, k) ? "true" : "false") << "}"
      << (k + 1 < params.size() ? "," : "") << "\n";
  }
  j << " ]}\n";
  return j.str();
}

}  // namespace sf::calib
