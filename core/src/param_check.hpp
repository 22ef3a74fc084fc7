// SPDX-License-Identifier: Apache-2.0
// A node's parameters checked against its plugin's schema (type, range,
// choices, structure) and turned into what the plugin receives.
#pragma once

#include <strainflow/abi.h>

#include <string>

#include "loader.hpp"
#include "value.hpp"

namespace sf {

// Validates one parameter value against its schema entry; throws
// ConfigError at the value's line and key path.
ParamValue check_param(const Source& src, const Value& value, const std::string& path, const sf_param_desc& p);

// The schema's default, as check_param would have returned it.
ParamValue default_param(const sf_param_desc& p);

// A checked (or default) value's typed fields (ABI 1.6) from its text, by
// the rules the SDK's Params applies to text (plugin.hpp), so that a plugin
// reading typed values and one reading text see the same value.
void set_typed(ParamValue& v, const sf_param_desc& p);

}  // namespace sf
