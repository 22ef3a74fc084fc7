// SPDX-License-Identifier: Apache-2.0
#include "robot.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include <strainflow/channels.hpp>

#include "files.hpp"
#include "yaml_value.hpp"

namespace sf {
namespace {

const Value& required(const Source& src, const Value& map, const std::string& path, const char* key) {
  const Value& n = map[key];
  if (!n.defined()) src.fail(map, path, std::string("missing required key '") + key + "'");
  return n;
}

std::string join(const std::string& a, const char* b) { return a.empty() ? b : a + "." + b; }

// Lengths a robot arm's geometry can have: a positive finite number, at
// most kMaxLength (an absurd value would overflow the estimates).
constexpr double kMaxLength = 100;  // m
// Sections no thinner than this: the curvature is 2 e / h, and a depth of
// nanometres turns microstrain into kilometres of deflection.
constexpr double kMinSection = 1e-4;  // m
// Gage sets closer than this fraction of the link's length make the strain
// fit ill-conditioned: the Lagrange weights grow as 1 / spacing, and with
// them any gage noise.
constexpr double kMinSpacing = 0.01;

constexpr double kNoBound = 1e300;  // material constants: any positive finite value

double positive(const Source& src, const Value& map, const std::string& path, const char* key,
                double at_most = kMaxLength) {
  const std::string p = join(path, key);
  const Value& n = required(src, map, path, key);
  const double v = value_number(src, n, p);
  if (!(v > 0))
    src.fail(
        n, p,
        std::string("expected a positive ") + (at_most == kNoBound ? "value" : "length in m") + ", found " + n.text);
  if (v > at_most)
    src.fail(n, p, "expected a length of at most " + std::to_string(static_cast<int>(at_most)) + " m, found " + n.text);
  return v;
}

double section_side(const Source& src, const Value& map, const std::string& path, const char* key) {
  const double v = positive(src, map, path, key, 10);
  if (v < kMinSection)
    src.fail(map[key], join(path, key), "a section side of at least 0.1 mm, found " + map[key].text + " m");
  return v;
}

void parse_link(const Source& src, const Value& n, const std::string& path, sf_link_geometry& g) {
  check_keys(src, n, path, {"length", "gage_sets", "rosette_x", "section"});
  g.length = positive(src, n, path, "length");
  const std::string sp = join(path, "gage_sets");
  const Value& sets = required(src, n, path, "gage_sets");
  if (!sets.is_list() || sets.size() < 3 || sets.size() > SF_MAX_GAGE_SETS)
    src.fail(sets, sp,
             "expected a list of 3 to " + std::to_string(SF_MAX_GAGE_SETS) +
                 " gage-set positions x1 < x2 < ... (m), found " +
                 (sets.is_list() ? std::to_string(sets.size()) + " entries" : describe(sets)));
  g.n_sets = static_cast<uint32_t>(sets.size());
  for (size_t j = 0; j < g.n_sets; ++j) {
    const std::string ep = sp + "[" + std::to_string(j) + "]";
    g.gage_x[j] = value_number(src, sets[j], ep);
    if (j == 0 && !(g.gage_x[0] > 0))
      src.fail(sets[j], ep, "the first gage set must lie beyond the clamped end (x > 0), found " + sets[j].text);
    if (j > 0 && !(g.gage_x[j] > g.gage_x[j - 1]))
      src.fail(sets[j], ep,
               "gage sets must be strictly increasing, found " + sets[j].text + " after " + sets[j - 1].text);
    if (g.gage_x[j] > g.length)
      src.fail(sets[j], ep, "gage set lies beyond the link's length " + n["length"].text + " m");
    if (j > 0 && g.gage_x[j] - g.gage_x[j - 1] < kMinSpacing * g.length)
      src.fail(sets[j], ep,
               "gage sets at " + sets[j - 1].text + " and " + sets[j].text +
                   " m are closer than 1% of the link's length (" + n["length"].text +
                   " m): the strain fit through them would be ill-conditioned, amplifying gage noise");
  }
  const std::string rp = join(path, "rosette_x");
  g.rosette_x = positive(src, n, path, "rosette_x");
  if (g.rosette_x > g.length) src.fail(n["rosette_x"], rp, "rosette lies beyond the link's length");
  const std::string secp = join(path, "section");
  const Value& sec = required(src, n, path, "section");
  check_keys(src, sec, secp, {"h", "b", "torsion_depth", "wall"});
  g.h = section_side(src, sec, secp, "h");
  g.b = section_side(src, sec, secp, "b");
  g.torsion_depth = sec["torsion_depth"].defined() ? section_side(src, sec, secp, "torsion_depth") : g.h;
  g.wall = 0;
  if (sec["wall"].defined()) {
    g.wall = positive(src, sec, secp, "wall");
    if (2 * g.wall >= std::min(g.h, g.b))
      src.fail(sec["wall"], join(secp, "wall"), "wall must be less than half the section's smaller side");
  }
}

void parse_actuator(const Source& src, const Value& n, const std::string& path, sf_actuator_geometry& a) {
  check_keys(src, n, path, {"a", "b", "psi0", "sign"});
  a.a = positive(src, n, path, "a");
  a.b = positive(src, n, path, "b");
  a.psi0 = value_number(src, required(src, n, path, "psi0"), join(path, "psi0"));
  a.sign = value_number(src, required(src, n, path, "sign"), join(path, "sign"));
  if (a.sign != 1.0 && a.sign != -1.0) src.fail(n["sign"], join(path, "sign"), "expected 1 or -1");
}

}  // namespace

sf_robot parse_robot(const Value& root, const Source& src) {
  sf_robot r;
  std::memset(&r, 0, sizeof r);
  r.struct_size = sizeof(sf_robot);
  check_document(src, root, "robot file",
                 {"links", "base", "end_effector", "material", "name", "description", "joint2", "actuators", "frames"});
  const Value& base = required(src, root, "", "base");
  check_keys(src, base, "base", {"position"});
  const Value& pos = required(src, base, "base", "position");
  if (!pos.is_list() || pos.size() != 3) src.fail(pos, "base.position", "expected [x, y, z] in m");
  for (size_t i = 0; i < 3; ++i) r.base[i] = value_number(src, pos[i], "base.position[" + std::to_string(i) + "]");

  if (const Value& j2 = root["joint2"]; j2.defined()) {
    const std::string s = value_string(src, j2, "joint2");
    if (s == "pinned")
      r.joint2_rigid = 0;
    else if (s == "rigid")
      r.joint2_rigid = 1;
    else
      src.fail(j2, "joint2", "expected 'pinned' or 'rigid', found '" + s + "'");
  }
  const Value& links = required(src, root, "", "links");
  check_keys(src, links, "links", {"l2", "l3"});
  parse_link(src, required(src, links, "links", "l2"), "links.l2", r.link2);
  parse_link(src, required(src, links, "links", "l3"), "links.l3", r.link3);

  const Value& ee = required(src, root, "", "end_effector");
  check_keys(src, ee, "end_effector", {"length", "angle"});
  r.ee_length = value_number(src, required(src, ee, "end_effector", "length"), "end_effector.length");
  if (r.ee_length < 0) src.fail(ee["length"], "end_effector.length", "expected a length >= 0 in m");
  r.ee_angle = ee["angle"].defined() ? value_number(src, ee["angle"], "end_effector.angle") : 0.0;

  // Steel unless said otherwise; used by the simulator only.
  r.youngs_modulus = 200e9;
  r.shear_modulus = 77e9;
  r.poisson = 0.30;
  r.density = 7850;
  if (const Value& m = root["material"]; m.defined()) {
    check_keys(src, m, "material", {"E", "G", "poisson", "density"});
    if (m["E"].defined()) r.youngs_modulus = positive(src, m, "material", "E", kNoBound);
    if (m["G"].defined()) r.shear_modulus = positive(src, m, "material", "G", kNoBound);
    if (m["poisson"].defined()) r.poisson = value_number(src, m["poisson"], "material.poisson");
    if (m["density"].defined()) r.density = positive(src, m, "material", "density", kNoBound);
  }
  if (const Value& a = root["actuators"]; a.defined()) {
    check_keys(src, a, "actuators", {"ab", "de"});
    if (a["ab"].defined()) parse_actuator(src, a["ab"], "actuators.ab", r.act_ab);
    if (a["de"].defined()) parse_actuator(src, a["de"], "actuators.de", r.act_de);
  }
  if (const Value& f = root["frames"]; f.defined()) {
    // Read by the ros2 sink from the robot's text; checked here, at load.
    namespace ch = sf::channels;
    check_keys(src, f, "frames", std::vector<std::string>(std::begin(ch::kFrameKeys), std::end(ch::kFrameKeys)));
    for (const char* k : ch::kFrameKeys)
      if (const Value& v = f[k]; v.defined()) {
        const std::string why = ch::frame_id_error(value_string(src, v, join("frames", k)));
        if (!why.empty()) src.fail(v, join("frames", k), why);
      }
  }
  return r;
}

sf_robot load_robot(const std::string& path, std::string* text) {
  const std::string body = read_config_file(path, "robot file");
  const YamlDocument doc = parse_yaml(body, path);
  const sf_robot r = parse_robot(doc.root, doc.src);
  if (text) *text = body;
  return r;
}

}  // namespace sf
