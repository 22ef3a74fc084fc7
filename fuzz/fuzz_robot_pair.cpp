// SPDX-License-Identifier: Apache-2.0
// A robot's sidecar and its URDF, both hostile: the input is the sidecar
// (YAML) up to a line "---urdf---", then the URDF it names (written beside
// it as arm.urdf). Either is refused naming its file, or the pair loads:
// its every name is then one thing (no generated channel twice), its
// numbers are of the documented ranges, and its chain composes without a
// crash.
#include <strainflow/estimation/kinematics.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size), cut = "\n---urdf---\n";
  const size_t at = in.find(cut);
  if (at == std::string::npos) return 0;
  // A folder of this process's own, the two files in it.
  static const std::string dir = [] {
    const std::string d = "/tmp/sf_fuzz_pair_" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  const std::string side = dir + "/arm.yaml", urdf = dir + "/arm.urdf";
  std::ofstream(side, std::ios::binary) << in.substr(0, at);
  std::ofstream(urdf, std::ios::binary) << in.substr(at + cut.size());
  try {
    const sf::RobotAbi abi(sf::load_robot_model(side));
    const sf_robot& r = abi.robot();
    std::set<std::string> seen;
    for (uint32_t k = 0; k < r.n_channels; ++k)
      if (!seen.insert(r.channels[k]).second) __builtin_trap();  // a channel twice passed the registry
    const sf::est::KinChain c = sf::est::KinChain::of(r);
    std::vector<double> q(c.moving(), 0.3);
    std::vector<sf::est::Vec3> d(c.flexible(), sf::est::Vec3(1e-3, 1e-3, 1e-3)), rot = d;
    sf::est::KinChain::Output o;
    c.exact({q.data(), d.data(), rot.data()}, o);
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(o.eecp[k])) __builtin_trap();  // numbers in range compose to finite positions
  } catch (const std::exception&) {
  }
  return 0;
}
