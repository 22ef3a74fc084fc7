// SPDX-License-Identifier: Apache-2.0
// Robot geometry files (docs/model.md sections 1, 5 and 7): parsed and
// validated into the sf_robot that every plugin receives.
#pragma once

#include <strainflow/abi.h>

#include <string>

#include "robot_model.hpp"
#include "value.hpp"

namespace sf {

// Loads `path`; every error names the file, line, column and key path.
// `text`, if given, receives the file's text (for provenance).
// A robot file is either a sidecar naming a URDF (docs/robots.md) or the
// paper's arm in its own form (docs/model.md section 7).
// `text` receives the robot's identity: the file's text, and for a
// sidecar the URDF's sha256 after it, as a YAML comment.
RobotModel load_robot_model(const std::string& path, std::string* text = nullptr);
// The robot as plugins of ABI 1.x receive it: refused unless the arm has
// the paper's shape.
sf_robot load_robot(const std::string& path, std::string* text = nullptr);
sf_robot abi1_robot(const RobotModel& m, const std::string& path);
sf_robot parse_robot(const Value& root, const Source& src);
RobotModel parse_sidecar(const Value& root, const Source& src);

}  // namespace sf
