// SPDX-License-Identifier: Apache-2.0
#include "calibration.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "core/src/files.hpp"
#include "core/src/value.hpp"
#include "core/src/yaml_value.hpp"

namespace sf {

namespace {

using B = CalibrationBounds;

const std::vector<std::string> kTopKeys = {"strainflow_calibration",
                                           "created",
                                           "tool",
                                           "robot",
                                           "inputs",
                                           "fit",
                                           "estimator",
                                           "chain",
                                           "held",
                                           "at_prior",
                                           "residuals",
                                           "geometry",
                                           "channels",
                                           "joints"};

std::string lo_hi(double lo, double hi) { return "[" + short_number(lo) + ", " + short_number(hi) + "]"; }

double bounded(const Source& src, const Value& v, const std::string& path, double lo, double hi, const char* what) {
  const double x = value_number(src, v, path);
  if (!(x >= lo && x <= hi))
    src.fail(v, path, std::string("expected ") + what + " in " + lo_hi(lo, hi) + ", found " + v.text);
  return x;
}

// A standard error: a number, not negative.
double standard_error(const Source& src, const Value& v, const std::string& path) {
  const double x = value_number(src, v, path);
  if (!(x >= 0)) src.fail(v, path, "expected a standard error (a number, at least 0), found " + v.text);
  return x;
}

std::optional<double> optional_number(const Source& src, const Value& map, const std::string& key,
                                      const std::string& path,
                                      double (*read)(const Source&, const Value&, const std::string&)) {
  const Value& v = map[key];
  if (!v.defined()) return std::nullopt;
  return read(src, v, path + "." + key);
}

const Value& map_of(const Source& src, const Value& v, const std::string& path, const char* shape) {
  if (!v.is_map()) src.fail(v, path, std::string("expected a map ") + shape + ", found " + describe(v));
  return v;
}

std::vector<double> numbers(const Source& src, const Value& v, const std::string& path,
                            double (*read)(const Source&, const Value&, const std::string&)) {
  if (!v.is_list()) src.fail(v, path, "expected a list of numbers, found " + describe(v));
  std::vector<double> out;
  for (size_t j = 0; j < v.size(); ++j) out.push_back(read(src, v[j], path + "[" + std::to_string(j) + "]"));
  return out;
}

double any_number(const Source& src, const Value& v, const std::string& path) { return value_number(src, v, path); }

bool is_sha256(const std::string& s) {
  return s.size() == 64 &&
         std::all_of(s.begin(), s.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

std::string sha256_of(const Source& src, const Value& v, const std::string& path) {
  const std::string s = value_string(src, v, path);
  if (!is_sha256(s)) src.fail(v, path, "expected a SHA-256 (64 lowercase hex digits), found " + describe(v));
  return s;
}

void parse_provenance(const Source& src, const Value& root, CalibrationFile& c) {
  if (const Value& v = root["created"]; v.defined()) c.created = value_string(src, v, "created");
  if (const Value& v = root["tool"]; v.defined()) c.tool = value_string(src, v, "tool");
  // The robot it was fitted to: geometry corrections, gains and offsets
  // belong to that robot's gages and no other's.
  const Value& rb = root["robot"];
  if (!rb.is_map())
    src.fail(rb.defined() ? rb.loc : root.loc, "robot",
             "missing the robot file it was fitted to (robot: {file, sha256})");
  check_keys(src, rb, "robot", {"file", "sha256", "name"});
  if (!rb["sha256"].defined()) src.fail(rb, "robot", "missing required key 'sha256' (the robot file's SHA-256)");
  c.robot_sha256 = sha256_of(src, rb["sha256"], "robot.sha256");
  c.robot_where = src.where(rb["sha256"].loc, "robot.sha256");
  if (rb["file"].defined()) c.robot_file = value_string(src, rb["file"], "robot.file");
  if (const Value& in = root["inputs"]; in.defined()) {
    map_of(src, in, "inputs", "{recording, references, zero, shunt}");
    check_keys(src, in, "inputs", {"recording", "references", "zero", "shunt"});
    for (auto [key, into] : {std::pair{"recording", &c.recording}, std::pair{"references", &c.references},
                             std::pair{"zero", &c.zero}, std::pair{"shunt", &c.shunt}}) {
      const Value& f = in[key];
      if (!f.defined()) continue;
      const std::string p = std::string("inputs.") + key;
      map_of(src, f, p, "{file, sha256}");
      check_keys(src, f, p, {"file", "sha256"});
      if (f["file"].defined()) into->file = value_string(src, f["file"], p + ".file");
      if (f["sha256"].defined()) into->sha256 = sha256_of(src, f["sha256"], p + ".sha256");
    }
  }
  if (const Value& fit = root["fit"]; fit.defined()) {
    if (!fit.is_list()) src.fail(fit, "fit", "expected a list of parameter groups, found " + describe(fit));
    for (size_t j = 0; j < fit.size(); ++j)
      c.fit.push_back(value_string(src, fit[j], "fit[" + std::to_string(j) + "]"));
  }
  if (const Value& v = root["estimator"]; v.defined()) c.estimator = value_string(src, v, "estimator");
  if (const Value& v = root["chain"]; v.defined()) c.chain = value_string(src, v, "chain");
  if (const Value& r = root["residuals"]; r.defined()) {
    map_of(src, r, "residuals", "NAME: number");
    for (size_t i = 0; i < r.keys.size(); ++i)
      c.residuals.emplace_back(r.keys[i], value_number(src, r.items[i], "residuals." + r.keys[i]));
  }
  for (const char* name : {"held", "at_prior"}) {
    const Value& h = root[name];
    if (!h.defined()) continue;
    if (!h.is_list()) src.fail(h, name, "expected a list of {parameter, standard_error}, found " + describe(h));
    for (size_t j = 0; j < h.size(); ++j) {
      const std::string p = std::string(name) + "[" + std::to_string(j) + "]";
      map_of(src, h[j], p, "{parameter, standard_error}");
      check_keys(src, h[j], p, {"parameter", "standard_error"});
      CalibrationFile::AtPrior e;
      if (h[j]["parameter"].defined()) e.parameter = value_string(src, h[j]["parameter"], p + ".parameter");
      if (h[j]["standard_error"].defined())
        e.standard_error = standard_error(src, h[j]["standard_error"], p + ".standard_error");
      c.at_prior.push_back(e);
    }
  }
}

void parse_geometry(const Source& src, const Value& geo, CalibrationFile& c) {
  map_of(src, geo, "geometry", "LINK: {gage_sets, torsion_depth}");
  for (size_t i = 0; i < geo.keys.size(); ++i) {
    const std::string lp = "geometry." + geo.keys[i];
    const Value& link = map_of(src, geo.items[i], lp, "{gage_sets, torsion_depth}");
    check_keys(src, link, lp, {"gage_sets", "torsion_depth", "gage_sets_se", "torsion_depth_se"});
    CalibrationFile::Link l;
    l.link = geo.keys[i];
    l.where = src.where(geo.key_locs[i], lp);
    if (const Value& sets = link["gage_sets"]; sets.defined()) {
      l.gage_sets = numbers(src, sets, lp + ".gage_sets", any_number);
      double prev = 0;
      for (size_t j = 0; j < l.gage_sets.size(); ++j) {
        if (!(l.gage_sets[j] > prev))
          src.fail(sets[j], lp + ".gage_sets[" + std::to_string(j) + "]",
                   "gage sets must be strictly increasing and beyond the clamped end");
        prev = l.gage_sets[j];
      }
    }
    if (const Value& se = link["gage_sets_se"]; se.defined())
      l.gage_sets_se = numbers(src, se, lp + ".gage_sets_se", standard_error);
    if (const Value& td = link["torsion_depth"]; td.defined())
      l.torsion_depth = bounded(src, td, lp + ".torsion_depth", B::kLeverMin, B::kLeverMax, "a lever arm (m)");
    l.torsion_depth_se = optional_number(src, link, "torsion_depth_se", lp, standard_error);
    c.geometry.push_back(std::move(l));
  }
}

void parse_channels(const Source& src, const Value& ch, CalibrationFile& c) {
  map_of(src, ch, "channels", "CHANNEL: {gain, offset}");
  for (size_t i = 0; i < ch.keys.size(); ++i) {
    const std::string kp = "channels." + ch.keys[i];
    const Value& e = map_of(src, ch.items[i], kp, "{gain, offset}");
    check_keys(src, e, kp, {"gain", "offset", "gain_se", "offset_se"});
    CalibrationFile::Channel k;
    k.name = ch.keys[i];
    k.where = src.where(ch.key_locs[i], kp);
    if (e["gain"].defined()) k.gain = bounded(src, e["gain"], kp + ".gain", B::kGainMin, B::kGainMax, "a gain");
    if (e["offset"].defined())
      k.offset = bounded(src, e["offset"], kp + ".offset", -B::kOffsetMax, B::kOffsetMax, "an offset (m/m)");
    k.gain_se = optional_number(src, e, "gain_se", kp, standard_error);
    k.offset_se = optional_number(src, e, "offset_se", kp, standard_error);
    c.channels.push_back(std::move(k));
  }
}

void parse_joints(const Source& src, const Value& js, CalibrationFile& c) {
  map_of(src, js, "joints", "JOINT: {offset}");
  for (size_t i = 0; i < js.keys.size(); ++i) {
    const std::string kp = "joints." + js.keys[i];
    const Value& e = map_of(src, js.items[i], kp, "{offset, se}");
    check_keys(src, e, kp, {"offset", "se"});
    CalibrationFile::Joint j;
    j.name = js.keys[i];
    j.where = src.where(js.key_locs[i], kp);
    if (e["offset"].defined())
      j.offset = bounded(src, e["offset"], kp + ".offset", -B::kEncoderOffsetMax, B::kEncoderOffsetMax,
                         "an encoder offset (rad)");
    j.se = optional_number(src, e, "se", kp, standard_error);
    c.joints.push_back(std::move(j));
  }
}

// The shortest text that reads back to the same double: what is written
// is what is read, to the bit.
std::string num(double v) {
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

// A YAML double-quoted string: '"' and '\\' escaped, control bytes as \xNN.
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (u < 0x20 || u == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", u);
      o += b;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

// A map key as written: bare when it is an identifier YAML reads as text
// (every robot's channel, link and joint name), else quoted.
std::string key(const std::string& s) {
  static const char* const kWords[] = {"null", "true", "false", "yes", "no", "on", "off", "y", "n"};
  bool plain = !s.empty() && !(s[0] >= '0' && s[0] <= '9');
  for (const char c : s) plain = plain && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
  std::string lower;
  for (const char c : s) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* w : kWords) plain = plain && lower != w;
  return plain ? s : quoted(s);
}

void check_written(const std::string& what, std::optional<double> v, double lo, double hi) {
  if (v && !(*v >= lo && *v <= hi))
    throw std::invalid_argument(what + " = " + num(*v) + " lies outside " + lo_hi(lo, hi) +
                                ", which a calibration file may not hold");
}

void check_finite(const std::string& what, std::optional<double> v) {
  if (v && !std::isfinite(*v)) throw std::invalid_argument(what + " is not a finite number");
}

std::string list(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += (s.empty() ? "" : ", ") + num(x);
  return "[" + s + "]";
}

// {a: 1, b: 2} of the optional numbers present.
std::string fields(const std::vector<std::pair<const char*, std::optional<double>>>& f) {
  std::string s;
  for (const auto& [k, v] : f)
    if (v) s += (s.empty() ? "" : ", ") + std::string(k) + ": " + num(*v);
  return "{" + s + "}";
}

}  // namespace

CalibrationFile parse_calibration(const std::string& text, const std::string& path) {
  const YamlDocument doc = parse_yaml(text, path);
  const Source& src = doc.src;
  const Value& root = doc.root;
  check_document(src, root, "calibration written by strainflow calibrate", kTopKeys);
  const Value& version = root["strainflow_calibration"];
  if (!version.defined()) src.fail(root, "", "missing required key 'strainflow_calibration' (the format's version, 1)");
  if (value_integer(src, version, "strainflow_calibration") != CalibrationFile::kVersion)
    src.fail(version, "strainflow_calibration", "this strainflow reads version 1, found " + version.text);
  CalibrationFile c;
  parse_provenance(src, root, c);
  if (const Value& geo = root["geometry"]; geo.defined()) parse_geometry(src, geo, c);
  if (const Value& ch = root["channels"]; ch.defined()) parse_channels(src, ch, c);
  if (const Value& js = root["joints"]; js.defined()) parse_joints(src, js, c);
  return c;
}

std::string write_calibration(const CalibrationFile& c) {
  if (!is_sha256(c.robot_sha256))
    throw std::invalid_argument("robot.sha256 is not a SHA-256: '" + c.robot_sha256 + "'");
  for (const auto* in : {&c.recording, &c.references, &c.zero, &c.shunt})
    if (!in->sha256.empty() && !is_sha256(in->sha256))
      throw std::invalid_argument("an input's sha256 is not a SHA-256: '" + in->sha256 + "'");
  for (const auto& l : c.geometry) {
    check_written("geometry." + l.link + ".torsion_depth", l.torsion_depth, B::kLeverMin, B::kLeverMax);
    for (double x : l.gage_sets) check_finite("geometry." + l.link + ".gage_sets", x);
    for (double x : l.gage_sets_se) check_finite("geometry." + l.link + ".gage_sets_se", x);
    check_finite("geometry." + l.link + ".torsion_depth_se", l.torsion_depth_se);
  }
  for (const auto& k : c.channels) {
    check_written("channels." + k.name + ".gain", k.gain, B::kGainMin, B::kGainMax);
    check_written("channels." + k.name + ".offset", k.offset, -B::kOffsetMax, B::kOffsetMax);
    check_finite("channels." + k.name + ".gain_se", k.gain_se);
    check_finite("channels." + k.name + ".offset_se", k.offset_se);
  }
  for (const auto& j : c.joints) {
    check_written("joints." + j.name + ".offset", j.offset, -B::kEncoderOffsetMax, B::kEncoderOffsetMax);
    check_finite("joints." + j.name + ".se", j.se);
  }
  std::ostringstream y;
  y << "# strainflow calibration: apply it with the graph's top-level `calibration:` key.\n"
    << "strainflow_calibration: " << CalibrationFile::kVersion << "\n"
    << "created: " << quoted(c.created) << "\n"
    << "tool: " << quoted(c.tool) << "\n"
    << "robot: {file: " << quoted(c.robot_file) << ", sha256: " << c.robot_sha256 << "}\n";
  auto input = [](const char* name, const CalibrationFile::Input& in) {
    std::string f;
    if (!in.file.empty()) f = "file: " + quoted(in.file);
    if (!in.sha256.empty()) f += (f.empty() ? "" : ", ") + std::string("sha256: ") + in.sha256;
    return "  " + std::string(name) + ": {" + f + "}\n";
  };
  if (!c.recording.file.empty() || !c.recording.sha256.empty() || !c.references.file.empty() ||
      !c.references.sha256.empty())
    y << "inputs:\n"
      << input("recording", c.recording) << input("references", c.references)
      << (c.zero.file.empty() && c.zero.sha256.empty() ? "" : input("zero", c.zero))
      << (c.shunt.file.empty() && c.shunt.sha256.empty() ? "" : input("shunt", c.shunt));
  std::string fit;
  for (const auto& f : c.fit) fit += (fit.empty() ? "" : ", ") + quoted(f);
  y << "fit: [" << fit << "]\n"
    << "estimator: " << quoted(c.estimator) << "\n"
    << "chain: " << quoted(c.chain) << "\n";
  std::string res;
  for (const auto& [k, v] : c.residuals)  // one not computed (NaN) is left out: a reader takes numbers only
    if (std::isfinite(v)) res += (res.empty() ? "" : ", ") + key(k) + ": " + num(v);
  y << "residuals: {" << res << "}\n";
  y << "at_prior:" << (c.at_prior.empty() ? " []\n" : "\n");
  for (const auto& h : c.at_prior) {
    check_finite("at_prior " + h.parameter + ".standard_error", h.standard_error);
    y << "  - {parameter: " << quoted(h.parameter) << ", standard_error: " << num(h.standard_error) << "}\n";
  }
  if (!c.geometry.empty()) y << "geometry:\n";
  for (const auto& l : c.geometry) {
    std::string s;
    if (!l.gage_sets.empty()) s = "gage_sets: " + list(l.gage_sets) + ", gage_sets_se: " + list(l.gage_sets_se);
    const std::string td = fields({{"torsion_depth", l.torsion_depth}, {"torsion_depth_se", l.torsion_depth_se}});
    if (td.size() > 2) s += (s.empty() ? "" : ", ") + td.substr(1, td.size() - 2);
    y << "  " << key(l.link) << ": {" << s << "}\n";
  }
  if (!c.channels.empty()) y << "channels:\n";
  for (const auto& k : c.channels)
    y << "  " << key(k.name) << ": "
      << fields({{"gain", k.gain}, {"gain_se", k.gain_se}, {"offset", k.offset}, {"offset_se", k.offset_se}}) << "\n";
  if (!c.joints.empty()) y << "joints:\n";
  for (const auto& j : c.joints)
    y << "  " << key(j.name) << ": " << fields({{"offset", j.offset}, {"se", j.se}}) << "\n";
  return y.str();
}

void check_calibration_names(const CalibrationFile& c, const std::vector<std::string>& strains,
                             const std::vector<std::string>& joints) {
  for (const auto& k : c.channels)
    if (std::find(strains.begin(), strains.end(), k.name) == strains.end())
      throw ConfigError(k.where + ": channels." + k.name + ": '" + k.name + "' is not a strain channel of the robot" +
                        did_you_mean(k.name, strains));
  for (const auto& j : c.joints)
    if (std::find(joints.begin(), joints.end(), j.name) == joints.end())
      throw ConfigError(j.where + ": joints." + j.name + ": '" + j.name + "' is not a joint encoder" +
                        did_you_mean(j.name, joints));
}

CalibrationInForce apply_calibration(const std::string& path, const std::string& robot_yaml, RobotModel& robot) {
  CalibrationInForce in;
  in.file = path;
  in.text = read_config_file(path, "calibration");
  in.sha256 = sha256_hex(in.text);
  const CalibrationFile c = parse_calibration(in.text, path);
  in.created = c.created;
  if (const std::string have = sha256_hex(robot_yaml); c.robot_sha256 != have)
    throw ConfigError(c.robot_where + ": robot.sha256: fitted to a robot file with SHA-256 " + c.robot_sha256 +
                      (c.robot_file.empty() ? "" : " (" + c.robot_file + ")") + "; the graph's robot file has " + have +
                      ": use the robot file it was fitted to, or calibrate again against this one");
  std::vector<std::string> links, joints;
  for (const auto& f : robot.flexible) links.push_back(f.link);
  for (const auto& j : robot.chain)
    if (j.channelled()) joints.push_back(j.channel);
  check_calibration_names(c, strain_channels(robot), joints);
  for (const auto& l : c.geometry) {
    auto f = std::find_if(robot.flexible.begin(), robot.flexible.end(),
                          [&](const FlexibleLink& x) { return x.link == l.link; });
    if (f == robot.flexible.end())
      throw ConfigError(l.where + ": geometry." + l.link + ": '" + l.link + "' is not a flexible link of the robot" +
                        did_you_mean(l.link, links));
    sf_link_geometry& g = f->geometry;
    if (!l.gage_sets.empty()) {
      if (l.gage_sets.size() != g.n_sets || l.gage_sets.back() > g.length)
        throw ConfigError(l.where + ": geometry." + l.link + ".gage_sets: expected the robot's " +
                          std::to_string(g.n_sets) + " gage-set positions within the link's " + short_number(g.length) +
                          " m, found " + std::to_string(l.gage_sets.size()) + " reaching " +
                          short_number(l.gage_sets.back()) + " m");
      std::copy(l.gage_sets.begin(), l.gage_sets.end(), g.gage_x);
    }
    if (l.torsion_depth) g.torsion_depth = *l.torsion_depth;
  }
  in.corrects = std::to_string(c.channels.size()) + " channels, " + std::to_string(c.joints.size()) + " encoders, " +
                std::to_string(c.geometry.size()) + " links' geometry";
  return in;
}

}  // namespace sf
