// Files named in configuration: a path where a regular file is expected
// may be a FIFO (open blocks forever), a device or a folder. These checks
// run before anything is opened.
#pragma once

#include <cstdint>
#include <string>

namespace sf {

// "" if `path` is a regular file of at most `max_bytes`, else why not
// ("does not exist", "is a FIFO", "is a folder", "is 3 GB, more than ...").
std::string not_a_regular_file(const std::string& path, uint64_t max_bytes = UINT64_MAX);

// "" if `path` does not exist or is a regular file: somewhere a file may be
// created or truncated. Else why not.
std::string not_writable_as_file(const std::string& path);

// The whole text of a configuration file (graph, robot), at most
// kMaxConfigBytes; throws ConfigError naming it and why not.
inline constexpr uint64_t kMaxConfigBytes = 16u << 20;
std::string read_config_file(const std::string& path, const char* what);

}  // namespace sf
