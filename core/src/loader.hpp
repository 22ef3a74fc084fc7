// Plugin loading: finds sf_<name>.so on the search path, checks its
// descriptor against the host's ABI, and hands out instances whose deleter
// keeps the library loaded until the last instance is gone.
#pragma once

#include <strainflow/abi.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf {

class LoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class PluginLibrary;

struct InstanceDeleter {
  std::shared_ptr<const PluginLibrary> lib;
  void operator()(sf_instance* p) const;
};
using Instance = std::unique_ptr<sf_instance, InstanceDeleter>;

class PluginLibrary : public std::enable_shared_from_this<PluginLibrary> {
 public:
  // Opens `path` and validates the descriptor; throws LoadError naming the
  // file, the symbol and the versions expected and found.
  static std::shared_ptr<PluginLibrary> open(const std::string& path);
  ~PluginLibrary();

  const sf_plugin_descriptor& desc() const { return *desc_; }
  const std::string& path() const { return path_; }

  // Throws LoadError with the plugin's own message if create fails.
  Instance create(const std::vector<std::pair<std::string, std::string>>& params, const sf_robot& robot) const;

 private:
  PluginLibrary() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const sf_plugin_descriptor* desc_ = nullptr;
  std::string path_;
};

const char* kind_name(sf_kind k);
std::string param_type_name(const sf_param_desc& p);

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

// Refuses files and folders that other users may write (a plugin runs with
// the host's privileges). Returns "" if fine, else the reason.
std::string unsafe_permissions(const std::string& path);

}  // namespace sf
