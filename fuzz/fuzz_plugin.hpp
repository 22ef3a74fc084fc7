// SPDX-License-Identifier: Apache-2.0
// What the fuzz targets that run a plugin in the harness share.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "core/src/loader.hpp"
#include "fuzz_support.hpp"

namespace sf::fuzz {

// Keeps plugin `name` mapped for the whole run: libFuzzer holds on to its
// coverage counters, and unloading it with each harness would leave them
// pointing at unmapped memory.
inline void keep_plugin_loaded(const char* name) {
  static std::map<std::string, std::shared_ptr<PluginLibrary>> kept;
  if (!kept.count(name)) kept[name] = PluginRegistry().find(name);
}

}  // namespace sf::fuzz
