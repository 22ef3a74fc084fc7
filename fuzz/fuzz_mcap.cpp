// SPDX-License-Identifier: Apache-2.0
// The MCAP reader under strainflow's scans: any bytes are read as scans, a
// cut, or refused (std::runtime_error, DamageError); never a crash, a hang
// or an allocation the file merely claims.
#include <strainflow/mcap_scans.hpp>

#include <string>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = sf::fuzz::write_input("mcap", data, size);
  if (path.empty()) return 0;
  try {
    sf::mcap::ScanReader r(path);
    sf::rec::BlockData b;
    for (int k = 0; k < 100000 && r.next(b) == sf::rec::ReadStatus::kBlock; ++k) {
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
