// SPDX-License-Identifier: Apache-2.0
// Calibration files, as `strainflow calibrate` writes them: corrections to
// what the robot file and the board's nominal data assume, learned from
// reference measurements (docs/calibration.md). This is the format's one
// reader and one writer: calibrate writes it, the graph's loader checks it
// against the robot file and applies its geometry, condition applies its
// gains, offsets and encoder offsets, and record and mcap store it.
//
// A graph applies one with its top-level `calibration:` key: the file is
// checked against the graph's robot file (by SHA-256), its geometry reaches
// every plugin through the robot, and the other sections go to each node
// with a `calibration` parameter.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/src/robot_source.hpp"
#include "robot_model.hpp"

namespace sf {

// What a calibration may correct, and by how much: the reader refuses a
// file beyond these, the writer refuses to write one.
struct CalibrationBounds {
  static constexpr double kGainMin = 0.5, kGainMax = 2;      // a strain channel's gain
  static constexpr double kOffsetMax = 0.05;                 // a strain channel's offset, |m/m|
  static constexpr double kEncoderOffsetMax = 0.5;           // a joint encoder's offset, |rad|
  static constexpr double kLeverMin = 1e-4, kLeverMax = 10;  // a torsion lever arm, m
};

struct CalibrationFile {
  static constexpr int kVersion = 1;
  std::string created;                   // UTC, ISO 8601
  std::string tool;                      // what wrote it
  std::string robot_file, robot_sha256;  // the robot file it was fitted to
  std::string robot_where;               // where its sha256 stands (file:line:col)
  struct Input {
    std::string file, sha256;
  };
  Input recording, references, zero, shunt;  // what it was fitted from (zero, shunt: if the campaign had them)
  std::vector<std::string> fit;              // the parameter groups fitted
  std::string estimator, chain;
  std::vector<std::pair<std::string, double>> residuals;  // in the file's order
  // The parameters the poses left near their priors, with their standard
  // errors (files before the priors called them `held`: read as these).
  struct AtPrior {
    std::string parameter;
    double standard_error = 0;
  };
  std::vector<AtPrior> at_prior;
  // Each entry keeps where it stands ("file:line:col"), for the refusals
  // of whoever checks its names against a robot.
  struct Link {
    std::string link, where;
    std::vector<double> gage_sets, gage_sets_se;  // m from the clamped end
    std::optional<double> torsion_depth, torsion_depth_se;
  };
  std::vector<Link> geometry;
  struct Channel {
    std::string name, where;
    std::optional<double> gain, offset, gain_se, offset_se;
  };
  std::vector<Channel> channels;
  struct Joint {
    std::string name, where;
    std::optional<double> offset, se;
  };
  std::vector<Joint> joints;
};

// Parses `text` (read from `path`): refuses (ConfigError naming
// file:line:col and the key) any unknown key, a wrong version, a number
// that is not one or lies beyond CalibrationBounds, a missing robot hash.
// Names are not checked here: they belong to a robot (check_calibration).
CalibrationFile parse_calibration(const std::string& text, const std::string& path);
// The file's text. Throws std::invalid_argument naming the entry when a
// value lies beyond CalibrationBounds or is not finite.
std::string write_calibration(const CalibrationFile& c);

// Refuses (ConfigError at the entry) a channel that is not one of
// `strains`, a joint that is not one of `joints`.
void check_calibration_names(const CalibrationFile& c, const std::vector<std::string>& strains,
                             const std::vector<std::string>& joints);

// Loads `path`, refuses it unless parse_calibration takes it, its
// robot.sha256 is that of `robot_yaml` and its names are the robot's, and
// applies its geometry section to `robot`'s flexible links (keyed by their
// URDF link names: l2 and l3 on the paper's arm).
CalibrationInForce apply_calibration(const std::string& path, const std::string& robot_yaml, RobotModel& robot);

}  // namespace sf
