// SPDX-License-Identifier: Apache-2.0
// strainflow plugins [NAME]: the search path's plugins, or one's schema.
#include <cstdio>

#include "cli.hpp"
#include "core/src/loader.hpp"

namespace sf::cli {
namespace {

int print_schema(PluginRegistry& reg, const std::string& name) {
  std::shared_ptr<PluginLibrary> lib;
  try {
    lib = reg.find(name);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitUsage;
  }
  const sf_plugin_descriptor& d = lib->desc();
  std::printf("%s %s (%s, %s)\n  %s\n  file: %s\n  ABI %u.%u\n\nparameters:\n", d.name, d.version, kind_name(d.kind),
              d.role, d.description, lib->path().c_str(), d.abi_major, d.abi_minor);
  for (uint32_t i = 0; i < d.n_params; ++i) {
    const sf_param_desc& p = d.params[i];
    std::string range;
    if (p.flags & SF_PARAM_HAS_RANGE) {
      char b[96];
      std::snprintf(b, sizeof b, "[%g, %g]%s", p.min, p.max, (p.flags & SF_PARAM_ALLOW_MAX) ? " or max" : "");
      range = b;
    }
    std::printf("  %-16s %-24s %-6s default %-12s %s\n      %s\n", p.name, param_type_name(p).c_str(),
                p.unit && *p.unit ? p.unit : "-", p.default_value ? p.default_value : "(required)", range.c_str(),
                p.doc ? p.doc : "");
  }
  return kExitCompleted;
}

}  // namespace

int cmd_plugins(int argc, char** argv) {
  if (argc > 3) return usage_error("plugins", std::string("unexpected argument '") + argv[3] + "'");
  if (argc == 3 && argv[2][0] == '-') return usage_error("plugins", unknown_option("plugins", argv[2]));
  PluginRegistry reg;
  if (argc == 3) return print_schema(reg, argv[2]);
  std::printf("search path:\n");
  for (const auto& p : reg.search_path()) std::printf("  %s\n", p.c_str());
  std::printf("\n%-12s %-8s %-11s %-8s %s\n", "name", "kind", "role", "version", "description");
  int bad = 0;
  for (const auto& f : reg.discover()) {
    if (f.lib) {
      const auto& d = f.lib->desc();
      std::printf("%-12s %-8s %-11s %-8s %s\n", d.name, kind_name(d.kind), d.role, d.version, d.description);
    } else {
      ++bad;
      std::printf("%-12s refused: %s\n", f.file.c_str(), f.error.c_str());
    }
  }
  return bad ? kExitUsage : kExitCompleted;
}

}  // namespace sf::cli
