// SPDX-License-Identifier: Apache-2.0
#include "value.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace sf {

namespace {
const Value kUndefined{};
}

const Value* Value::find(const std::string& key) const {
  if (kind != Kind::kMap) return nullptr;
  for (size_t i = 0; i < keys.size(); ++i)
    if (keys[i] == key) return &items[i];
  return nullptr;
}

const Value& Value::operator[](const std::string& key) const {
  const Value* v = find(key);
  return v ? *v : kUndefined;
}

Loc Value::key_loc(const std::string& key) const {
  for (size_t i = 0; i < keys.size(); ++i)
    if (keys[i] == key) return key_locs[i];
  return loc;
}

std::string describe(const Value& v) {
  switch (v.kind) {
    case Value::Kind::kUndefined:
    case Value::Kind::kNull:
      return "nothing";
    case Value::Kind::kMap:
      return "a map";
    case Value::Kind::kList:
      return "a list";
    case Value::Kind::kScalar:
      break;
  }
  // Not a file's whole line: a value is quoted to 80 characters at most.
  return "'" + (v.text.size() > 80 ? v.text.substr(0, 77) + "..." : v.text) + "'";
}

std::string Source::where(Loc at, const std::string& path) const {
  for (const auto& o : overridden)
    if (path == o || path.rfind(o + ".", 0) == 0) return "--set " + o;
  std::string s = file;
  if (at.line > 0) s += ":" + std::to_string(at.line) + ":" + std::to_string(at.col);
  return s;
}

void Source::fail(Loc at, const std::string& path, const std::string& what) const {
  throw ConfigError(where(at, path) + ": " + (path.empty() ? "" : path + ": ") + what);
}

double value_number(const Source& src, const Value& v, const std::string& path) {
  double x = 0;
  if (!v.is_scalar() || !parse_number(v.text, x)) src.fail(v, path, "expected a number, found " + describe(v));
  return x;
}

long long value_integer(const Source& src, const Value& v, const std::string& path) {
  long long x = 0;
  if (!v.is_scalar() || !parse_integer(v.text, x)) src.fail(v, path, "expected an integer, found " + describe(v));
  return x;
}

std::string value_string(const Source& src, const Value& v, const std::string& path) {
  if (!v.is_scalar()) src.fail(v, path, "expected a string, found " + describe(v));
  return v.text;
}

void check_keys(const Source& src, const Value& map, const std::string& path, const std::vector<std::string>& valid) {
  if (!map.is_map()) src.fail(map, path, "expected a map, found " + describe(map));
  for (size_t i = 0; i < map.keys.size(); ++i) {
    const std::string& k = map.keys[i];
    if (std::find(valid.begin(), valid.end(), k) == valid.end())
      src.fail(map.key_locs[i], path.empty() ? k : path + "." + k, "unknown key '" + k + "'" + did_you_mean(k, valid));
  }
}

void check_document(const Source& src, const Value& root, const std::string& what,
                    const std::vector<std::string>& valid) {
  bool known = false;
  for (const auto& k : root.keys) known |= std::find(valid.begin(), valid.end(), k) != valid.end();
  if (!root.is_map() || !known) {
    std::string keys;
    for (size_t i = 0; i < valid.size() && i < 4; ++i) keys += (i ? ", " : "") + valid[i];
    const std::string found = root.is_map() ? "a map none of whose " + std::to_string(root.keys.size()) + " keys is one"
                              : root.is_list()   ? "a list"
                              : root.is_scalar() ? "text"
                                                 : "nothing";
    throw ConfigError(src.file + ": not a " + what + " (a YAML map with keys such as " + keys + "); found " + found);
  }
  check_keys(src, root, "", valid);
}

static size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_d = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    const size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string n = nearest(word, candidates);
  std::string s;
  if (!n.empty()) s = " (did you mean '" + n + "'?)";
  std::string all;
  for (const auto& c : candidates) all += (all.empty() ? "" : ", ") + c;
  return s + "; valid: " + all;
}

bool parse_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && errno != ERANGE && std::isfinite(out);
}

bool parse_integer(const std::string& s, long long& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(s.c_str(), &end, 10);
  return end != s.c_str() && *end == '\0' && errno != ERANGE;
}

std::vector<std::string> split_keep_empty(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string p; std::getline(ss, p, sep);) out.push_back(p);
  return out;
}

}  // namespace sf
