// SPDX-License-Identifier: Apache-2.0
// A robot model as plugins receive it: the sf_robot of ABI 2.0 (with the
// strings and arrays it points into), and for plugins of ABI 1.x the
// paper's arm, when the robot has that shape.
#pragma once

#include <strainflow/paper_arm.h>
#include <strainflow/robot.h>

#include <string>
#include <vector>

#include "core/src/robot_source.hpp"
#include "robot_model.hpp"

namespace sf {

// What the engine carries to plugins (robot_source.hpp): `file` is what a
// refusal names.
class RobotAbi final : public LoadedRobot {
 public:
  explicit RobotAbi(RobotModel model, std::string file = "the robot");
  RobotAbi(const RobotAbi&) = delete;
  RobotAbi& operator=(const RobotAbi&) = delete;

  const RobotModel& model() const { return model_; }
  const sf_robot& robot() const { return robot_; }
  // The 1.x robot, or nullptr when the arm is not the paper's shape.
  const sf_paper_arm* paper() const { return why_not_paper_.empty() ? &paper_ : nullptr; }
  const std::string& why_not_paper() const { return why_not_paper_; }

  // ABI 2: robot(); ABI 1: paper(), or nullptr and abi1_refusal().
  const sf_robot* for_abi(uint32_t abi_major, uint32_t abi_minor, std::string& refusal) const override;
  std::string describe() const override { return describe_robot(model_); }
  std::string maker_of(const std::string& channel) const override;

 private:
  RobotModel model_;
  std::string file_;
  std::vector<std::string> layout_;
  std::vector<const char*> layout_ptrs_;
  std::vector<sf_joint> joints_;
  std::vector<sf_flexible_link> flexible_;
  std::vector<sf_actuator> actuators_;
  sf_robot robot_{};
  sf_paper_arm paper_{};
  std::string why_not_paper_;
  std::string not_x_;  // a flexible link whose beam is not along its +x (ABI 2.3's), or ""
  std::string mimic_;  // a joint that mimics another (ABI 2.3's), or ""
};

}  // namespace sf
