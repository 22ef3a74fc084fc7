// SPDX-License-Identifier: Apache-2.0
// The replay driver reading a Scan CSV, in the plugin harness: any file is
// read to its end, or refused at create or read with a message.
#include <strainflow/testing/harness.hpp>

#include <string>

#include "fuzz_plugin.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  sf::fuzz::keep_plugin_loaded("replay");
  const std::string path = sf::fuzz::write_input("scan_csv", data, size);
  if (path.empty()) return 0;
  try {
    sf::testing::Harness h(STRAINFLOW_ROBOT, 64);
    h.add("replay", "{path: " + path + ", speed: 0, progress: false}");
    h.start();
    for (int k = 0; k < 10000; ++k) {
      const int rc = h.read(64, 1'000'000);
      if (rc != SF_OK) break;  // the end, or a refusal with its message in error()
    }
    h.stop();
  } catch (const std::exception&) {  // refused at create: the message names the cause
  }
  return 0;
}
