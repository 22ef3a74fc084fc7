// SPDX-License-Identifier: Apache-2.0
// A robot's URDF: any file is read (urdfdom accepts it and every number
// and axis is sound) or refused naming the file; one that is read is then
// described by a sidecar over its own links, turned into the plugins'
// sf_robot and its chain composed, none of which may crash.
#include <strainflow/estimation/kinematics.hpp>

#include <fstream>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"
#include "model/src/robot_urdf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string urdf = sf::fuzz::write_input("urdf", data, size);
  if (urdf.empty()) return 0;
  try {
    const sf::UrdfTree t = sf::read_urdf(urdf);
    if (t.joints.empty()) return 0;
    // The EECP on the last joint's child, its parent link flexible.
    const sf::RobotJoint& last = t.joints.back();
    const std::string side = urdf + ".yaml";
    std::ofstream(side) << "urdf: " << urdf << "\neecp: {link: '" << last.child << "', offset: [0.1, 0, 0]}\n"
                        << "flexible:\n  '" << last.parent
                        << "': {gage_sets: [0.01, 0.02, 0.03], rosette_x: 0.02, section: {h: 0.01, b: 0.01}, "
                           "length: 0.05}\n";
    const sf::RobotAbi abi(sf::load_robot_model(side));
    const sf::est::KinChain c = sf::est::KinChain::of(abi.robot());
    std::vector<double> q(c.moving(), 0.3);
    std::vector<sf::est::Vec3> d(c.flexible(), sf::est::Vec3(1e-3, 1e-3, 1e-3)), r = d;
    sf::est::KinChain::Output o;
    c.exact({q.data(), d.data(), r.data()}, o);
    c.superposition({q.data(), d.data(), r.data()}, o);
  } catch (const std::exception&) {
  }
  return 0;
}
