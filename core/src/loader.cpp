// SPDX-License-Identifier: Apache-2.0
#define BOOST_DLL_USE_STD_FS 1
#include "loader.hpp"

#include <strainflow/version.h>
#include <sys/stat.h>

#include <algorithm>
#include <boost/dll/shared_library.hpp>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "descriptor_check.hpp"
#include "plugin_file.hpp"
#include "value.hpp"

namespace fs = std::filesystem;

namespace sf {

struct PluginLibrary::Impl {
  boost::dll::shared_library lib;
};

void InstanceDeleter::operator()(sf_instance* p) const {
  if (p && lib) lib->desc().destroy(p);
}

const char* kind_name(sf_kind k) {
  switch (k) {
    case SF_KIND_DRIVER:
      return "driver";
    case SF_KIND_STAGE:
      return "stage";
    case SF_KIND_SINK:
      return "sink";
  }
  return "unknown";
}

std::string param_type_name(const sf_param_desc& p) {
  switch (p.type) {
    case SF_PARAM_BOOL:
      return "bool";
    case SF_PARAM_INT:
      return "int";
    case SF_PARAM_DOUBLE:
      return "double";
    case SF_PARAM_STRING:
      return (p.flags & SF_PARAM_MAP_V12) ? "map" : "string";
    case SF_PARAM_ENUM:
      return std::string("enum(") + (p.choices ? p.choices : "") + ")";
    case SF_PARAM_LIST:
      return "list";
    case SF_PARAM_MAP:
      return "map";
  }
  return "unknown";
}

// 1.6 was the last minor of major 1.
constexpr uint32_t kLastAbi1Minor = 6;

bool abi_at_least(const sf_plugin_descriptor& d, uint32_t major, uint32_t minor) {
  return d.abi_major > major || (d.abi_major == major && d.abi_minor >= minor);
}

bool is_map_param(const sf_param_desc& p) {
  return p.type == SF_PARAM_MAP || (p.type == SF_PARAM_STRING && (p.flags & SF_PARAM_MAP_V12));
}

PluginLibrary::~PluginLibrary() = default;

std::shared_ptr<PluginLibrary> PluginLibrary::open(const std::string& path) {
  // The file and every folder above it trusted, and a whole shared object
  // for this machine, before anything of it runs (plugin_file.hpp). The
  // real path is what is opened, so a symlink cannot be swapped between.
  const std::string real = trusted_plugin_path(path);
  check_elf(real);
  std::shared_ptr<PluginLibrary> self(new PluginLibrary());
  self->path_ = path;
  self->impl_ = std::make_unique<Impl>();
  try {
    // rtld_local: two plugins may define the same internal symbols.
    self->impl_->lib.load(real, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw LoadError(path + ": cannot load: " + e.what());
  }
  if (!self->impl_->lib.has(SF_DESCRIPTOR_SYMBOL))
    throw LoadError(path + ": not a strainflow plugin: symbol '" SF_DESCRIPTOR_SYMBOL "' not found (expected ABI " +
                    std::to_string(SF_ABI_MAJOR) + "." + std::to_string(SF_ABI_MINOR) +
                    "; build it with STRAINFLOW_PLUGIN(...))");
  auto fn = self->impl_->lib.get<const sf_plugin_descriptor*()>(SF_DESCRIPTOR_SYMBOL);
  const sf_plugin_descriptor* d = fn();
  const std::string expected = std::to_string(SF_ABI_MAJOR) + "." + std::to_string(SF_ABI_MINOR);
  if (!d) throw LoadError(path + ": symbol '" SF_DESCRIPTOR_SYMBOL "' returned no descriptor");
  const std::string found = std::to_string(d->abi_major) + "." + std::to_string(d->abi_minor);
  // Major 1 (minor <= 6: its last) still loads: create() hands it the
  // robot's 1.x form, or refuses it where the robot has none.
  const bool v1 = d->abi_major == 1 && d->abi_minor <= kLastAbi1Minor;
  if (!v1 && (d->abi_major != SF_ABI_MAJOR || d->abi_minor > SF_ABI_MINOR))
    throw LoadError(path + ": symbol '" SF_DESCRIPTOR_SYMBOL "': plugin built for ABI " + found +
                    ", this strainflow " STRAINFLOW_VERSION_STRING " expects ABI " + expected +
                    " (same major, minor <= " + std::to_string(SF_ABI_MINOR) + "; or 1.0-1." +
                    std::to_string(kLastAbi1Minor) + "); rebuild the plugin");
  if (d->struct_size < offsetof(sf_plugin_descriptor, reserved))
    throw LoadError(path + ": descriptor is " + std::to_string(d->struct_size) + " bytes, ABI " + found +
                    " needs at least " + std::to_string(offsetof(sf_plugin_descriptor, reserved)));
  check_descriptor(*d, path);
  const std::string stem = fs::path(path).stem().string();
  if (stem != std::string("sf_") + d->name)
    throw LoadError(path + ": file name says '" + stem.substr(stem.rfind("sf_", 0) == 0 ? 3 : 0) +
                    "' but the descriptor's name is '" + d->name + "'");
  self->desc_ = d;
  return self;
}

namespace {

// The sf_value trees of abi.h over a node's ParamValues; they point into
// the ParamValues and into this object, and live for one create() call.
class ValueTables {
 public:
  explicit ValueTables(const std::vector<ParamValue>& values) {
    // Reserve first: the tables hold pointers into these vectors.
    size_t n_items = 0, n_keys = 0;
    for (const auto& v : values) {
      n_items += v.list.size() + v.map.size();
      n_keys += v.map.size();
      for (const auto& e : v.map) n_items += e.fields.size(), n_keys += e.fields.size();
    }
    items_.reserve(n_items);
    keys_.reserve(n_keys);
    for (const auto& v : values) top_.push_back(build(v));
  }
  const sf_value* data() const { return top_.data(); }

 private:
  static sf_value scalar(const std::string& s) { return sf_value{SF_VALUE_SCALAR, s.c_str(), 0, nullptr, nullptr}; }
  sf_value build(const ParamValue& v) {
    if (v.kind == SF_VALUE_SCALAR) return scalar(v.text);
    if (v.kind == SF_VALUE_LIST) {
      const size_t first = items_.size();
      for (const auto& s : v.list) items_.push_back(scalar(s));
      return sf_value{SF_VALUE_LIST, "", static_cast<uint32_t>(v.list.size()), items_.data() + first, nullptr};
    }
    // A map: its entries' own field tables first, then the entries.
    std::vector<sf_value> entries;
    for (const auto& e : v.map) {
      if (e.scalar) {
        entries.push_back(scalar(e.value));
        continue;
      }
      const size_t fi = items_.size(), fk = keys_.size();
      for (const auto& f : e.fields) {
        items_.push_back(scalar(f.second));
        keys_.push_back(f.first.c_str());
      }
      entries.push_back(
          sf_value{SF_VALUE_MAP, "", static_cast<uint32_t>(e.fields.size()), items_.data() + fi, keys_.data() + fk});
    }
    const size_t first = items_.size(), fk = keys_.size();
    for (size_t k = 0; k < entries.size(); ++k) {
      items_.push_back(entries[k]);
      keys_.push_back(v.map[k].name.c_str());
    }
    return sf_value{SF_VALUE_MAP, "", static_cast<uint32_t>(v.map.size()), items_.data() + first, keys_.data() + fk};
  }
  std::vector<sf_value> top_, items_;
  std::vector<const char*> keys_;
};

}  // namespace

Instance PluginLibrary::create(const std::vector<ParamValue>& params, const LoadedRobot& loaded) const {
  // A 1.x plugin was built with 1.x's sf_robot, which the robot may not have.
  std::string refusal;
  const sf_robot* robot_ptr = loaded.for_abi(desc_->abi_major, desc_->abi_minor, refusal);
  if (!robot_ptr)
    throw CreateError(std::string("plugin '") + desc_->name + "' (" + path_ + ") is built for ABI " +
                          std::to_string(desc_->abi_major) + "." + std::to_string(desc_->abi_minor) + ": " + refusal +
                          ". Rebuild it against strainflow " STRAINFLOW_VERSION_STRING "'s SDK (ABI " +
                          std::to_string(SF_ABI_MAJOR) + "." + std::to_string(SF_ABI_MINOR) +
                          ", docs/writing-a-driver.md) to take any robot",
                      "", "built for ABI " + std::to_string(desc_->abi_major) + ".x");
  const sf_robot& robot = *robot_ptr;
  std::vector<sf_kv> kv;
  kv.reserve(params.size());
  for (const auto& p : params) kv.push_back({p.key.c_str(), p.text.c_str()});
  const auto n = static_cast<uint32_t>(kv.size());
  char buf[1024] = "", key[256] = "";
  sf_error_sink err{buf, sizeof buf, key, sizeof key};
  sf_instance* inst = nullptr;
  if (abi_at_least(*desc_, 1, 6) && desc_->create_typed) {
    const ValueTables tables(params);
    std::vector<sf_param> typed;
    typed.reserve(params.size());
    for (size_t i = 0; i < params.size(); ++i)
      typed.push_back(
          sf_param{kv[i].key, kv[i].value, tables.data()[i], params[i].flags, params[i].number, params[i].integer});
    inst = desc_->create_typed(typed.data(), n, &robot, &err);
  } else if (abi_at_least(*desc_, 1, 3) && desc_->create_values) {
    const ValueTables tables(params);
    inst = desc_->create_values(kv.data(), tables.data(), n, &robot, &err);
  } else {
    sf_error_sink legacy{buf, sizeof buf};  // plugins before 1.3 know no key field
    inst = desc_->create(kv.data(), n, &robot, &legacy);
  }
  if (!inst) {
    const std::string reason = buf[0] ? buf : "no reason given";
    throw CreateError(std::string("plugin '") + desc_->name + "' (" + path_ +
                          ") failed to create: " + (key[0] ? std::string(key) + ": " : "") + reason,
                      key, reason);
  }
  return Instance(inst, InstanceDeleter{shared_from_this()});
}

std::vector<std::pair<std::string, double>> PluginLibrary::counters(sf_instance* inst) const {
  std::vector<std::pair<std::string, double>> out;
  if (!inst || !abi_at_least(*desc_, 2, 1) || !desc_->counters) return out;
  // At most kMax, whatever the plugin says it has: a report, not a dump.
  constexpr uint32_t kMax = 64;
  const char* names[kMax] = {};
  double values[kMax] = {};
  const uint32_t n = std::min(desc_->counters(inst, names, values, kMax), kMax);
  for (uint32_t k = 0; k < n; ++k) out.emplace_back(names[k] ? names[k] : "", values[k]);
  return out;
}

static void split_path(const char* s, std::vector<std::string>& out) {
  if (!s) return;
  std::string cur;
  for (const char* p = s;; ++p) {
    if (*p == ':' || *p == '\0') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
      if (*p == '\0') break;
    } else {
      cur += *p;
    }
  }
}

PluginRegistry::PluginRegistry(const std::vector<std::string>& graph_path) {
  path_ = graph_path;
  split_path(std::getenv("STRAINFLOW_PLUGIN_PATH"), path_);
  path_.push_back(STRAINFLOW_BUILD_PLUGIN_DIR);
  path_.push_back(STRAINFLOW_INSTALL_PLUGIN_DIR);
  // Keep the first occurrence of each folder.
  std::vector<std::string> uniq;
  for (const auto& p : path_)
    if (std::find(uniq.begin(), uniq.end(), p) == uniq.end()) uniq.push_back(p);
  path_ = uniq;
}

std::shared_ptr<PluginLibrary> PluginRegistry::find(const std::string& name) {
  for (const auto& c : cache_)
    if (c.first == name) return c.second;
  for (const auto& dir : path_) {
    const fs::path file = fs::path(dir) / ("sf_" + name + ".so");
    std::error_code ec;
    if (fs::exists(file, ec)) {
      auto lib = PluginLibrary::open(file.string());
      cache_.emplace_back(name, lib);
      return lib;
    }
  }
  std::string searched;
  for (const auto& d : path_) searched += "\n  " + d;
  throw LoadError("unknown plugin '" + name + "'" + did_you_mean(name, known_names()) + "\nsearched for sf_" + name +
                  ".so in:" + searched);
}

std::vector<std::string> PluginRegistry::known_names() {
  std::set<std::string> names;
  for (const auto& dir : path_) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string f = it->path().filename().string();
      if (f.rfind("sf_", 0) == 0 && it->path().extension() == ".so") names.insert(it->path().stem().string().substr(3));
    }
  }
  return {names.begin(), names.end()};
}

std::vector<PluginRegistry::Found> PluginRegistry::discover() {
  std::vector<Found> out;
  std::set<std::string> seen;
  for (const auto& dir : path_) {
    std::error_code ec;
    std::vector<fs::path> files;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string f = it->path().filename().string();
      if (f.rfind("sf_", 0) == 0 && it->path().extension() == ".so") files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      const std::string name = f.stem().string().substr(3);
      if (!seen.insert(name).second) continue;
      Found found{f.string(), nullptr, ""};
      try {
        found.lib = find(name);
      } catch (const std::exception& e) {
        found.error = e.what();
      }
      out.push_back(found);
    }
  }
  return out;
}

}  // namespace sf
