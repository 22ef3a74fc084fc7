// SPDX-License-Identifier: Apache-2.0
// URDF files through urdfdom (Debian's liburdfdom-dev): urdfdom decides
// what a valid URDF is and builds the tree; the numbers of each joint are
// read from the same TinyXML document urdfdom reads, as written (urdfdom
// keeps an origin's rpy only as a quaternion, and turning it back would
// not give the file's angle to the last bit), with the line of each
// element for messages.
#include "robot_urdf.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "core/src/files.hpp"
#include "core/src/value.hpp"

namespace sf {
namespace {

// TinyXML parses recursively: a file of a million nested elements would
// exhaust the stack. A URDF nests five deep; refuse anything past this
// before either parser sees it.
constexpr int kMaxNesting = 64;

int nesting_depth(const std::string& s) {
  int depth = 0, deepest = 0;
  size_t i = 0;
  auto skip_to = [&](const char* end) {
    const size_t at = s.find(end, i);
    i = at == std::string::npos ? s.size() : at + std::char_traits<char>::length(end);
  };
  while (i < s.size()) {
    if (s[i] != '<') {
      ++i;
      continue;
    }
    if (s.compare(i, 4, "<!--") == 0) {
      skip_to("-->");
    } else if (s.compare(i, 9, "<![CDATA[") == 0) {
      skip_to("]]>");
    } else if (i + 1 < s.size() && (s[i + 1] == '?' || s[i + 1] == '!')) {
      skip_to(">");
    } else if (i + 1 < s.size() && s[i + 1] == '/') {
      depth = depth > 0 ? depth - 1 : 0;
      skip_to(">");
    } else {
      // An opening tag: to its '>' outside quotes; "/>" closes it at once.
      char quote = 0;
      size_t j = i + 1;
      for (; j < s.size(); ++j) {
        if (quote) {
          if (s[j] == quote) quote = 0;
        } else if (s[j] == '"' || s[j] == '\'') {
          quote = s[j];
        } else if (s[j] == '>') {
          break;
        }
      }
      const bool empty = j < s.size() && j > i + 1 && s[j - 1] == '/';
      if (!empty) deepest = std::max(deepest, ++depth);
      i = j + 1;
    }
  }
  return deepest;
}

// TinyXML (2.6) steps over a UTF-8 sequence by its lead byte's length,
// past the end of the text when the sequence is cut short or the byte
// lies: a crafted file reads out of bounds. Only whole, valid UTF-8
// without NUL reaches it. "" if so, else what is wrong and where.
std::string utf8_error(const std::string& s, Loc& at) {
  at = {1, 1};
  size_t line_start = 0;
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    at.col = static_cast<int>(i - line_start) + 1;
    if (c == '\n') ++at.line, line_start = i + 1;
    if (c == 0) return "a NUL byte";
    size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (n == 0 || i + n > s.size()) return "bytes that are not UTF-8";
    for (size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return "bytes that are not UTF-8";
    i += n;
  }
  return "";
}

// urdfdom reports through console_bridge; its messages are kept for the
// refusal instead of going to stderr. The handler is process-wide, so
// parses take turns.
class Capture : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN && first_.empty()) first_ = text;
  }
  const std::string& first() const { return first_; }

 private:
  std::string first_;
};

std::mutex& parse_turn() {
  static std::mutex m;
  return m;
}

// Three numbers from an attribute written as URDF writes them ("0 0 1"),
// or `dflt` when it is absent; each within +-`bound` (`unit` says it)
// where a bound is given: an origin no arm has (docs/robots.md) is
// refused here, before the chain composes it into estimates of 1e307 m.
// An axis is a direction, of any size (0: no bound).
void triple(const Source& src, const TiXmlElement* e, const char* attr, const std::string& path, double out[3],
            const double dflt[3], double bound = 0, const char* unit = "") {
  const char* a = e ? e->Attribute(attr) : nullptr;
  if (!a) {
    for (int k = 0; k < 3; ++k) out[k] = dflt[k];
    return;
  }
  std::istringstream in(a);
  std::string w;
  int k = 0;
  while (in >> w) {
    if (k == 3 || !parse_number(w, out[k]))
      src.fail(Loc{e->Row(), e->Column()}, path, std::string(attr) + "=\"" + a + "\": expected three finite numbers");
    ++k;
  }
  if (k != 3)
    src.fail(Loc{e->Row(), e->Column()}, path, std::string(attr) + "=\"" + a + "\": expected three finite numbers");
  for (int i = 0; i < 3 && bound > 0; ++i)
    if (std::fabs(out[i]) > bound)
      src.fail(Loc{e->Row(), e->Column()}, path,
               std::string(attr) + "=\"" + a + "\": each within +-" + short_number(bound) + " " + unit);
}

RobotJoint read_joint(const Source& src, const TiXmlElement* e, const urdf::Joint& uj) {
  RobotJoint j;
  j.name = uj.name;
  j.parent = uj.parent_link_name;
  j.child = uj.child_link_name;
  j.line = e->Row();
  const std::string path = "joint '" + j.name + "'";
  const Loc at{e->Row(), e->Column()};
  switch (uj.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      j.type = JointType::kRevolute;
      break;
    case urdf::Joint::PRISMATIC:
      j.type = JointType::kPrismatic;
      break;
    case urdf::Joint::FIXED:
      j.type = JointType::kFixed;
      break;
    default:
      src.fail(at, path,
               "a floating or planar joint has more than one degree of freedom, which no encoder channel "
               "can give; describe it as revolute, prismatic or fixed joints");
  }
  static constexpr double kZero[3] = {0, 0, 0}, kX[3] = {1, 0, 0};
  const TiXmlElement* origin = e->FirstChildElement("origin");
  triple(src, origin, "xyz", path + ".origin", j.xyz, kZero, 100, "m");
  triple(src, origin, "rpy", path + ".origin", j.rpy, kZero, 1000, "rad");
  const TiXmlElement* axis = e->FirstChildElement("axis");
  triple(src, axis, "xyz", path + ".axis", j.axis, kX);
  // <mimic joint multiplier offset>: its value from another joint's.
  if (const TiXmlElement* mi = e->FirstChildElement("mimic"); mi && j.type != JointType::kFixed) {
    const Loc mat{mi->Row(), mi->Column()};
    const char* of = mi->Attribute("joint");
    if (!of || !*of) src.fail(mat, path + ".mimic", "names no joint (joint=\"...\")");
    j.mimic = of;
    for (auto [attr, out] : {std::pair{"multiplier", &j.mimic_multiplier}, std::pair{"offset", &j.mimic_offset}})
      if (const char* v = mi->Attribute(attr); v && (!parse_number(v, *out) || std::fabs(*out) > 1000))
        src.fail(mat, path + ".mimic", std::string(attr) + "=\"" + v + "\": expected a finite number within +-1000");
  }
  if (j.type != JointType::kFixed) {
    // hypot, not the root of the squares: 1e200 1e200 0 is the direction it
    // says rather than an overflow to zero.
    const double n = std::hypot(j.axis[0], j.axis[1], j.axis[2]);
    if (!(n > 1e-9)) src.fail(axis ? Loc{axis->Row(), axis->Column()} : at, path + ".axis", "an axis of zero length");
    if (n != 1.0)
      for (double& c : j.axis) c /= n;
  }
  return j;
}

// A link's <inertial> mass and centre of mass, as the file writes them
// (urdfdom takes a mass that is no number as 0), within what an arm's
// link has.
void read_inertial(const Source& src, const TiXmlElement* e, const std::string& link, UrdfTree& t) {
  const TiXmlElement* ie = e->FirstChildElement("inertial");
  if (!ie) return;
  const std::string path = "link '" + link + "'.inertial";
  const TiXmlElement* me = ie->FirstChildElement("mass");
  const char* v = me ? me->Attribute("value") : nullptr;
  const Loc at = me ? Loc{me->Row(), me->Column()} : Loc{ie->Row(), ie->Column()};
  UrdfTree::Inertial m;
  if (!v || !parse_number(v, m.mass) || !(m.mass >= 0 && m.mass <= 1e6))
    src.fail(at, path + ".mass",
             std::string("expected <mass value=\"...\"/>, a mass from 0 to 1e6 kg") +
                 (v ? ", found \"" + std::string(v) + "\"" : ""));
  static constexpr double kZero[3] = {0, 0, 0};
  triple(src, ie->FirstChildElement("origin"), "xyz", path + ".origin", m.com, kZero, 100, "m");
  if (m.mass > 0) t.inertials.emplace(link, m);
}

// A revolute or prismatic joint's <limit lower upper>, where it has a
// range (a continuous joint has none; lower = upper reads as none).
void read_limits(const Source& src, const TiXmlElement* e, const urdf::Joint& uj, RobotJoint& j) {
  if (!uj.limits || (uj.type != urdf::Joint::REVOLUTE && uj.type != urdf::Joint::PRISMATIC)) return;
  const double lo = uj.limits->lower, hi = uj.limits->upper;
  const TiXmlElement* le = e->FirstChildElement("limit");
  const Loc at = le ? Loc{le->Row(), le->Column()} : Loc{e->Row(), e->Column()};
  if (!std::isfinite(lo) || !std::isfinite(hi) || std::fabs(lo) > 1000 || std::fabs(hi) > 1000)
    src.fail(at, "joint '" + j.name + "'.limit", "lower and upper within +-1000");
  if (lo > hi)
    src.fail(at, "joint '" + j.name + "'.limit",
             "lower " + short_number(lo) + " is above upper " + short_number(hi) + ": swap them");
  if (lo == hi) return;
  j.limited = true;
  j.lower = lo;
  j.upper = hi;
}

// urdfdom's refusals name no element ("joint limit: no effort"): the
// first <link> or <joint> (of the first 2048) that it refuses alone (a joint between two bare
// links of its parent's and child's names), or null when none is. Called
// with urdfdom's messages captured.
const TiXmlElement* culprit(const TiXmlElement* robot) {
  const auto refused = [](const std::string& body) {
    try {
      return !urdf::parseURDF("<robot name=\"r\">" + body + "</robot>");
    } catch (const std::exception&) {
      return true;
    }
  };
  const auto text = [](const TiXmlElement& e) {
    TiXmlPrinter p;
    e.Accept(&p);
    return std::string(p.CStr());
  };
  const auto attr = [](const std::string& v) {  // as an XML attribute's value
    std::string out;
    for (const char ch : v) out += ch == '&' ? "&amp;" : ch == '<' ? "&lt;" : ch == '"' ? "&quot;" : std::string(1, ch);
    return out;
  };
  const auto link_of = [](const TiXmlElement* e, const char* which) {
    const TiXmlElement* l = e->FirstChildElement(which);
    const char* n = l ? l->Attribute("link") : nullptr;
    return n ? std::string(n) : std::string();
  };
  // At most the first kMaxTried elements: a hostile file of a million
  // would take a million parses to say which is wrong.
  constexpr int kMaxTried = 2048;
  int tried = 0;
  for (const TiXmlElement* e = robot->FirstChildElement(); e && tried < kMaxTried; e = e->NextSiblingElement()) {
    const std::string kind = e->Value();
    if (!e->Attribute("name") || (kind != "link" && kind != "joint")) continue;
    ++tried;
    if (kind == "link" && refused(text(*e))) return e;
    if (kind == "joint") {
      const std::string p = link_of(e, "parent"), c = link_of(e, "child");
      if (p.empty() || c.empty() || p == c) continue;  // urdfdom's message names what is missing
      if (refused("<link name=\"" + attr(p) + "\"/><link name=\"" + attr(c) + "\"/>" + text(*e))) return e;
    }
  }
  return nullptr;
}

// A joint from a link to itself, a link with two parents, or joints that
// lead back to where they start: refused here, at the joint's line, before
// urdfdom (whose tree of shared pointers would then hold itself and never
// be freed). Each link is walked up once: linear in the joints.
void refuse_cycles(const Source& src, const TiXmlElement* robot) {
  struct Up {
    std::string parent;
    const TiXmlElement* joint;
  };
  std::map<std::string, Up> parent;  // child link -> its joint
  auto name_of = [](const TiXmlElement* e) {
    return std::string("joint '") + (e->Attribute("name") ? e->Attribute("name") : "?") + "'";
  };
  for (const TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
    const TiXmlElement* pe = e->FirstChildElement("parent");
    const TiXmlElement* ce = e->FirstChildElement("child");
    const char* p = pe ? pe->Attribute("link") : nullptr;
    const char* c = ce ? ce->Attribute("link") : nullptr;
    if (!p || !c) continue;  // urdfdom says what is missing
    const Loc at{e->Row(), e->Column()};
    if (std::string(p) == c) src.fail(at, name_of(e), std::string("joins link '") + c + "' to itself");
    const auto [it, fresh] = parent.emplace(c, Up{p, e});
    if (!fresh)
      src.fail(at, name_of(e),
               std::string("link '") + c + "' is already the child of " + name_of(it->second.joint) + " (line " +
                   std::to_string(it->second.joint->Row()) + "): a link has one parent");
  }
  std::map<std::string, int> state;  // 1: on the walk now, 2: known to reach a root
  for (const auto& [start, up] : parent) {
    std::vector<std::string> walk;
    std::string at = start;
    while (parent.count(at) && state[at] == 0) {
      state[at] = 1;
      walk.push_back(at);
      at = parent.at(at).parent;
    }
    if (parent.count(at) && state[at] == 1) {
      std::string trail = at;
      for (auto w = walk.rbegin(); w != walk.rend() && *w != at; ++w) trail = *w + " -> " + trail;
      const TiXmlElement* e = parent.at(at).joint;
      src.fail(Loc{e->Row(), e->Column()}, name_of(e), "the joints form a cycle: " + at + " -> " + trail);
    }
    for (const auto& w : walk) state[w] = 2;
  }
}

}  // namespace

UrdfTree read_urdf(const std::string& path) {
  UrdfTree t;
  t.file = path;
  t.text = read_config_file(path, "URDF file");
  const Source src{path, {}};
  Loc bad;
  if (const std::string why = utf8_error(t.text, bad); !why.empty()) src.fail(bad, "", why + ": not a URDF");
  if (nesting_depth(t.text) > kMaxNesting)
    src.fail(Loc{}, "", "elements nested more than " + std::to_string(kMaxNesting) + " deep: not a URDF");
  TiXmlDocument doc;
  doc.Parse(t.text.c_str(), nullptr, TIXML_ENCODING_UTF8);
  const TiXmlElement* robot = doc.FirstChildElement("robot");  // what urdfdom reads
  if (doc.Error() || !robot)
    src.fail(Loc{doc.ErrorRow(), doc.ErrorCol()}, "",
             std::string("not XML: ") + (doc.Error() ? doc.ErrorDesc() : "empty"));
  refuse_cycles(src, robot);
  urdf::ModelInterfaceSharedPtr model;
  {
    const std::lock_guard<std::mutex> turn(parse_turn());
    Capture capture;
    console_bridge::useOutputHandler(&capture);
    try {
      model = urdf::parseURDF(t.text);
    } catch (const std::exception& e) {  // urdfdom throws on some malformed numbers
      console_bridge::restorePreviousOutputHandler();
      src.fail(Loc{}, "", std::string("urdfdom refuses it: ") + e.what());
    }
    if (!model) {
      const std::string why = capture.first().empty() ? std::string("not a URDF") : capture.first();
      const TiXmlElement* at = culprit(robot);
      console_bridge::restorePreviousOutputHandler();
      if (at)
        src.fail(Loc{at->Row(), at->Column()}, std::string(at->Value()) + " '" + at->Attribute("name") + "'",
                 "urdfdom refuses it: " + why);
      src.fail(Loc{}, "", "urdfdom refuses it: " + why);
    }
    console_bridge::restorePreviousOutputHandler();
  }
  t.name = model->getName();
  t.root = model->getRoot() ? model->getRoot()->name : "";
  std::set<std::string> seen;
  for (const TiXmlElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link")) {
    const char* n = e->Attribute("name");
    if (!n) continue;
    t.links.emplace(n, e->Row());
    if (model->getLink(n)) read_inertial(src, e, n, t);
  }
  for (const TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
    const char* n = e->Attribute("name");
    if (!n || !seen.insert(n).second) continue;  // urdfdom refuses both; kept safe regardless
    const urdf::JointConstSharedPtr uj = model->getJoint(n);
    if (!uj) continue;
    t.joints.push_back(read_joint(src, e, *uj));
    read_limits(src, e, *uj, t.joints.back());
  }
  return t;
}

std::vector<RobotJoint> urdf_chain(const UrdfTree& t, const std::string& base, const std::string& tip) {
  std::vector<RobotJoint> chain;
  std::string at = tip;
  // Each step goes to a parent; urdfdom has refused a link with two
  // parents and a tree without a root, so this ends within joints.size().
  while (at != base) {
    const RobotJoint* up = nullptr;
    for (const auto& j : t.joints)
      if (j.child == at) up = &j;
    if (!up || chain.size() > t.joints.size())
      throw ConfigError(t.file + ": link '" + tip + "' does not descend from the base link '" + base +
                        "': no serial chain joins them");
    chain.push_back(*up);
    at = up->parent;
  }
  return {chain.rbegin(), chain.rend()};
}

std::vector<std::string> urdf_off_chain(const UrdfTree& t, const std::vector<RobotJoint>& chain,
                                        const std::string& base) {
  std::set<std::string> on{base};
  for (const auto& j : chain) on.insert(j.child);
  std::vector<std::string> out;
  for (const auto& [name, line] : t.links)
    if (!on.count(name)) out.push_back(name);
  return out;
}

}  // namespace sf
