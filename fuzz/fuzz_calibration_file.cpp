// SPDX-License-Identifier: Apache-2.0
// The calibration file's reader and writer (model/src/calibration.cpp):
// any bytes are taken or refused with a ConfigError; whatever the reader
// takes, the writer writes, and the reader takes that back to the same
// file, to the bit.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "core/src/value.hpp"
#include "model/src/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sf::CalibrationFile c;
  try {
    c = sf::parse_calibration(text, "fuzz.yaml");
  } catch (const sf::ConfigError&) {
    return 0;
  }
  const std::string once = sf::write_calibration(c);  // throws (and the fuzzer stops) if it cannot
  const std::string twice = sf::write_calibration(sf::parse_calibration(once, "written.yaml"));
  if (once != twice) std::abort();
  return 0;
}
