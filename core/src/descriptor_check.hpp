// SPDX-License-Identifier: Apache-2.0
// A plugin's descriptor and channel table are the plugin's word, and a
// plugin may be hostile or broken: each is checked whole, in linear time,
// before any other code of the host reads it. The loader checks the
// descriptor when it opens the file; the graph, the harness and the
// engine check io()'s table before assigning columns.
#pragma once

#include <strainflow/abi.h>

#include <cstdint>
#include <string>

#include "loader.hpp"

namespace sf {

constexpr uint32_t kMaxParams = 1024;     // parameters a descriptor may declare
constexpr uint32_t kMaxChannels = 65536;  // inputs, and outputs, io() may list
constexpr size_t kMaxNameBytes = 128;     // a parameter's or a channel's name

// Throws LoadError naming `path` and the field: counts against their
// arrays, every string present and of its form, each parameter's type,
// range and default of that type and range, no name twice.
void check_descriptor(const sf_plugin_descriptor& d, const std::string& path);

// io()'s table: "" when sound, else what is wrong ("names its output 2
// 'a,b', not a channel name"): counts against arrays, every name a channel
// name, no output twice.
std::string check_io_table(const sf_io& io);

// Printable ASCII without spaces, quotes, backslashes, commas or '*' (the
// input wildcard); not empty, at most kMaxNameBytes: what a CSV header and
// a comma-separated channel list carry unquoted, on one line.
bool valid_channel_name(const char* c);

}  // namespace sf
