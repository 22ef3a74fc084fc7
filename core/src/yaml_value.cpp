// SPDX-License-Identifier: Apache-2.0
#include "yaml_value.hpp"

#include <yaml-cpp/yaml.h>

namespace sf {
namespace {

// Far beyond any real graph or robot file; the bounds keep a hostile
// document (deep nesting, aliases expanding exponentially) from exhausting
// the stack or the memory.
constexpr int kMaxDepth = 64;
constexpr size_t kMaxValues = 200'000;

Loc loc_of(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? Loc{m.line + 1, m.column + 1} : Loc{};
}

// The plain token a null was written as: tells `null` (a plugin's name)
// from a missing value, which YAML both reads as null.
std::string raw_token(const YAML::Node& n, const std::string& text) {
  const YAML::Mark m = n.Mark();
  if (m.pos < 0 || static_cast<size_t>(m.pos) >= text.size()) return "";
  size_t end = static_cast<size_t>(m.pos);
  while (end < text.size() && std::string(",}] \t\r\n#").find(text[end]) == std::string::npos) ++end;
  return text.substr(static_cast<size_t>(m.pos), end - static_cast<size_t>(m.pos));
}

struct Converter {
  const std::string& text;
  const std::string& file;
  size_t values = 0;

  [[noreturn]] void fail(Loc at, const std::string& path, const std::string& what) const {
    throw ConfigError(file + ":" + std::to_string(at.line) + ":" + std::to_string(at.col) + ": " +
                      (path.empty() ? "" : path + ": ") + what);
  }

  Value convert(const YAML::Node& n, const std::string& path, int depth) {
    Value v;
    v.loc = loc_of(n);
    if (depth > kMaxDepth) fail(v.loc, path, "nested deeper than " + std::to_string(kMaxDepth) + " levels");
    if (++values > kMaxValues)
      fail(v.loc, path, "more than " + std::to_string(kMaxValues) + " values (with aliases expanded)");
    switch (n.Type()) {
      case YAML::NodeType::Undefined:
        v.kind = Value::Kind::kUndefined;
        break;
      case YAML::NodeType::Null:
        v.kind = Value::Kind::kNull;
        v.text = raw_token(n, text);
        break;
      case YAML::NodeType::Scalar:
        v.kind = Value::Kind::kScalar;
        v.text = n.Scalar();
        break;
      case YAML::NodeType::Sequence: {
        v.kind = Value::Kind::kList;
        size_t i = 0;
        for (const auto& e : n) v.items.push_back(convert(e, path + "[" + std::to_string(i++) + "]", depth + 1));
        break;
      }
      case YAML::NodeType::Map:
        v.kind = Value::Kind::kMap;
        for (const auto& kv : n) {
          const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "";
          const std::string kp = path.empty() ? key : path + "." + key;
          // YAML keeps one of two equal keys and drops the other unseen:
          // refuse both, naming each line.
          for (size_t k = 0; k < v.keys.size(); ++k)
            if (v.keys[k] == key)
              fail(loc_of(kv.first), kp,
                   "key '" + key + "' given twice, here and at line " + std::to_string(v.key_locs[k].line) +
                       " column " + std::to_string(v.key_locs[k].col) + " (YAML would keep only one)");
          v.keys.push_back(key);
          v.key_locs.push_back(loc_of(kv.first));
          v.items.push_back(convert(kv.second, kp, depth + 1));
        }
        break;
    }
    return v;
  }
};

// Parses "a.b.c=value" into the YAML tree.
void apply_override(YAML::Node& root, const std::string& assignment, std::set<std::string>& overridden) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set " + assignment +
                      ": expected KEY=VALUE with KEY a dotted path such as nodes.acquire.rate_hz");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  const std::vector<std::string> parts = split_keep_empty(key, '.');
  for (const auto& p : parts)
    if (p.empty()) throw ConfigError("--set " + assignment + ": empty component in key path '" + key + "'");
  YAML::Node cur;
  cur.reset(root);
  std::string sofar;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    sofar += (sofar.empty() ? "" : ".") + parts[i];
    if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap())
      throw ConfigError("--set " + assignment + ": '" + sofar + "' is not a map");
    YAML::Node next = cur[parts[i]];
    cur.reset(next);
  }
  YAML::Node v;
  try {
    v = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ConfigError("--set " + assignment + ": value is not valid YAML: " + e.msg);
  }
  if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap())
    throw ConfigError("--set " + assignment + ": '" + sofar + "' is not a map");
  cur[parts.back()] = v;
  overridden.insert(key);
}

}  // namespace

YamlDocument parse_yaml(const std::string& text, const std::string& file, const std::vector<std::string>& overrides) {
  YamlDocument doc;
  doc.src.file = file;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(file + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) + ": " +
                      e.msg);
  }
  // A document that is not a map is refused by its reader, --set or not.
  if (root.IsMap())
    for (const auto& o : overrides) apply_override(root, o, doc.src.overridden);
  Converter c{text, file};
  doc.root = c.convert(root, "", 0);  // first: its bounds hold for the emitter too
  YAML::Emitter e;
  e << root;
  doc.resolved_yaml = e.c_str();
  return doc;
}

}  // namespace sf
