// SPDX-License-Identifier: Apache-2.0
#include "calibration.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "files.hpp"
#include "value.hpp"
#include "yaml_value.hpp"

namespace sf {

namespace {

std::string hex(const unsigned char* md, unsigned int n) {
  std::string out;
  char b[3];
  for (unsigned int i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", md[i]);
    out += b;
  }
  return out;
}

}  // namespace

std::string sha256_hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed (OpenSSL)");
  return hex(md, n);
}

std::string sha256_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot read '" + path + "' for its SHA-256: " + std::strerror(errno));
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  bool ok = ctx && EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) == 1;
  std::vector<unsigned char> buf(1 << 20);
  size_t got;
  while (ok && (got = std::fread(buf.data(), 1, buf.size(), f)) > 0) ok = EVP_DigestUpdate(ctx, buf.data(), got) == 1;
  const bool read_ok = !std::ferror(f);
  std::fclose(f);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  ok = ok && read_ok && EVP_DigestFinal_ex(ctx, md, &n) == 1;
  EVP_MD_CTX_free(ctx);
  if (!ok) throw std::runtime_error("cannot read '" + path + "' for its SHA-256");
  return hex(md, n);
}

namespace {

double bounded(const Source& src, const Value& v, const std::string& path, double lo, double hi, const char* what) {
  const double x = value_number(src, v, path);
  if (!(x >= lo && x <= hi))
    src.fail(v, path,
             std::string("expected ") + what + " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], found " +
                 v.text);
  return x;
}

void apply_geometry(const Source& src, const Value& geo, RobotModel& robot, int& links) {
  std::vector<std::string> names;
  for (const auto& f : robot.flexible) names.push_back(f.link);
  check_keys(src, geo, "geometry", names);
  for (auto& f : robot.flexible) {
    const std::string lp = "geometry." + f.link;
    const Value& link = geo[f.link];
    if (!link.defined()) continue;
    ++links;
    sf_link_geometry& g = f.geometry;
    check_keys(src, link, lp, {"gage_sets", "torsion_depth", "gage_sets_se", "torsion_depth_se"});
    if (const Value& sets = link["gage_sets"]; sets.defined()) {
      if (!sets.is_list() || sets.size() != g.n_sets)
        src.fail(sets, lp + ".gage_sets",
                 "expected the robot's " + std::to_string(g.n_sets) + " gage-set positions, found " + describe(sets));
      double prev = 0;
      for (size_t j = 0; j < sets.size(); ++j) {
        const std::string ep = lp + ".gage_sets[" + std::to_string(j) + "]";
        const double x = bounded(src, sets[j], ep, 0, g.length, "a position on the link (m)");
        if (!(x > prev)) src.fail(sets[j], ep, "gage sets must be strictly increasing and beyond the clamped end");
        prev = x;
      }
      for (size_t j = 0; j < sets.size(); ++j) g.gage_x[j] = value_number(src, sets[j], lp);
    }
    if (const Value& td = link["torsion_depth"]; td.defined())
      g.torsion_depth = bounded(src, td, lp + ".torsion_depth", 1e-4, 10, "a lever arm (m)");
  }
}

}  // namespace

CalibrationInForce apply_calibration(const std::string& path, const std::string& robot_yaml, RobotModel& robot) {
  CalibrationInForce c;
  c.file = path;
  c.text = read_config_file(path, "calibration");
  c.sha256 = sha256_hex(c.text);
  const YamlDocument doc = parse_yaml(c.text, path);
  const Source& src = doc.src;
  const Value& root = doc.root;
  check_document(src, root, "calibration written by strainflow calibrate",
                 {"strainflow_calibration", "created", "tool", "robot", "inputs", "fit", "estimator", "chain", "held",
                  "residuals", "geometry", "channels", "joints"});
  const Value& version = root["strainflow_calibration"];
  if (!version.defined()) src.fail(root, "", "missing required key 'strainflow_calibration' (the format's version, 1)");
  if (value_integer(src, version, "strainflow_calibration") != 1)
    src.fail(version, "strainflow_calibration", "this strainflow reads version 1, found " + version.text);
  if (const Value& cr = root["created"]; cr.defined()) c.created = value_string(src, cr, "created");
  // The robot it was fitted to: geometry corrections, gains and offsets
  // belong to that robot's gages and no other's.
  const Value& rb = root["robot"];
  if (!rb.is_map())
    src.fail(rb.defined() ? rb.loc : root.loc, "robot",
             "missing the robot file it was fitted to (robot: {file, sha256})");
  check_keys(src, rb, "robot", {"file", "sha256", "name"});
  const Value& sha = rb["sha256"];
  if (!sha.defined()) src.fail(rb, "robot", "missing required key 'sha256' (the robot file's SHA-256)");
  const std::string want = value_string(src, sha, "robot.sha256"), have = sha256_hex(robot_yaml);
  if (want != have)
    src.fail(sha, "robot.sha256",
             "fitted to a robot file with SHA-256 " + want +
                 (rb["file"].defined() ? " (" + rb["file"].text + ")" : "") + "; the graph's robot file has " + have +
                 ": use the robot file it was fitted to, or calibrate again against this one");
  if (const Value& geo = root["geometry"]; geo.defined()) apply_geometry(src, geo, robot, c.links);
  const std::vector<std::string> strains = strain_channels(robot);
  if (const Value& ch = root["channels"]; ch.defined()) {
    if (!ch.is_map()) src.fail(ch, "channels", "expected a map CHANNEL: {gain, offset}, found " + describe(ch));
    for (size_t i = 0; i < ch.keys.size(); ++i) {
      const std::string& k = ch.keys[i];
      const std::string kp = "channels." + k;
      if (std::find(strains.begin(), strains.end(), k) == strains.end())
        src.fail(ch.key_locs[i], kp, "'" + k + "' is not a strain channel of the robot" + did_you_mean(k, strains));
      const Value& e = ch.items[i];
      check_keys(src, e, kp, {"gain", "offset", "gain_se", "offset_se"});
      if (e["gain"].defined()) bounded(src, e["gain"], kp + ".gain", 0.5, 2, "a gain");
      if (e["offset"].defined()) bounded(src, e["offset"], kp + ".offset", -0.05, 0.05, "an offset (m/m)");
      ++c.channels;
    }
  }
  if (const Value& js = root["joints"]; js.defined()) {
    if (!js.is_map()) src.fail(js, "joints", "expected a map JOINT: {offset}, found " + describe(js));
    std::vector<std::string> names;
    for (const auto& j : robot.chain)
      if (j.type != JointType::kFixed) names.push_back(j.channel);
    for (size_t i = 0; i < js.keys.size(); ++i) {
      const std::string& k = js.keys[i];
      const std::string kp = "joints." + k;
      if (std::find(names.begin(), names.end(), k) == names.end())
        src.fail(js.key_locs[i], kp, "'" + k + "' is not a joint encoder" + did_you_mean(k, names));
      check_keys(src, js.items[i], kp, {"offset", "se"});
      if (js.items[i]["offset"].defined())
        bounded(src, js.items[i]["offset"], kp + ".offset", -0.5, 0.5, "an encoder offset (rad)");
      ++c.joints;
    }
  }
  return c;
}

std::string calibration_header(const CalibrationInForce& c) {
  return "file: " + c.file + "\nsha256: " + c.sha256 + "\n---\n" + c.text;
}

}  // namespace sf
