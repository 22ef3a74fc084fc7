// SPDX-License-Identifier: Apache-2.0
// The paper's arm in its own form (docs/model.md section 7, the robot
// files before URDF and sidecar): the one adapter between it and the
// robot model every plugin of ABI 2.x reads. It reads that form into the
// model (with a notice naming the sidecar that replaces it); RobotAbi
// gives plugins of ABI 1.x their struct through sf::paper_arm_of
// (strainflow/paper_arm.hpp) when a robot, in either form, has the
// paper's shape.
#pragma once

#include <strainflow/paper_arm.hpp>

#include <string>

#include "robot_model.hpp"

namespace sf {

// The paper's form's arm in the general model: a yaw about +Y of G, a
// shoulder and an elbow about +Z of P, a fixed wrist; G has y up.
// Actuators ab and de always (their channels are in every 1.x scan), with
// zero geometry where the robot file gives none.
RobotModel model_of_paper_robot(const sf_paper_arm& r);

// The one line a load of the paper's form prints (stderr): the sidecar
// form of the same arm, which replaces it.
std::string paper_form_notice(const std::string& file);

}  // namespace sf
