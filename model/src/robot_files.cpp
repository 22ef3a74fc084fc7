// SPDX-License-Identifier: Apache-2.0
#include "robot_files.hpp"

#include <memory>
#include <utility>

#include "calibration.hpp"
#include "robot.hpp"
#include "robot_abi.hpp"

namespace sf {
namespace {

class RobotFiles final : public RobotSource {
 public:
  RobotInForce load(const std::string& robot_file, const std::string& calibration_file) const override {
    RobotInForce r;
    RobotModel m = load_robot_model(robot_file, &r.text);
    if (!calibration_file.empty()) r.calibration = apply_calibration(calibration_file, r.text, m);
    r.robot = std::make_shared<const RobotAbi>(std::move(m), robot_file);
    return r;
  }
};

}  // namespace

const RobotSource& robot_files() {
  static const RobotFiles files;
  return files;
}

}  // namespace sf
