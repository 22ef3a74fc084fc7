// SPDX-License-Identifier: Apache-2.0
// strainflow's robots for the engine: robot files (robot.cpp) and their
// calibrations (calibration.cpp) as the RobotSource a graph is resolved
// with (robot_source.hpp); and the engine's graph entry points with it.
#pragma once

#include <string>
#include <vector>

#include "core/src/graph.hpp"

namespace sf {

// Robot files as docs/robots.md describes them, URDF + sidecar or the
// paper's arm in its own form; a calibration checked against the robot
// file's SHA-256 and its geometry applied.
const RobotSource& robot_files();

inline GraphPlan resolve_graph(const GraphDesc& desc) { return resolve_graph(robot_files(), desc); }
inline GraphPlan load_graph_text(const std::string& text, const std::string& name,
                                 const std::vector<std::string>& overrides = {}, const LoadOptions& opts = {}) {
  return load_graph_text(robot_files(), text, name, overrides, opts);
}
inline GraphPlan load_graph(const std::string& path, const std::vector<std::string>& overrides = {}) {
  return load_graph(robot_files(), path, overrides);
}

}  // namespace sf
