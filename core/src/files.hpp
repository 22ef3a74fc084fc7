// SPDX-License-Identifier: Apache-2.0
// Files named in configuration: a path where a regular file is expected
// may be a FIFO (open blocks forever), a device or a folder. These checks
// run before anything is opened.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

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

// A file a command reads or writes, and the key (option, parameter) that
// names it.
struct FileUse {
  std::string key;
  std::string path;
  bool output = false;
  uint64_t max_bytes = UINT64_MAX;  // an input: the largest file it may be
};

// Whether two paths name one file: the same device and inode where both
// exist (a hard link, a symlink, another spelling), else the same path once
// resolved (every symlink followed, also a dangling one a writer would
// create through).
bool same_file(const std::string& a, const std::string& b);

// The first output among `uses` that is also an input or an earlier output:
// (that output's index, the other's). No output may overwrite an input.
std::optional<std::pair<size_t, size_t>> find_clash(const std::vector<FileUse>& uses);
// The refusal for a clash, naming both keys and paths.
std::string clash_message(const FileUse& out, const FileUse& other);
// find_clash and clash_message: "" when every output is safe to write.
std::string file_clash(const std::vector<FileUse>& uses);
// file_clash, then every output checked by not_writable_as_file and every
// input by not_a_regular_file with its max_bytes ("KEY: 'PATH' is a
// FIFO, ..."), before anything is opened: a FIFO would block the open, a
// device (/dev/zero) never end. "" when all may be used. What the
// command-line readers and writers (run's --stats-json, calibrate,
// convert) check.
std::string file_refusal(const std::vector<FileUse>& uses);

// The SHA-256 of `bytes`, 64 lowercase hex digits (OpenSSL).
std::string sha256_hex(const std::string& bytes);
// The same of a file's bytes, read in pieces (a recording may be many GB).
// Throws naming the file when it cannot be read.
std::string sha256_file(const std::string& path);

}  // namespace sf
