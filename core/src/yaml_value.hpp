// SPDX-License-Identifier: Apache-2.0
// YAML text into a Value tree: the one place yaml-cpp is included.
#pragma once

#include <string>
#include <vector>

#include "value.hpp"

namespace sf {

struct YamlDocument {
  Value root;
  Source src;                 // the file name and the key paths --set replaced
  std::string resolved_yaml;  // the document after --set, re-emitted (provenance)
};

// Parses `text` (named `file` in messages) and applies each "a.b.c=value"
// of `overrides`. Throws ConfigError naming the line and column of a
// syntax error, or the --set at fault.
YamlDocument parse_yaml(const std::string& text, const std::string& file,
                        const std::vector<std::string>& overrides = {});

}  // namespace sf
