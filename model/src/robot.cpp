// SPDX-License-Identifier: Apache-2.0
#include "robot.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <unordered_map>
#include <vector>

#include <strainflow/arm.hpp>
#include <strainflow/channels.hpp>
#include <strainflow/section.hpp>

#include "calibration.hpp"
#include "core/src/files.hpp"
#include "core/src/yaml_value.hpp"
#include "paper_form.hpp"
#include "robot_abi.hpp"
#include "robot_beam.hpp"
#include "robot_urdf.hpp"

namespace sf {
namespace fs = std::filesystem;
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

// A material constant within what any solid has (docs/robots.md): a
// modulus from soft rubber's to diamond's, a density from aerogel's to
// osmium's. Outside them a typo (GPa for Pa, 1e-300) would turn every
// estimate into NaN or nonsense, silently.
double material_constant(const Source& src, const Value& map, const std::string& path, const char* key, double lo,
                         double hi, const char* unit) {
  const std::string p = join(path, key);
  const double v = value_number(src, map[key], p);
  if (!(v >= lo && v <= hi)) {
    char range[96];
    std::snprintf(range, sizeof range, "between %g and %g %s", lo, hi, unit);
    src.fail(map[key], p, std::string("expected ") + range + ", found " + map[key].text);
  }
  return v;
}

double positive(const Source& src, const Value& map, const std::string& path, const char* key,
                double at_most = kMaxLength) {
  const std::string p = join(path, key);
  const Value& n = required(src, map, path, key);
  const double v = value_number(src, n, p);
  if (!(v > 0)) src.fail(n, p, std::string("expected a positive length in m, found ") + n.text);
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

// One flexible link's geometry; its length is `default_length` where the
// map gives none and that is positive (a sidecar's link: the distance to
// the next joint), else required.
void parse_link(const Source& src, const Value& n, const std::string& path, sf_link_geometry& g,
                const std::vector<std::string>& keys, double default_length = 0, bool* torsion_given = nullptr) {
  check_keys(src, n, path, keys);
  g.length = n["length"].defined() || !(default_length > 0) ? positive(src, n, path, "length") : default_length;
  if (g.length > kMaxLength)
    src.fail(n, join(path, "length"), "a link longer than " + std::to_string(static_cast<int>(kMaxLength)) + " m");
  const std::string len_text = n["length"].defined() ? n["length"].text : short_number(g.length);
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
    if (g.gage_x[j] > g.length) src.fail(sets[j], ep, "gage set lies beyond the link's length " + len_text + " m");
    if (j > 0 && g.gage_x[j] - g.gage_x[j - 1] < kMinSpacing * g.length)
      src.fail(sets[j], ep,
               "gage sets at " + sets[j - 1].text + " and " + sets[j].text +
                   " m are closer than 1% of the link's length (" + len_text +
                   " m): the strain fit through them would be ill-conditioned, amplifying gage noise");
  }
  const std::string rp = join(path, "rosette_x");
  g.rosette_x = positive(src, n, path, "rosette_x");
  if (g.rosette_x > g.length) src.fail(n["rosette_x"], rp, "rosette lies beyond the link's length");
  const std::string secp = join(path, "section");
  const Value& sec = required(src, n, path, "section");
  check_keys(src, sec, secp, {"y", "z", "h", "b", "torsion_depth", "wall"});
  // The sides by the beam frame's axes (y, z), or by the older names (h
  // the depth between the +-y faces, b the width between the +-z faces).
  const auto side = [&](const char* axis, const char* older) {
    if (sec[axis].defined() && sec[older].defined())
      src.fail(sec[older], join(secp, older),
               std::string("'") + older + "' is the older name of '" + axis + "' (the side along the beam's " + axis +
                   "): give one of them");
    if (!sec[axis].defined() && !sec[older].defined())
      src.fail(
          sec, secp,
          std::string("missing required key '") + axis + "' (the section's side along the beam's " + axis + ", m)");
    return section_side(src, sec, secp, sec[axis].defined() ? axis : older);
  };
  g.h = side("y", "h");
  g.b = side("z", "b");
  g.wall = 0;
  if (sec["wall"].defined()) {
    g.wall = positive(src, sec, secp, "wall");
    if (2 * g.wall >= std::min(g.h, g.b))
      src.fail(sec["wall"], join(secp, "wall"), "wall must be less than half the section's smaller side");
  }
  // The twist's lever from the section (Bredt for a tube, Saint-Venant
  // for a solid rectangle: <strainflow/section.hpp>) unless given.
  g.torsion_depth = sec["torsion_depth"].defined() ? section_side(src, sec, secp, "torsion_depth")
                                                   : section::rectangle(g.h, g.b, g.wall).lever;
  if (torsion_given) *torsion_given = sec["torsion_depth"].defined();
}

// `keys`: what the map may hold (a sidecar's actuator also names its joint).
void parse_actuator(const Source& src, const Value& n, const std::string& path, sf_actuator_geometry& a,
                    const std::vector<std::string>& keys = {"a", "b", "psi0", "sign"}) {
  check_keys(src, n, path, keys);
  a.a = positive(src, n, path, "a");
  a.b = positive(src, n, path, "b");
  a.psi0 = value_number(src, required(src, n, path, "psi0"), join(path, "psi0"));
  a.sign = value_number(src, required(src, n, path, "sign"), join(path, "sign"));
  if (a.sign != 1.0 && a.sign != -1.0) src.fail(n["sign"], join(path, "sign"), "expected 1 or -1");
}

// A material map over `m` (what it leaves out keeps m's value).
void parse_material(const Source& src, const Value& v, const std::string& path, Material& m) {
  if (!v.defined()) return;
  check_keys(src, v, path, {"E", "G", "poisson", "density"});
  if (v["E"].defined()) m.youngs_modulus = material_constant(src, v, path, "E", 1e5, 1.5e12, "Pa");
  if (v["G"].defined()) m.shear_modulus = material_constant(src, v, path, "G", 3e4, 1e12, "Pa");
  if (v["poisson"].defined()) {
    m.poisson = value_number(src, v["poisson"], join(path, "poisson"));
    if (!(m.poisson > -1 && m.poisson < 0.5))
      src.fail(v["poisson"], join(path, "poisson"), "expected a Poisson ratio between -1 and 0.5");
  }
  if (v["density"].defined()) m.density = material_constant(src, v, path, "density", 1, 3e4, "kg/m^3");
}

// The optional `frames:` map into m.world_frame and m.eecp_frame. A tf
// tree names each frame once, so neither may take a link's name (its own
// or a flexible link's tip's) or the other's.
void parse_frames(const Source& src, const Value& f, RobotModel& m) {
  namespace ch = sf::channels;
  if (f.defined()) {
    if (!f.is_map()) src.fail(f, "frames", "expected a map: {world: <frame id>, eecp: <frame id>}");
    for (size_t i = 0; i < f.keys.size(); ++i)
      for (const char* old : ch::kOldFrameKeys)
        if (f.keys[i] == old)
          src.fail(f.items[i], join("frames", old),
                   "the tf tree names every frame after its URDF link now (the paper's arm: G, P, l2, l2_tip, l3, "
                   "l3_tip, end_effector; docs/dds-and-ros2.md): only frames.world and frames.eecp are set here; "
                   "to rename a link, give the arm as a URDF and sidecar (robots/unlv_three_link_urdf.yaml)");
    check_keys(src, f, "frames", std::vector<std::string>(std::begin(ch::kFrameKeys), std::end(ch::kFrameKeys)));
  }
  std::unordered_map<std::string, std::string> taken;  // frame id -> what has it
  taken.emplace(m.base_link, "the URDF link '" + m.base_link + "'");
  for (const auto& j : m.chain) taken.emplace(j.child, "the URDF link '" + j.child + "'");
  for (const auto& l : m.flexible) taken.emplace(l.link + "_tip", "the deflected tip of '" + l.link + "'");
  std::string* out[] = {&m.world_frame, &m.eecp_frame};
  for (size_t k = 0; k < std::size(ch::kFrameKeys); ++k) {
    const Value& v = f[ch::kFrameKeys[k]];
    const std::string path = join("frames", ch::kFrameKeys[k]);
    const std::string id = v.defined() ? value_string(src, v, path) : *out[k];
    if (const std::string why = ch::frame_id_error(id); !why.empty()) src.fail(v.defined() ? v : f, path, why);
    const auto [it, fresh] = taken.emplace(id, path);
    if (!fresh)
      src.fail(v.defined() ? v : f, path,
               "'" + id + "' is also " + it->second +
                   "'s name: a tf tree names each frame once (it would be a cycle; " +
                   (v.defined() ? "name the frame otherwise)" : "set " + path + " to another name)"));
    *out[k] = id;
  }
}

// The optional `up:` (which axis of the base link points up, against
// gravity): +z (REP 103) unless said otherwise, or +y (the paper's G).
void parse_up(const Source& src, const Value& v, RobotModel& m) {
  if (!v.defined()) return;
  const std::string s = value_string(src, v, "up");
  if (s == "z" || s == "+z") return;
  if (s == "y" || s == "+y") {
    m.up[0] = 0, m.up[1] = 1, m.up[2] = 0;
    return;
  }
  src.fail(v, "up",
           "expected the base link's axis that points up, z (the default, as REP 103 has it) or y (the paper's "
           "G), found '" +
               s + "' (a base mounted otherwise: a global node's roll, pitch, yaw)");
}

// Every name a graph of this robot may carry, each once: its scan's
// channels and what the stages and sinks make of them (the EECP's x .. rz
// and global's other vectors, the paper chain's vectors, each joint's
// p_<joint>_x .., each flexible link's tips and the sim's truth of them,
// the CSVs' seq and flags). A joint or link whose name makes one of those
// twice would have one silently stand for the other downstream (a joint
// named x for the EECP's x), or a CSV that cannot be read back (seq).
void check_channel_names(const Source& src, const Value& root, const RobotModel& m) {
  struct Owner {
    std::string who;
    int urdf_line = 0;  // a URDF joint's line, where it is one
  };
  std::unordered_map<std::string, Owner> owner;
  const Source urdf{m.urdf_file, {}};
  auto claim = [&](const std::string& name, const std::string& who, int urdf_line) {
    const auto [it, fresh] = owner.emplace(name, Owner{who, urdf_line});
    if (fresh) return;
    const std::string why = "'" + name + "' would be both " + it->second.who + " and " + who +
                            ": each name a graph carries must be one thing (rename the joint or link, or give the "
                            "joint a `channel` in the sidecar's joints:)";
    const int line = urdf_line ? urdf_line : it->second.urdf_line;
    if (line) urdf.fail(Loc{line, 0}, "", why);
    src.fail(root, "", why);
  };
  for (const ChannelRole& r : channel_roles(m)) claim(r.name, r.who, r.urdf_line);
}

}  // namespace

sf_paper_arm parse_robot(const Value& root, const Source& src) {
  sf_paper_arm r;
  std::memset(&r, 0, sizeof r);
  r.struct_size = sizeof(sf_paper_arm);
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
  const std::vector<std::string> keys = {"length", "gage_sets", "rosette_x", "section"};
  parse_link(src, required(src, links, "links", "l2"), "links.l2", r.link2, keys);
  parse_link(src, required(src, links, "links", "l3"), "links.l3", r.link3, keys);

  const Value& ee = required(src, root, "", "end_effector");
  check_keys(src, ee, "end_effector", {"length", "angle"});
  r.ee_length = value_number(src, required(src, ee, "end_effector", "length"), "end_effector.length");
  if (r.ee_length < 0) src.fail(ee["length"], "end_effector.length", "expected a length >= 0 in m");
  r.ee_angle = ee["angle"].defined() ? value_number(src, ee["angle"], "end_effector.angle") : 0.0;

  // Steel unless said otherwise; used by the simulator only.
  Material mat;
  parse_material(src, root["material"], "material", mat);
  r.youngs_modulus = mat.youngs_modulus;
  r.shear_modulus = mat.shear_modulus;
  r.poisson = mat.poisson;
  r.density = mat.density;
  if (const Value& a = root["actuators"]; a.defined()) {
    check_keys(src, a, "actuators", {"ab", "de"});
    if (a["ab"].defined()) parse_actuator(src, a["ab"], "actuators.ab", r.act_ab);
    if (a["de"].defined()) parse_actuator(src, a["de"], "actuators.de", r.act_de);
  }
  return r;
}

namespace {

// Channel names and prefixes: what a CSV header, an HDF5 dataset and a
// Python key all take as they are.
bool identifier(const std::string& s) {
  if (s.empty() || s.size() > 64 || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (const char c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

void check_identifier(const Source& src, const Value& at, const std::string& path, const std::string& s,
                      const std::string& what) {
  if (!identifier(s))
    src.fail(at, path,
             what + ", '" + s +
                 "', is not a channel name (letters, digits and '_', not starting with a digit, at most 64); "
                 "give one with `channel`");
}

std::string chain_text(const RobotModel& m) {
  std::string s = m.base_link;
  for (const auto& j : m.chain) s += " -> " + j.child;
  return s;
}

std::vector<RobotJoint> sidecar_chain(const Source& src, const Value& root, const UrdfTree& t, RobotModel& m) {
  const Value& eecp = required(src, root, "", "eecp");
  check_keys(src, eecp, "eecp", {"link", "offset"});
  m.eecp_link = value_string(src, required(src, eecp, "eecp", "link"), "eecp.link");
  std::vector<std::string> names;
  for (const auto& [n, line] : t.links) names.push_back(n);
  if (!t.links.count(m.eecp_link))
    src.fail(eecp["link"], "eecp.link",
             "no link '" + m.eecp_link + "' in " + t.file + did_you_mean(m.eecp_link, names));
  if (const Value& off = eecp["offset"]; off.defined()) {
    if (!off.is_list() || off.size() != 3) src.fail(off, "eecp.offset", "expected [x, y, z] in m");
    for (size_t i = 0; i < 3; ++i) {
      m.eecp_offset[i] = value_number(src, off[i], "eecp.offset[" + std::to_string(i) + "]");
      if (std::fabs(m.eecp_offset[i]) > kMaxLength)
        src.fail(off[i], "eecp.offset[" + std::to_string(i) + "]", "an offset of more than 100 m");
    }
  }
  m.base_link = t.root;
  if (const Value& b = root["base_link"]; b.defined()) {
    m.base_link = value_string(src, b, "base_link");
    if (!t.links.count(m.base_link))
      src.fail(b, "base_link", "no link '" + m.base_link + "' in " + t.file + did_you_mean(m.base_link, names));
  }
  try {
    return urdf_chain(t, m.base_link, m.eecp_link);
  } catch (const ConfigError& e) {
    src.fail(eecp["link"], "eecp.link", e.what());
  }
}

// A mimic joint takes its value from a channelled joint on the chain;
// refused at its URDF line where that joint is not one.
void check_mimic(const RobotModel& m, const RobotJoint& j) {
  const auto master =
      std::find_if(m.chain.begin(), m.chain.end(), [&](const RobotJoint& c) { return c.name == j.mimic; });
  if (master == m.chain.end() || !master->channelled())
    Source{m.urdf_file, {}}.fail(
        Loc{j.line, 0}, "joint '" + j.name + "'.mimic",
        "it takes its value from joint '" + j.mimic + "', which is " +
            (master == m.chain.end() ? "not on the chain " + chain_text(m)
                                     : std::string(master->type == JointType::kFixed ? "fixed" : "a mimic too")) +
            ": no channel gives it");
}

// Each channelled joint's channel: its name, or `joints: {NAME: {channel: C}}`.
void bind_joints(const Source& src, const Value& root, RobotModel& m) {
  const Value& js = root["joints"];
  std::vector<std::string> moving;
  for (const auto& j : m.chain)
    if (j.channelled()) moving.push_back(j.name);
  if (js.defined()) {
    if (!js.is_map()) src.fail(js, "joints", "expected a map of joint name to {channel: NAME}");
    for (size_t i = 0; i < js.size(); ++i)
      if (std::find(moving.begin(), moving.end(), js.keys[i]) == moving.end())
        src.fail(js.key_loc(js.keys[i]), "joints." + js.keys[i],
                 "not a moving joint on the chain " + chain_text(m) + did_you_mean(js.keys[i], moving));
  }
  for (auto& j : m.chain) {
    if (!j.mimic.empty()) check_mimic(m, j);
    if (!j.channelled()) continue;
    const std::string path = "joints." + j.name;
    j.channel = j.name;
    const Value& b = js[j.name];
    if (b.defined()) {
      check_keys(src, b, path, {"channel"});
      j.channel = value_string(src, required(src, b, path, "channel"), join(path, "channel"));
    }
    check_identifier(src, b.defined() ? b : root, path, j.channel, "the channel of joint '" + j.name + "'");
  }
}

void parse_flexible(const Source& src, const Value& root, const UrdfTree& t, RobotModel& m) {
  const Value& fl = root["flexible"];
  if (!fl.defined()) return;  // a rigid arm
  if (!fl.is_map()) src.fail(fl, "flexible", "expected a map of URDF link name to its gages");
  for (size_t i = 0; i < fl.size(); ++i) {
    const std::string& name = fl.keys[i];
    const std::string path = "flexible." + name;
    const Value& v = fl.items[i];
    size_t k = 0;
    while (k < m.chain.size() && m.chain[k].child != name) ++k;
    if (k == m.chain.size()) {
      std::vector<std::string> on;
      for (const auto& j : m.chain) on.push_back(j.child);
      src.fail(
          fl.key_loc(name), path,
          (t.links.count(name) ? "link '" + name + "' is not on the chain " : "no link '" + name + "' on the chain ") +
              chain_text(m) + did_you_mean(name, on));
    }
    FlexibleLink f;
    f.link = name;
    f.joint = k;
    if (!v.is_map()) src.fail(v, path, "expected a map: {gage_sets, rosette_x, section, ...}");
    // The beam ends at the next joint on the chain, or at the EECP.
    const bool to_eecp = k + 1 == m.chain.size();
    const double* tip = to_eecp ? m.eecp_offset : m.chain[k + 1].xyz;
    const std::string tip_name = to_eecp ? "the EECP" : "the next joint '" + m.chain[k + 1].name + "'";
    const double span = beam_frame(src, v, path, tip, tip_name, f);
    parse_link(src, v, path, f.geometry,
               {"length", "gage_sets", "rosette_x", "section", "material", "next_joint", "channel", "axis", "face_y"},
               span, &f.torsion_given);
    beam_lever(src, v, path, tip, tip_name, f);
    f.material = m.material;
    parse_material(src, v["material"], join(path, "material"), f.material);
    beam_mass(t, m.chain[k], f);
    const bool next_revolute = k + 1 < m.chain.size() && m.chain[k + 1].type == JointType::kRevolute;
    f.pinned = false;  // a motor in the joint: its encoder reads against the bent tip
    if (const Value& nj = v["next_joint"]; nj.defined()) {
      const std::string s = value_string(src, nj, join(path, "next_joint"));
      if (s != "pinned" && s != "rigid") src.fail(nj, join(path, "next_joint"), "expected 'pinned' or 'rigid'");
      if (s == "pinned" && !next_revolute)
        src.fail(nj, join(path, "next_joint"), "pinned needs a revolute joint at the link's tip");
      f.pinned = s == "pinned";
    }
    f.prefix = v["channel"].defined() ? value_string(src, v["channel"], join(path, "channel")) : name;
    check_identifier(src, v, path, f.prefix, "the channel prefix of link '" + name + "'");
    m.flexible.push_back(f);
  }
  std::sort(m.flexible.begin(), m.flexible.end(),
            [](const FlexibleLink& a, const FlexibleLink& b) { return a.joint < b.joint; });
}

void parse_actuators(const Source& src, const Value& root, RobotModel& m) {
  const Value& as = root["actuators"];
  if (!as.defined()) return;
  if (!as.is_map()) src.fail(as, "actuators", "expected a map of actuator name to {joint, a, b, psi0, sign}");
  for (size_t i = 0; i < as.size(); ++i) {
    const std::string path = "actuators." + as.keys[i];
    const Value& v = as.items[i];
    check_identifier(src, v, path, "act_" + as.keys[i], "the channel of actuator '" + as.keys[i] + "'");
    RobotActuator a;
    a.name = as.keys[i];
    if (!v.is_map()) src.fail(v, path, "expected {joint, a, b, psi0, sign}");
    a.joint = value_string(src, required(src, v, path, "joint"), join(path, "joint"));
    const auto j = std::find_if(m.chain.begin(), m.chain.end(), [&](const RobotJoint& c) { return c.name == a.joint; });
    if (j == m.chain.end() || j->type != JointType::kRevolute || !j->channelled())
      src.fail(v["joint"], join(path, "joint"),
               "an actuator turns a revolute joint on the chain that has a channel; '" + a.joint + "' is not one");
    parse_actuator(src, v, path, a.geometry, {"joint", "a", "b", "psi0", "sign"});
    m.actuators.push_back(a);
  }
}

}  // namespace

RobotModel parse_sidecar(const Value& root, const Source& src) {
  check_document(src, root, "robot file",
                 {"urdf", "name", "description", "base_link", "eecp", "flexible", "material", "joints", "actuators",
                  "frames", "up"});
  RobotModel m;
  const Value& u = required(src, root, "", "urdf");
  const std::string rel = value_string(src, u, "urdf");
  const fs::path up = fs::path(rel).is_absolute() ? fs::path(rel) : fs::path(src.file).parent_path() / rel;
  m.urdf_file = up.string();
  if (const std::string why = not_a_regular_file(m.urdf_file); !why.empty())
    src.fail(u, "urdf", "URDF file '" + m.urdf_file + "' " + why);
  const UrdfTree t = read_urdf(m.urdf_file);
  m.urdf_sha256 = sha256_hex(t.text);  // of the text read, not of the file read again
  m.name = root["name"].defined() ? value_string(src, root["name"], "name") : t.name;
  parse_material(src, root["material"], "material", m.material);
  m.chain = sidecar_chain(src, root, t, m);
  m.ignored = urdf_off_chain(t, m.chain, m.base_link);
  bind_joints(src, root, m);
  chain_masses(t, m);
  parse_flexible(src, root, t, m);
  parse_actuators(src, root, m);
  parse_frames(src, root["frames"], m);
  parse_up(src, root["up"], m);
  check_channel_names(src, root, m);
  return m;
}

RobotModel load_robot_model(const std::string& path, std::string* text) {
  const std::string body = read_config_file(path, "robot file");
  const YamlDocument doc = parse_yaml(body, path);
  if (doc.root.is_map() && doc.root["urdf"].defined()) {
    RobotModel m = parse_sidecar(doc.root, doc.src);
    // The robot's identity (what a calibration file's sha256 is of) is
    // both files: the URDF's digest follows the sidecar as a comment.
    if (text) *text = body + "\n# urdf sha256: " + m.urdf_sha256 + "\n";
    return m;
  }
  static std::mutex noticed_lock;  // once per file and process: a graph, its reloads, its tools
  static std::set<std::string> noticed;
  if (const std::lock_guard<std::mutex> hold(noticed_lock); noticed.insert(path).second)
    std::fprintf(stderr, "%s\n", paper_form_notice(path).c_str());
  RobotModel m = model_of_paper_robot(parse_robot(doc.root, doc.src));
  if (const Value& n = doc.root["name"]; n.defined()) m.name = value_string(doc.src, n, "name");
  parse_frames(doc.src, doc.root["frames"], m);
  if (text) *text = body;
  return m;
}

std::string abi1_refusal(const std::string& robot_file, const std::string& why) {
  return robot_file + ": this arm is not the shape of the paper's (yaw, shoulder, elbow, fixed wrist; links 2 and 3 " +
         "flexible), which is all plugins of ABI 1.x know: " + why;
}

sf_paper_arm load_paper_arm(const std::string& path, std::string* text) {
  const RobotAbi r(load_robot_model(path, text));
  if (!r.paper()) throw ConfigError(abi1_refusal(path, r.why_not_paper()));
  return *r.paper();
}

}  // namespace sf
