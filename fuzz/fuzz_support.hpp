// SPDX-License-Identifier: Apache-2.0
// What the fuzz targets that read a file share: the input written to a
// file of this process's own.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace sf::fuzz {

// Writes `size` bytes to /tmp/sf_fuzz_NAME_PID; returns the path ("" if
// it could not be written).
inline std::string write_input(const char* name, const uint8_t* data, size_t size) {
  const std::string path = "/tmp/sf_fuzz_" + std::string(name) + "_" + std::to_string(::getpid());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return "";
  const bool ok = std::fwrite(data, 1, size, f) == size;
  return std::fclose(f) == 0 && ok ? path : "";
}

}  // namespace sf::fuzz
