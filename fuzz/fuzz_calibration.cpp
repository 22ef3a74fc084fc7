// SPDX-License-Identifier: Apache-2.0
// The condition stage's calibration file, in the plugin harness: any file
// is accepted (finite offsets and gains of known channels) or refused
// naming its line.
#include <strainflow/channels.hpp>
#include <strainflow/testing/harness.hpp>

#include <string>

#include "fuzz_plugin.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  sf::fuzz::keep_plugin_loaded("condition");
  const std::string path = sf::fuzz::write_input("calibration", data, size);
  if (path.empty()) return 0;
  try {
    sf::testing::Harness h(STRAINFLOW_ROBOT, 8);
    h.source(sf::channels::robot_scan(h.robot()));
    h.add("condition", "{source: strain, calibration: " + path + "}");
    h.start();
    h.set_scans(8);
    h.push();
    h.stop();
  } catch (const std::exception&) {
  }
  return 0;
}
