// SPDX-License-Identifier: Apache-2.0
// Robot geometry files (docs/model.md sections 1, 5 and 7): parsed and
// validated into the sf_robot that every plugin receives.
#pragma once

#include <strainflow/abi.h>

#include <string>

#include "value.hpp"

namespace sf {

// Loads `path`; every error names the file, line, column and key path.
// `text`, if given, receives the file's text (for provenance).
sf_robot load_robot(const std::string& path, std::string* text = nullptr);
sf_robot parse_robot(const Value& root, const Source& src);

}  // namespace sf
