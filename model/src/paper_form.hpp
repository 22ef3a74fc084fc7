// SPDX-License-Identifier: Apache-2.0
// The paper's arm in its own form (docs/model.md section 7, the robot
// files before URDF and sidecar): the one adapter between it and the
// robot model every plugin of ABI 2.x reads. It reads that form into the
// model (with a notice naming the sidecar that replaces it), and is the
// one place plugins of ABI 1.x get their struct from (RobotAbi::for_abi
// through paper_arm_of), when a robot, in either form, has the paper's
// shape.
#pragma once

#include <strainflow/paper_arm.h>
#include <strainflow/robot.h>

#include <string>

#include "robot_model.hpp"

namespace sf {

// The paper's arm (docs/model.md section 1): a yaw about +Y at the base's
// origin, a shoulder and an elbow about +Z, a fixed wrist turned about +Z
// only, the links of the shoulder and the elbow flexible with channels
// l2_* and l3_*, each as long as the distance to the next joint, the EECP
// on the end effector's +x. Fills `out` and returns "" when `r` has that
// shape; otherwise returns why not.
std::string paper_arm_of(const sf_robot& r, sf_paper_arm& out);

// The paper's form's arm in the general model: a yaw about +Y of G, a
// shoulder and an elbow about +Z of P, a fixed wrist; G has y up.
// Actuators ab and de always (their channels are in every 1.x scan), with
// zero geometry where the robot file gives none.
RobotModel model_of_paper_robot(const sf_paper_arm& r);

// The one line a load of the paper's form prints (stderr): the sidecar
// form of the same arm, which replaces it.
std::string paper_form_notice(const std::string& file);

}  // namespace sf
