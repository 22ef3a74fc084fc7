// SPDX-License-Identifier: Apache-2.0
// strainflow plugin SDK: a node's parameters as its constructor receives
// them (sf::Params), typed by the host (ABI 1.6) or, where a value comes as
// text only, read from the text by the same rules.
#pragma once

#include <strainflow/abi.h>

#include <cstdint>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sf {

// The pieces of a comma-separated (or `sep`-separated) string, empty
// pieces dropped: "a,,b," is {a, b}.
inline std::vector<std::string> split_nonempty(const std::string& s, char sep = ',') {
  std::vector<std::string> out;
  size_t p = 0;
  while (p < s.size()) {
    const size_t c = s.find(sep, p);
    const std::string item = s.substr(p, c == std::string::npos ? std::string::npos : c - p);
    if (!item.empty()) out.push_back(item);
    if (c == std::string::npos) break;
    p = c + 1;
  }
  return out;
}

// One entry of a map parameter (SF_PARAM_MAP), in the graph's order: its
// name and its fields (a scalar entry has one field with an empty key).
struct MapEntry {
  std::string name;
  std::vector<std::pair<std::string, std::string>> fields;
  const std::string* find(const std::string& key) const {
    for (const auto& f : fields)
      if (f.first == key) return &f.second;
    return nullptr;
  }
};

// ABI 1.2's text form of a map, one line per entry: "name\tkey=value...".
inline std::vector<MapEntry> parse_map_text(const std::string& text) {
  std::vector<MapEntry> out;
  size_t p = 0;
  while (p < text.size()) {
    size_t nl = text.find('\n', p);
    if (nl == std::string::npos) nl = text.size();
    const std::string line = text.substr(p, nl - p);
    p = nl + 1;
    if (line.empty()) continue;
    MapEntry e;
    size_t q = line.find('\t');
    e.name = line.substr(0, q);
    while (q != std::string::npos) {
      const size_t start = q + 1;
      q = line.find('\t', start);
      const std::string f = line.substr(start, q == std::string::npos ? std::string::npos : q - start);
      const size_t eq = f.find('=');
      e.fields.emplace_back(f.substr(0, eq), eq == std::string::npos ? "" : f.substr(eq + 1));
    }
    out.push_back(std::move(e));
  }
  return out;
}

// A plugin's refusal of one parameter: thrown from a constructor, it
// reaches the host with the key path (relative to the node, such as
// "channel_map.AI0.unit") as a field of its own, and the user sees the
// message at that key's line in the graph.
class ParamError : public std::invalid_argument {
 public:
  ParamError(std::string key, const std::string& what) : std::invalid_argument(what), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

// Validated parameter values. The host has already checked type, range and
// choices against the schema and filled in defaults, so a missing key here is
// a programming error in the plugin (its schema lacks the name). From a host
// of ABI 1.6 a number arrives as the number the host read; the text reading
// below is for values given as text (set(), and the text constructors).
class Params {
 public:
  Params() = default;
  // ABI 1.0-1.2: text only.
  Params(const sf_kv* kv, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) values_[kv[i].key].text = kv[i].value;
  }
  // ABI 1.3: text and structured values.
  Params(const sf_kv* kv, const sf_value* v, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) values_[kv[i].key] = structured(kv[i].value, v[i]);
  }
  // ABI 1.6: typed values.
  Params(const sf_param* p, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) {
      Entry& e = values_[p[i].key] = structured(p[i].text, p[i].value);
      e.typed = p[i].flags;
      e.number = p[i].number;
      e.integer = p[i].integer;
    }
  }
  void set(const std::string& k, const std::string& v) { values_[k] = Entry{v, false, {}, {}}; }
  bool has(const std::string& k) const { return values_.count(k) != 0; }
  const std::string& str(const std::string& k) const { return entry(k).text; }
  // A list parameter's names (SF_PARAM_LIST).
  std::vector<std::string> list(const std::string& k) const {
    const Entry& e = entry(k);
    return e.structured ? e.list : split_nonempty(e.text);
  }
  // A map parameter's entries (SF_PARAM_MAP).
  std::vector<MapEntry> map(const std::string& k) const {
    const Entry& e = entry(k);
    return e.structured ? e.map : parse_map_text(e.text);
  }
  bool is_max(const std::string& k) const {
    const Entry& e = entry(k);
    return (e.typed & SF_TYPED_MAX) || e.text == "max";
  }
  double num(const std::string& k) const {
    const Entry& e = entry(k);
    if (e.typed & SF_TYPED_NUMBER) return e.number;
    char* end = nullptr;
    const double v = std::strtod(e.text.c_str(), &end);
    if (end == e.text.c_str() || *end != '\0') throw ParamError(k, "expected a number, found '" + e.text + "'");
    return v;
  }
  long long integer(const std::string& k) const {
    const Entry& e = entry(k);
    if (e.typed & SF_TYPED_INTEGER) return e.integer;
    char* end = nullptr;
    const long long v = std::strtoll(e.text.c_str(), &end, 10);
    if (end == e.text.c_str() || *end != '\0') throw ParamError(k, "expected an integer, found '" + e.text + "'");
    return v;
  }
  bool flag(const std::string& k) const {
    const Entry& e = entry(k);
    if (e.typed & SF_TYPED_BOOL) return e.integer != 0;
    const std::string& s = e.text;
    if (s == "true" || s == "1" || s == "yes" || s == "on") return true;
    if (s == "false" || s == "0" || s == "no" || s == "off") return false;
    throw ParamError(k, "expected true or false, found '" + s + "'");
  }

 private:
  struct Entry {
    std::string text;
    bool structured = false;  // list and map below are the host's own (ABI 1.3)
    std::vector<std::string> list;
    std::vector<MapEntry> map;
    uint32_t typed = 0;  // SF_TYPED_*: which of number and integer hold the value (ABI 1.6)
    double number = 0;
    long long integer = 0;
  };
  static Entry structured(const char* text, const sf_value& v) {
    Entry e;
    e.text = text;
    e.structured = true;
    for (uint32_t k = 0; v.kind != SF_VALUE_SCALAR && k < v.n; ++k) {
      const sf_value& item = v.items[k];
      if (v.kind == SF_VALUE_LIST) {
        e.list.emplace_back(item.text ? item.text : "");
        continue;
      }
      MapEntry m{v.keys[k], {}};
      if (item.kind == SF_VALUE_MAP)
        for (uint32_t f = 0; f < item.n; ++f) m.fields.emplace_back(item.keys[f], item.items[f].text);
      else
        m.fields.emplace_back("", item.text ? item.text : "");
      e.map.push_back(std::move(m));
    }
    return e;
  }
  const Entry& entry(const std::string& k) const {
    auto it = values_.find(k);
    if (it == values_.end()) throw std::invalid_argument("parameter '" + k + "' is not set");
    return it->second;
  }
  std::map<std::string, Entry> values_;
};

}  // namespace sf
