// SPDX-License-Identifier: Apache-2.0
// A configuration document as plain data: every value with where it came
// from, so that any later step can say "file:line:col: key.path: what".
// The graph and robot parsers build these from YAML (yaml_value.cpp, the
// only place that includes yaml-cpp); everything after works on Value.
#pragma once

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// 1-based line and column in the document; 0 when unknown.
struct Loc {
  int line = 0, col = 0;
};

struct Value {
  enum class Kind { kUndefined, kNull, kScalar, kList, kMap };
  Kind kind = Kind::kUndefined;
  std::string text;               // a scalar's text; for a null, the token it was written as ("", "~", "null")
  Loc loc;                        // where the value starts
  std::vector<Value> items;       // list items, or map values
  std::vector<std::string> keys;  // map keys, parallel to items, in document order
  std::vector<Loc> key_locs;      // where each key stands

  bool defined() const { return kind != Kind::kUndefined; }
  bool is_null() const { return kind == Kind::kNull; }
  bool is_scalar() const { return kind == Kind::kScalar; }
  bool is_list() const { return kind == Kind::kList; }
  bool is_map() const { return kind == Kind::kMap; }
  size_t size() const { return items.size(); }
  const Value& operator[](size_t i) const { return items.at(i); }
  // A map's value under `key` (the first, if written twice); an undefined
  // Value when absent or when this is not a map.
  const Value& operator[](const std::string& key) const;
  const Value* find(const std::string& key) const;
  Loc key_loc(const std::string& key) const;  // where `key` stands (the map's own loc if absent)
};

// "nothing", "a map", "a list", "'abc'": what a message says was found.
std::string describe(const Value& v);

// Where a document came from, and which key paths were replaced on the
// command line (errors under those name the --set, not the file).
struct Source {
  std::string file;
  std::set<std::string> overridden;

  std::string where(Loc at, const std::string& path) const;
  [[noreturn]] void fail(Loc at, const std::string& path, const std::string& what) const;
  [[noreturn]] void fail(const Value& v, const std::string& path, const std::string& what) const {
    fail(v.loc, path, what);
  }
};

// Scalar readers with the error message built in.
double value_number(const Source& src, const Value& v, const std::string& path);
long long value_integer(const Source& src, const Value& v, const std::string& path);
std::string value_string(const Source& src, const Value& v, const std::string& path);
// Refuses any key of `map` not in `valid`, suggesting the nearest.
void check_keys(const Source& src, const Value& map, const std::string& path, const std::vector<std::string>& valid);
// A file's top level: a map with at least one of `valid`'s keys, then
// check_keys. Else the file is not a `what` at all, and the refusal names
// the file and says so without quoting a word of it (it may be any file:
// --set robot=/etc/shadow).
void check_document(const Source& src, const Value& root, const std::string& what,
                    const std::vector<std::string>& valid);

// The candidate nearest to `word` by edit distance, or "" if none is close.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates);
// " (did you mean 'x'?); valid: a, b, c"
std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates);

// Parses a whole-string number; false if `s` is not one (or not finite).
bool parse_number(const std::string& s, double& out);
bool parse_integer(const std::string& s, long long& out);

// The pieces of `s` between separators, empty pieces kept ("a..b" has
// three): for key paths, where an empty piece is an error to report.
std::vector<std::string> split_keep_empty(const std::string& s, char sep);

}  // namespace sf
