// SPDX-License-Identifier: Apache-2.0
// strainflow plugin SDK: a plugin is one class plus STRAINFLOW_PLUGIN(...).
//
// The class derives from sf::Node and overrides what its kind needs
// (read() for drivers, process() for stages and sinks). Its constructor takes
// (const sf::Params&, const sf_robot&) and may throw: the message reaches the
// user through the loader. The trampolines below catch every exception, so
// none crosses the C boundary of abi.h.
#pragma once

#include <strainflow/abi.h>

#include <time.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <map>
#include <stdexcept>
#include <string>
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
// a programming error in the plugin (its schema lacks the name).
class Params {
 public:
  Params() = default;
  // ABI 1.0-1.2: text only.
  Params(const sf_kv* kv, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) values_[kv[i].key].text = kv[i].value;
  }
  // ABI 1.3: text and structured values.
  Params(const sf_kv* kv, const sf_value* v, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) {
      Entry& e = values_[kv[i].key];
      e.text = kv[i].value;
      e.structured = true;
      for (uint32_t k = 0; v[i].kind != SF_VALUE_SCALAR && k < v[i].n; ++k) {
        const sf_value& item = v[i].items[k];
        if (v[i].kind == SF_VALUE_LIST) {
          e.list.emplace_back(item.text ? item.text : "");
          continue;
        }
        MapEntry m{v[i].keys[k], {}};
        if (item.kind == SF_VALUE_MAP)
          for (uint32_t f = 0; f < item.n; ++f) m.fields.emplace_back(item.keys[f], item.items[f].text);
        else
          m.fields.emplace_back("", item.text ? item.text : "");
        e.map.push_back(std::move(m));
      }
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
  bool is_max(const std::string& k) const { return str(k) == "max"; }
  double num(const std::string& k) const {
    const std::string& s = str(k);
    char* end = nullptr;
    double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') throw ParamError(k, "expected a number, found '" + s + "'");
    return v;
  }
  long long integer(const std::string& k) const {
    const std::string& s = str(k);
    char* end = nullptr;
    long long v = std::strtoll(s.c_str(), &end, 10);
    if (end == s.c_str() || *end != '\0') throw ParamError(k, "expected an integer, found '" + s + "'");
    return v;
  }
  bool flag(const std::string& k) const {
    const std::string& s = str(k);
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
  };
  const Entry& entry(const std::string& k) const {
    auto it = values_.find(k);
    if (it == values_.end()) throw std::invalid_argument("parameter '" + k + "' is not set");
    return it->second;
  }
  std::map<std::string, Entry> values_;
};

// CLOCK_MONOTONIC in ns: the clock of every acquisition timestamp.
inline int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Sleeps until CLOCK_MONOTONIC reaches t_ns (returns at once if it has).
inline void sleep_until_ns(int64_t t_ns) {
  timespec ts{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

// Column access: channel `col` of a block is contiguous across its scans.
inline double* column(sf_block& b, int32_t col) { return b.data + static_cast<size_t>(col) * b.capacity; }
inline const double* column(const sf_block& b, int32_t col) { return b.data + static_cast<size_t>(col) * b.capacity; }
inline uint32_t* flag_column(sf_block& b, int32_t col) { return b.flags + static_cast<size_t>(col) * b.capacity; }

// ABI >= 1.4: the run's per-node statistics through the binding's host
// (sf_host.node_stats), into `nodes`; false when the host offers none. Not
// for the hot path: it takes the host's lock and walks every histogram.
inline bool run_stats(const sf_binding& b, sf_run_stats& run, std::vector<sf_node_stats>& nodes) {
  if (!b.host || !b.host->node_stats) return false;
  run = sf_run_stats{};
  run.struct_size = sizeof run;
  const uint32_t n = b.host->node_stats(b.host->ctx, &run, nullptr, 0);
  nodes.resize(n);
  const uint32_t got = b.host->node_stats(b.host->ctx, &run, nodes.data(), n);
  nodes.resize(got < n ? got : n);
  return true;
}

// Base of every plugin class. Constructors declare the channels in inputs_
// and outputs_; bind() receives where they live.
class Node {
 public:
  virtual ~Node() = default;

  virtual void bind(const sf_binding& b) { binding_ = b; }
  virtual void start() {}
  virtual void stop() {}
  // Drivers.
  virtual int read(sf_block&, uint32_t /*max*/, int64_t /*timeout_ns*/) { return fail("this plugin is not a driver"); }
  // Stages and sinks.
  virtual int process(sf_block&) { return fail("this plugin does not process blocks"); }
  virtual void flush() {}

  // For the trampolines.
  sf_io io_table() {
    in_ptrs_.clear();
    out_ptrs_.clear();
    for (auto& s : inputs_) in_ptrs_.push_back(s.c_str());
    for (auto& s : outputs_) out_ptrs_.push_back(s.c_str());
    return sf_io{static_cast<uint32_t>(in_ptrs_.size()), in_ptrs_.data(), static_cast<uint32_t>(out_ptrs_.size()),
                 out_ptrs_.data(), decimation_};
  }
  const std::string& last_error() const { return error_; }

 protected:
  // Hot-path failure: remember why, return SF_ERROR. (Allocation here is
  // acceptable: the pipeline is stopping.)
  int fail(const std::string& why) {
    error_ = why;
    return SF_ERROR;
  }
  int32_t in_col(size_t i) const { return binding_.input_cols[i]; }
  int32_t out_col(size_t i) const { return binding_.output_cols[i]; }

  std::vector<std::string> inputs_;
  std::vector<std::string> outputs_;
  uint32_t decimation_ = 0;  // stages: keep one scan in N (the host does the copying); 0 or 1: all
  sf_binding binding_{};

 private:
  std::string error_;
  std::vector<const char*> in_ptrs_, out_ptrs_;
};

namespace detail {

inline void write_error(sf_error_sink* err, const char* msg) {
  if (err && err->buf && err->size) std::snprintf(err->buf, err->size, "%s", msg);
}

inline Node* self(sf_instance* p) { return reinterpret_cast<Node*>(p); }

// Runs f, turning any exception into SF_ERROR plus a message.
template <class F>
int guarded(sf_error_sink* err, F&& f) {
  try {
    return f();
  } catch (const std::exception& e) {
    write_error(err, e.what());
  } catch (...) {
    write_error(err, "unknown exception");
  }
  return SF_ERROR;
}

inline int hot_status(Node* n, int rc, sf_error_sink* err) {
  if (rc < 0) write_error(err, n->last_error().c_str());
  return rc;
}

template <class T>
struct Trampolines {
  // Constructs T; a ParamError's key goes into err->key where the host
  // gives room for it (create_values), else in front of the message.
  static sf_instance* construct(const Params& p, const sf_robot* robot, sf_error_sink* err, bool key_field) {
    try {
      Node* node = new T(p, *robot);
      return reinterpret_cast<sf_instance*>(node);
    } catch (const ParamError& e) {
      if (key_field && err && err->key && err->key_size) {
        std::snprintf(err->key, err->key_size, "%s", e.key().c_str());
        write_error(err, e.what());
      } else {
        write_error(err, (e.key() + ": " + e.what()).c_str());
      }
    } catch (const std::exception& e) {
      write_error(err, e.what());
    } catch (...) {
      write_error(err, "unknown exception in create");
    }
    return nullptr;
  }
  static sf_instance* create(const sf_kv* kv, uint32_t n, const sf_robot* robot, sf_error_sink* err) {
    return construct(Params(kv, n), robot, err, false);
  }
  static sf_instance* create_values(const sf_kv* kv, const sf_value* v, uint32_t n, const sf_robot* robot,
                                    sf_error_sink* err) {
    return construct(Params(kv, v, n), robot, err, true);
  }
  static void destroy(sf_instance* p) {
    try {
      delete self(p);
    } catch (...) {
    }
  }
  static int io(sf_instance* p, sf_io* out, sf_error_sink* err) {
    return guarded(err, [&] {
      *out = self(p)->io_table();
      return SF_OK;
    });
  }
  static int bind(sf_instance* p, const sf_binding* b, sf_error_sink* err) {
    return guarded(err, [&] {
      self(p)->bind(*b);
      return SF_OK;
    });
  }
  static int start(sf_instance* p, sf_error_sink* err) {
    return guarded(err, [&] {
      self(p)->start();
      return SF_OK;
    });
  }
  static int stop(sf_instance* p, sf_error_sink* err) {
    return guarded(err, [&] {
      self(p)->stop();
      return SF_OK;
    });
  }
  static int read(sf_instance* p, sf_block* b, uint32_t max, int64_t timeout_ns, sf_error_sink* err) {
    return guarded(err, [&] { return hot_status(self(p), self(p)->read(*b, max, timeout_ns), err); });
  }
  static int process(sf_instance* p, sf_block* b, sf_error_sink* err) {
    return guarded(err, [&] { return hot_status(self(p), self(p)->process(*b), err); });
  }
  static int flush(sf_instance* p, sf_error_sink* err) {
    return guarded(err, [&] {
      self(p)->flush();
      return SF_OK;
    });
  }
};

// A plugin class may declare scheduling hints (sf_plugin_descriptor.hints):
//   static constexpr const char* kHints = "io";
template <class T>
constexpr const char* hints_of() {
  if constexpr (requires { T::kHints; })
    return T::kHints;
  else
    return nullptr;
}

template <class T>
constexpr sf_plugin_descriptor make_descriptor(sf_kind kind, const char* name, const char* version, const char* role,
                                               const char* description, const sf_param_desc* params,
                                               uint32_t n_params) {
  return sf_plugin_descriptor{SF_ABI_MAJOR,
                              SF_ABI_MINOR,
                              static_cast<uint32_t>(sizeof(sf_plugin_descriptor)),
                              kind,
                              name,
                              version,
                              role,
                              description,
                              params,
                              n_params,
                              &Trampolines<T>::create,
                              &Trampolines<T>::destroy,
                              &Trampolines<T>::io,
                              &Trampolines<T>::bind,
                              &Trampolines<T>::start,
                              &Trampolines<T>::stop,
                              &Trampolines<T>::read,
                              &Trampolines<T>::process,
                              &Trampolines<T>::flush,
                              &Trampolines<T>::create_values,
                              hints_of<T>(),
                              {}};
}

}  // namespace detail
}  // namespace sf

#define STRAINFLOW_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))

// Declares the plugin. PARAMS is a static array of sf_param_desc.
#define STRAINFLOW_PLUGIN(CLASS, KIND, NAME, VERSION, ROLE, DESCRIPTION, PARAMS)                                      \
  STRAINFLOW_PLUGIN_EXPORT const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {                               \
    static const sf_plugin_descriptor d = ::sf::detail::make_descriptor<CLASS>(                                       \
        KIND, NAME, VERSION, ROLE, DESCRIPTION, PARAMS, static_cast<uint32_t>(sizeof(PARAMS) / sizeof((PARAMS)[0]))); \
    return &d;                                                                                                        \
  }

// The same, for a plugin without parameters.
#define STRAINFLOW_PLUGIN_NO_PARAMS(CLASS, KIND, NAME, VERSION, ROLE, DESCRIPTION)                \
  STRAINFLOW_PLUGIN_EXPORT const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {           \
    static const sf_plugin_descriptor d =                                                         \
        ::sf::detail::make_descriptor<CLASS>(KIND, NAME, VERSION, ROLE, DESCRIPTION, nullptr, 0); \
    return &d;                                                                                    \
  }

// Convenience constructors for schema entries.
namespace sf {
constexpr sf_param_desc param_double(const char* name, const char* unit, const char* def, double lo, double hi,
                                     const char* doc, uint32_t extra_flags = 0) {
  return sf_param_desc{name, SF_PARAM_DOUBLE, unit, def, lo, hi, nullptr, doc, SF_PARAM_HAS_RANGE | extra_flags};
}
constexpr sf_param_desc param_int(const char* name, const char* unit, const char* def, double lo, double hi,
                                  const char* doc) {
  return sf_param_desc{name, SF_PARAM_INT, unit, def, lo, hi, nullptr, doc, SF_PARAM_HAS_RANGE};
}
constexpr sf_param_desc param_bool(const char* name, const char* def, const char* doc) {
  return sf_param_desc{name, SF_PARAM_BOOL, "", def, 0, 0, nullptr, doc, 0};
}
constexpr sf_param_desc param_string(const char* name, const char* def, const char* doc) {
  return sf_param_desc{name, SF_PARAM_STRING, "", def, 0, 0, nullptr, doc, def ? 0u : SF_PARAM_REQUIRED};
}
// A map of named entries in the graph (SF_PARAM_MAP), read with
// Params::map; empty when absent.
constexpr sf_param_desc param_map(const char* name, const char* doc) {
  return sf_param_desc{name, SF_PARAM_MAP, "", "", 0, 0, nullptr, doc, 0};
}
// A list of names (SF_PARAM_LIST), read with Params::list; `def` is
// comma-separated ("" for none).
constexpr sf_param_desc param_list(const char* name, const char* def, const char* doc) {
  return sf_param_desc{name, SF_PARAM_LIST, "", def, 0, 0, nullptr, doc, 0};
}
constexpr sf_param_desc param_enum(const char* name, const char* choices, const char* def, const char* doc) {
  return sf_param_desc{name, SF_PARAM_ENUM, "", def, 0, 0, choices, doc, 0};
}
}  // namespace sf
