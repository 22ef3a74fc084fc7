// SPDX-License-Identifier: Apache-2.0
// --robots: one pipeline per robot id, in one process (a fleet of arms).
// Each copy of the graph has every node's robot_id parameter set to its id
// and every "{robot}" in the graph and in --set replaced by it (a file path
// or partition of its own: 'est-{robot}.csv', 'arm{robot}').
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "core/src/plan.hpp"
#include "model/src/robot_files.hpp"

namespace sf::cli {

inline constexpr size_t kMaxFleet = 64;  // pipelines per process

// "1-16", "1,3,5-8": ids in [0, 4294967295], none twice, at most kMaxFleet.
bool parse_robot_list(const std::string& text, std::vector<uint32_t>& out, std::string& err);

struct FleetMember {
  uint32_t robot_id = 0;
  std::unique_ptr<GraphPlan> plan;
};
// The plans: one per --robots id, or the graph alone without --robots.
// Throws what load_graph throws, and refuses a graph whose copies would
// share a file (a `path` without {robot}) or that has no robot_id to set.
std::vector<FleetMember> load_fleet(const GraphArgs& a, const LoadOptions& opts = {});

}  // namespace sf::cli
