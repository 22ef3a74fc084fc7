// SPDX-License-Identifier: Apache-2.0
// Reloading a running graph (docs/architecture.md, "Reload"): which nodes
// of the new plan are the same as the old one's, and carrying their running
// instances across. strainflow run's SIGHUP and the engine's tests use it.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "plan.hpp"

namespace sf {

struct Carry {
  std::vector<std::pair<int, int>> nodes;  // (node in the new plan, node in the old)
  bool same_driver = false;
  std::string names() const;  // "acquire, rec, csv" (set by carry_instances)
  std::vector<std::string> kept;
};

// The same node: plugin and version, parameters, input, and every column
// it reads, writes or sees (its instance's binding stays true).
bool same_node(const GraphPlan& a, size_t i, const GraphPlan& b, size_t j);

// Before the old pipeline stops: the nodes to carry, marked carry_out in
// `old` (their stop() is then not called); none where the robot (its file
// or its URDF) or the calibration changed, since every node was created
// with them. Throws (marking nothing) when a
// node of `next` that is not carried would write a file a node of `old`
// is writing: it would start that file afresh, and what was recorded
// before the reload would be lost.
Carry mark_carry(GraphPlan& old, const GraphPlan& next);

// After it stopped (joined): their instances moved into `next`, marked
// carried_in (their start() is not called). `old` must outlive them: their
// bindings point into its columns.
void carry_instances(GraphPlan& old, GraphPlan& next, Carry& c);

}  // namespace sf
