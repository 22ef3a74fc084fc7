// SPDX-License-Identifier: Apache-2.0
// The recording reader: any bytes are read as whole blocks, a cut, or
// refused (std::runtime_error, DamageError); with salvage (the first
// byte's low bit) damaged stretches are skipped.
#include <strainflow/recording.hpp>

#include <string>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const bool salvage = data[0] & 1;
  const std::string path = sf::fuzz::write_input("recording", data + 1, size - 1);
  if (path.empty()) return 0;
  try {
    sf::rec::Reader r(path, salvage);
    sf::rec::BlockData b;
    for (int k = 0; k < 100000 && r.next(b) == sf::rec::Reader::Status::kBlock; ++k) {
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
