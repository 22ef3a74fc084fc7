// SPDX-License-Identifier: Apache-2.0
// The engine does not know what a robot is. A graph names a robot file
// and, maybe, a calibration of it; a RobotSource reads them into what the
// graph's plugins receive (an sf_robot, opaque here). The domain floor
// (model/) provides strainflow's; the engine only carries what it returns.
#pragma once

#include <strainflow/abi.h>

#include <cstdint>
#include <memory>
#include <string>

namespace sf {

// A robot as loaded.
class LoadedRobot {
 public:
  virtual ~LoadedRobot() = default;
  // What a plugin built for ABI `abi_major`.`abi_minor` receives, or
  // nullptr when this robot has no form that ABI knows; then `refusal`
  // says why, naming the robot file.
  virtual const sf_robot* for_abi(uint32_t abi_major, uint32_t abi_minor, std::string& refusal) const = 0;
  // Its shape and channel layout, in words (`strainflow validate`).
  virtual std::string describe() const = 0;
  // Which kind of node makes `channel` on this robot, in words ("a chain
  // stage"), for a graph that needs it and has no such node; "" when the
  // name means nothing to the robot.
  virtual std::string maker_of(const std::string& /*channel*/) const { return ""; }
};

// The graph's calibration file, in force.
struct CalibrationInForce {
  std::string file;      // as resolved against the graph's folder
  std::string sha256;    // of the file's bytes
  std::string text;      // the file itself
  std::string created;   // its `created:` stamp
  std::string corrects;  // what it corrects, in words ("12 channels, 3 encoders, 2 links' geometry")
};

struct RobotInForce {
  std::shared_ptr<const LoadedRobot> robot;
  std::string text;                // the robot file's text (every binding's robot_yaml)
  CalibrationInForce calibration;  // file "" for none
};

class RobotSource {
 public:
  virtual ~RobotSource() = default;
  // Reads `robot_file` and applies `calibration_file` ("" for none) to it.
  // Throws ConfigError naming the file, line, column and key of what is wrong.
  virtual RobotInForce load(const std::string& robot_file, const std::string& calibration_file) const = 0;
};

}  // namespace sf
