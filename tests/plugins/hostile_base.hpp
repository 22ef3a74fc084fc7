// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <strainflow/abi.h>

namespace sf::test {

// A sound descriptor named `name` with one parameter, "gain" (a double,
// default 2, in [-10, 10]): a sink reading t.
sf_plugin_descriptor hostile_base(const char* name);

}  // namespace sf::test
