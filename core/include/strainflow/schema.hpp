// SPDX-License-Identifier: Apache-2.0
// strainflow plugin SDK: constructors for a plugin's schema entries
// (sf_param_desc), one per parameter type.
#pragma once

#include <strainflow/abi.h>

#include <cstdint>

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
