// SPDX-License-Identifier: Apache-2.0
// Plugin loading: finds sf_<name>.so on the search path, checks its
// descriptor against the host's ABI, and hands out instances whose deleter
// keeps the library loaded until the last instance is gone.
#pragma once

#include <strainflow/abi.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "robot_source.hpp"

namespace sf {

class LoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A plugin's create() refusal; key() is the parameter key path it is
// about, relative to the node ("" when it names none).
class CreateError : public LoadError {
 public:
  CreateError(const std::string& what, std::string key, std::string reason)
      : LoadError(what), key_(std::move(key)), reason_(std::move(reason)) {}
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }  // the plugin's own words

 private:
  std::string key_, reason_;
};

// A validated parameter as the host hands it over: its text (what every
// ABI minor receives), for ABI 1.3 plugins its structure, for 1.6 its
// typed value (abi.h, sf_param).
struct ParamValue {
  std::string key;
  sf_value_kind kind = SF_VALUE_SCALAR;
  std::string text;    // the scalar, or the list/map flattened (abi.h, sf_kv)
  uint32_t flags = 0;  // SF_TYPED_*: which of number and integer hold the value
  double number = 0;
  int64_t integer = 0;
  std::vector<std::string> list;  // SF_VALUE_LIST
  struct Entry {
    std::string name;
    bool scalar = true;  // `name: value` rather than `name: {key: value, ...}`
    std::string value;
    std::vector<std::pair<std::string, std::string>> fields;
  };
  std::vector<Entry> map;  // SF_VALUE_MAP

  // Same key and value (the text holds all of it: the rest is derived).
  bool operator==(const ParamValue& o) const { return key == o.key && kind == o.kind && text == o.text; }
};

// A parameter given as text only, as a 1.0 plugin would see it.
inline ParamValue text_param(std::string key, std::string text) {
  ParamValue v;
  v.key = std::move(key);
  v.text = std::move(text);
  return v;
}

class PluginLibrary;

struct InstanceDeleter {
  std::shared_ptr<const PluginLibrary> lib;
  void operator()(sf_instance* p) const;
};
using Instance = std::unique_ptr<sf_instance, InstanceDeleter>;

class PluginLibrary : public std::enable_shared_from_this<PluginLibrary> {
 public:
  // Opens `path` and validates the descriptor; throws LoadError naming the
  // file, the symbol and the versions expected and found. Before opening
  // it, refuses a file or any folder above it that another user could
  // change, and anything that is not a whole shared object (plugin_file.hpp).
  static std::shared_ptr<PluginLibrary> open(const std::string& path);
  ~PluginLibrary();

  const sf_plugin_descriptor& desc() const { return *desc_; }
  const std::string& path() const { return path_; }

  // Throws CreateError with the plugin's own message if create fails.
  // A plugin of ABI 1.6 or later receives the typed values, 1.3 to 1.5
  // the text and structure, before 1.3 the text.
  // `robot`: in the form the plugin's ABI major knows (refused, saying why
  // and what to rebuild, when it has none).
  Instance create(const std::vector<ParamValue>& params, const LoadedRobot& robot) const;

  // An instance's own counters (ABI 2.1's `counters`), in its order; none
  // for a plugin that has none or predates 2.1. Any thread.
  std::vector<std::pair<std::string, double>> counters(sf_instance* inst) const;

 private:
  PluginLibrary() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const sf_plugin_descriptor* desc_ = nullptr;
  std::string path_;
};

const char* kind_name(sf_kind k);
std::string param_type_name(const sf_param_desc& p);
// A map parameter, by the ABI 1.3 type or ABI 1.2's flag on a string.
bool is_map_param(const sf_param_desc& p);

class PluginRegistry {
 public:
  // Search order: `graph_path` entries, then $STRAINFLOW_PLUGIN_PATH
  // (colon-separated), then the build's and the install's plugin folders.
  explicit PluginRegistry(const std::vector<std::string>& graph_path = {});

  const std::vector<std::string>& search_path() const { return path_; }

  // The first sf_<name>.so on the path. Throws LoadError listing what was
  // searched and the nearest known name.
  std::shared_ptr<PluginLibrary> find(const std::string& name);

  struct Found {
    std::string file;
    std::shared_ptr<PluginLibrary> lib;  // null if it failed to load
    std::string error;
  };
  // Every sf_*.so on the path (the first of each name), loaded or with why not.
  std::vector<Found> discover();
  std::vector<std::string> known_names();

 private:
  std::vector<std::string> path_;
  std::vector<std::pair<std::string, std::shared_ptr<PluginLibrary>>> cache_;
};

}  // namespace sf
