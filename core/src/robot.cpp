#include "robot.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <cstring>
#include <vector>

namespace sf {
namespace {

void check_keys(const YamlSource& src, const YAML::Node& map, const std::string& path,
                const std::vector<std::string>& valid) {
  if (!map.IsMap()) src.fail(map, path, "expected a map, found " + describe(map));
  for (const auto& kv : map) {
    const std::string k = kv.first.Scalar();
    bool ok = false;
    for (const auto& v : valid) ok = ok || v == k;
    if (!ok) {
      const std::string p = path.empty() ? k : path + "." + k;
      src.fail(kv.first, p, "unknown key '" + k + "'" + did_you_mean(k, valid));
    }
  }
}

YAML::Node required(const YamlSource& src, const YAML::Node& map, const std::string& path, const char* key) {
  YAML::Node n = map[key];
  if (!n.IsDefined()) src.fail(map, path, std::string("missing required key '") + key + "'");
  return n;
}

std::string join(const std::string& a, const char* b) { return a.empty() ? b : a + "." + b; }

double positive(const YamlSource& src, const YAML::Node& map, const std::string& path, const char* key) {
  const std::string p = join(path, key);
  YAML::Node n = required(src, map, path, key);
  const double v = yaml_number(src, n, p);
  if (!(v > 0)) src.fail(n, p, "expected a positive length in m, found " + n.Scalar());
  return v;
}

void parse_link(const YamlSource& src, const YAML::Node& n, const std::string& path, sf_link_geometry& g) {
  check_keys(src, n, path, {"length", "gage_sets", "rosette_x", "section"});
  g.length = positive(src, n, path, "length");
  const std::string sp = join(path, "gage_sets");
  YAML::Node sets = required(src, n, path, "gage_sets");
  if (!sets.IsSequence() || sets.size() < 3 || sets.size() > SF_MAX_GAGE_SETS)
    src.fail(sets, sp,
             "expected a list of 3 to " + std::to_string(SF_MAX_GAGE_SETS) +
                 " gage-set positions x1 < x2 < ... (m), found " +
                 (sets.IsSequence() ? std::to_string(sets.size()) + " entries" : describe(sets)));
  g.n_sets = static_cast<uint32_t>(sets.size());
  for (size_t j = 0; j < g.n_sets; ++j) {
    const std::string ep = sp + "[" + std::to_string(j) + "]";
    g.gage_x[j] = yaml_number(src, sets[j], ep);
    if (j == 0 && !(g.gage_x[0] > 0))
      src.fail(sets[j], ep, "the first gage set must lie beyond the clamped end (x > 0), found " +
                                sets[j].Scalar());
    if (j > 0 && !(g.gage_x[j] > g.gage_x[j - 1]))
      src.fail(sets[j], ep, "gage sets must be strictly increasing, found " + sets[j].Scalar() + " after " +
                                sets[j - 1].Scalar());
    if (g.gage_x[j] > g.length)
      src.fail(sets[j], ep, "gage set lies beyond the link's length " + n["length"].Scalar() + " m");
  }
  const std::string rp = join(path, "rosette_x");
  g.rosette_x = positive(src, n, path, "rosette_x");
  if (g.rosette_x > g.length) src.fail(n["rosette_x"], rp, "rosette lies beyond the link's length");
  const std::string secp = join(path, "section");
  YAML::Node sec = required(src, n, path, "section");
  check_keys(src, sec, secp, {"h", "b", "torsion_depth", "wall"});
  g.h = positive(src, sec, secp, "h");
  g.b = positive(src, sec, secp, "b");
  g.torsion_depth = sec["torsion_depth"] ? positive(src, sec, secp, "torsion_depth") : g.h;
  g.wall = 0;
  if (sec["wall"]) {
    g.wall = positive(src, sec, secp, "wall");
    if (2 * g.wall >= std::min(g.h, g.b))
      src.fail(sec["wall"], join(secp, "wall"), "wall must be less than half the section's smaller side");
  }
}

void parse_actuator(const YamlSource& src, const YAML::Node& n, const std::string& path, sf_actuator_geometry& a) {
  check_keys(src, n, path, {"a", "b", "psi0", "sign"});
  a.a = positive(src, n, path, "a");
  a.b = positive(src, n, path, "b");
  a.psi0 = yaml_number(src, required(src, n, path, "psi0"), join(path, "psi0"));
  a.sign = yaml_number(src, required(src, n, path, "sign"), join(path, "sign"));
  if (a.sign != 1.0 && a.sign != -1.0) src.fail(n["sign"], join(path, "sign"), "expected 1 or -1");
}

}  // namespace

sf_robot parse_robot(const YAML::Node& root, const YamlSource& src) {
  sf_robot r;
  std::memset(&r, 0, sizeof r);
  r.struct_size = sizeof(sf_robot);
  check_keys(src, root, "",
             {"name", "description", "base", "joint2", "links", "end_effector", "material", "actuators"});
  YAML::Node base = required(src, root, "", "base");
  check_keys(src, base, "base", {"position"});
  YAML::Node pos = required(src, base, "base", "position");
  if (!pos.IsSequence() || pos.size() != 3) src.fail(pos, "base.position", "expected [x, y, z] in m");
  for (size_t i = 0; i < 3; ++i) r.base[i] = yaml_number(src, pos[i], "base.position[" + std::to_string(i) + "]");

  if (YAML::Node j2 = root["joint2"]) {
    const std::string s = yaml_string(src, j2, "joint2");
    if (s == "pinned")
      r.joint2_rigid = 0;
    else if (s == "rigid")
      r.joint2_rigid = 1;
    else
      src.fail(j2, "joint2", "expected 'pinned' or 'rigid', found '" + s + "'");
  }
  YAML::Node links = required(src, root, "", "links");
  check_keys(src, links, "links", {"l2", "l3"});
  parse_link(src, required(src, links, "links", "l2"), "links.l2", r.link2);
  parse_link(src, required(src, links, "links", "l3"), "links.l3", r.link3);

  YAML::Node ee = required(src, root, "", "end_effector");
  check_keys(src, ee, "end_effector", {"length", "angle"});
  r.ee_length = yaml_number(src, required(src, ee, "end_effector", "length"), "end_effector.length");
  if (r.ee_length < 0) src.fail(ee["length"], "end_effector.length", "expected a length >= 0 in m");
  r.ee_angle = ee["angle"] ? yaml_number(src, ee["angle"], "end_effector.angle") : 0.0;

  // Steel unless said otherwise; used by the simulator only.
  r.youngs_modulus = 200e9;
  r.shear_modulus = 77e9;
  r.poisson = 0.30;
  r.density = 7850;
  if (YAML::Node m = root["material"]) {
    check_keys(src, m, "material", {"E", "G", "poisson", "density"});
    if (m["E"]) r.youngs_modulus = positive(src, m, "material", "E");
    if (m["G"]) r.shear_modulus = positive(src, m, "material", "G");
    if (m["poisson"]) r.poisson = yaml_number(src, m["poisson"], "material.poisson");
    if (m["density"]) r.density = positive(src, m, "material", "density");
  }
  if (YAML::Node a = root["actuators"]) {
    check_keys(src, a, "actuators", {"ab", "de"});
    if (a["ab"]) parse_actuator(src, a["ab"], "actuators.ab", r.act_ab);
    if (a["de"]) parse_actuator(src, a["de"], "actuators.de", r.act_de);
  }
  return r;
}

sf_robot load_robot(const std::string& path, std::string* text) {
  YamlSource src{path, {}};
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open robot file");
  std::stringstream ss;
  ss << in.rdbuf();
  src.text = ss.str();
  YAML::Node root;
  try {
    root = YAML::Load(src.text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                      ": " + e.msg);
  }
  const sf_robot r = parse_robot(root, src);
  if (text) *text = std::move(src.text);
  return r;
}

}  // namespace sf
