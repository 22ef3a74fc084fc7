// Configuration errors: every message says which file, line, column and key
// path is wrong, what was expected and what was found.
#pragma once

#include <yaml-cpp/yaml.h>

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where a YAML document came from, and which key paths were replaced on the
// command line (their marks point into the --set text, not the file).
struct YamlSource {
  std::string file;
  std::set<std::string> overridden;
  std::string text;  // the document, for raw() (empty if not kept)

  // The plain token a node was parsed from: tells `null` (a plugin's name)
  // from a missing value, both of which YAML reads as null.
  std::string raw(const YAML::Node& n) const;

  std::string where(const YAML::Node& n, const std::string& path) const;
  [[noreturn]] void fail(const YAML::Node& n, const std::string& path, const std::string& what) const;
};

// The candidate nearest to `word` by edit distance, or "" if none is close.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates);
std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates);

// Scalar readers with the error message built in.
double yaml_number(const YamlSource& src, const YAML::Node& n, const std::string& path);
long long yaml_integer(const YamlSource& src, const YAML::Node& n, const std::string& path);
std::string yaml_string(const YamlSource& src, const YAML::Node& n, const std::string& path);
std::string describe(const YAML::Node& n);  // "a map", "the list [..]", "'abc'"

// Parses a whole-string number; false if `s` is not one.
bool parse_number(const std::string& s, double& out);
bool parse_integer(const std::string& s, long long& out);

}  // namespace sf
