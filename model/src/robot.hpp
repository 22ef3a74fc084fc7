// SPDX-License-Identifier: Apache-2.0
// Robot geometry files (docs/model.md sections 1, 5 and 7): parsed and
// validated into the sf_robot that every plugin receives.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/paper_arm.h>

#include <string>

#include "core/src/value.hpp"
#include "robot_model.hpp"

namespace sf {

// Loads `path`; every error names the file, line, column and key path.
// `text`, if given, receives the file's text (for provenance).
// A robot file is either a sidecar naming a URDF (docs/robots.md) or the
// paper's arm in its own form (docs/model.md section 7).
// `text` receives the robot's identity: the file's text, and for a
// sidecar the URDF's sha256 after it, as a YAML comment.
RobotModel load_robot_model(const std::string& path, std::string* text = nullptr);
// The paper's arm (the robot plugins of ABI 1.x receive): refused unless
// the arm has that shape.
sf_paper_arm load_paper_arm(const std::string& path, std::string* text = nullptr);
// What says a robot is not the paper's arm: `why`, after the file.
std::string abi1_refusal(const std::string& robot_file, const std::string& why);
sf_paper_arm parse_robot(const Value& root, const Source& src);
RobotModel parse_sidecar(const Value& root, const Source& src);

}  // namespace sf
