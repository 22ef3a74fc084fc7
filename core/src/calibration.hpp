// SPDX-License-Identifier: Apache-2.0
// Calibration files, as `strainflow calibrate` writes them: corrections to
// what the robot file and the board's nominal data assume, learned from
// reference measurements (docs/calibration.md). A graph applies one with its top-level `calibration:`
// key: the file is checked against the graph's robot file (by SHA-256), its
// geometry corrections reach every plugin through the robot, and its
// per-channel gains, offsets and encoder offsets go to each node with a
// `calibration` parameter (condition applies them; record and mcap store
// the file and its hash in their header).
#pragma once

#include <strainflow/abi.h>

#include "robot_model.hpp"

#include <string>

namespace sf {

// The SHA-256 of `bytes`, 64 lowercase hex digits (OpenSSL).
std::string sha256_hex(const std::string& bytes);
// The same of a file's bytes, read in pieces (a recording may be many GB).
// Throws naming the file when it cannot be read.
std::string sha256_file(const std::string& path);

struct CalibrationInForce {
  std::string file;                         // as resolved against the graph's folder
  std::string sha256;                       // of the file's bytes
  std::string text;                         // the file itself
  std::string created;                      // its `created:` stamp
  int channels = 0, joints = 0, links = 0;  // how many entries each section corrects
};

// Loads `path`, refuses it (ConfigError naming file:line:col and the key)
// unless every entry is well formed and its robot.sha256 is that of
// `robot_yaml`, and applies its geometry section to `robot`'s flexible
// links (keyed by their URDF link names: l2 and l3 on the paper's arm).
CalibrationInForce apply_calibration(const std::string& path, const std::string& robot_yaml, RobotModel& robot);

// What record and mcap store in their header's calibration field.
std::string calibration_header(const CalibrationInForce& c);

}  // namespace sf
