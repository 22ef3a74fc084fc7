// SPDX-License-Identifier: Apache-2.0
// Graph and robot files: any text is parsed into a description or refused
// with a ConfigError; anything else (a crash, an abort, another exception,
// a hang, unbounded memory) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/src/yaml_value.hpp"
#include "model/src/robot.hpp"
#include "model/src/robot_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    sf::parse_graph(text, "/fuzz/graph.yaml", {"nodes.fuzz.plugin=null"});
  } catch (const sf::ConfigError&) {
  }
  try {
    const sf::YamlDocument doc = sf::parse_yaml(text, "robot.yaml");
    sf::parse_robot(doc.root, doc.src);
  } catch (const sf::ConfigError&) {
  }
  return 0;
}
