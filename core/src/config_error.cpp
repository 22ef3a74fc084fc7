#include "config_error.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace sf {

std::string YamlSource::where(const YAML::Node& n, const std::string& path) const {
  for (const auto& o : overridden) {
    if (path == o || path.rfind(o + ".", 0) == 0) return "--set " + o;
  }
  std::string s = file;
  if (n.IsDefined()) {
    const YAML::Mark m = n.Mark();
    if (m.line >= 0) s += ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  }
  return s;
}

void YamlSource::fail(const YAML::Node& n, const std::string& path, const std::string& what) const {
  throw ConfigError(where(n, path) + ": " + (path.empty() ? "" : path + ": ") + what);
}

std::string YamlSource::raw(const YAML::Node& n) const {
  if (!n.IsDefined() || text.empty()) return "";
  const YAML::Mark m = n.Mark();
  if (m.pos < 0 || static_cast<size_t>(m.pos) >= text.size()) return "";
  size_t end = static_cast<size_t>(m.pos);
  while (end < text.size() && std::string(",}] \t\r\n#").find(text[end]) == std::string::npos) ++end;
  return text.substr(static_cast<size_t>(m.pos), end - static_cast<size_t>(m.pos));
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

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) return "a list";
  return "'" + n.Scalar() + "'";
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

double yaml_number(const YamlSource& src, const YAML::Node& n, const std::string& path) {
  double v = 0;
  if (!n.IsScalar() || !parse_number(n.Scalar(), v)) src.fail(n, path, "expected a number, found " + describe(n));
  return v;
}

long long yaml_integer(const YamlSource& src, const YAML::Node& n, const std::string& path) {
  long long v = 0;
  if (!n.IsScalar() || !parse_integer(n.Scalar(), v))
    src.fail(n, path, "expected an integer, found " + describe(n));
  return v;
}

std::string yaml_string(const YamlSource& src, const YAML::Node& n, const std::string& path) {
  if (!n.IsScalar()) src.fail(n, path, "expected a string, found " + describe(n));
  return n.Scalar();
}

}  // namespace sf
