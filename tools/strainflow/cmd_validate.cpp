// SPDX-License-Identifier: Apache-2.0
// strainflow validate GRAPH [--set KEY=VALUE]...
#include <cstdio>

#include "cli.hpp"
#include "core/src/files.hpp"
#include "core/src/yaml_value.hpp"
#include "fleet.hpp"
#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"
#include "model/src/robot_files.hpp"

namespace sf::cli {

namespace {

// A robot file rather than a graph: its top level names a URDF, or has
// the paper's form's `links`.
bool is_robot_file(const GraphArgs& a) {
  if (!a.sets.empty() || !a.robots.empty()) return false;
  try {
    const YamlDocument doc = parse_yaml(read_config_file(a.graph, "graph file"), a.graph);
    return doc.root.is_map() && (doc.root["urdf"].defined() || doc.root["links"].defined()) &&
           !doc.root["nodes"].defined();
  } catch (const std::exception&) {
    return false;  // the graph's own load says what is wrong
  }
}

}  // namespace

int cmd_validate(int argc, char** argv) {
  GraphArgs a;
  std::string err;
  if (!parse_graph_args("validate", argc, argv, a, err)) return usage_error("validate", err);
  try {
    if (is_robot_file(a)) {
      const RobotAbi r(load_robot_model(a.graph));
      const std::string& why = r.why_not_paper();
      std::printf("%s: ok: %s", a.graph.c_str(), describe_robot(r.model()).c_str());
      std::printf("  plugins of ABI 1.x: %s\n",
                  why.empty() ? "take it (the paper's shape)" : ("cannot take it: " + why).c_str());
      return kExitCompleted;
    }
    const std::vector<FleetMember> fleet = load_fleet(a);
    if (!a.robots.empty()) std::printf("%s: --robots: %zu pipelines\n", a.graph.c_str(), fleet.size());
    const GraphPlan& plan = *fleet[0].plan;
    std::printf("%s: ok: %zu nodes, %zu channels, block %u scans, pool %zu blocks (%.1f MiB)\n", a.graph.c_str(),
                plan.nodes.size(), plan.column_names.size(), plan.block_size, plan.pool_blocks,
                static_cast<double>(plan.pool_bytes) / 1048576.0);
    for (const auto& n : plan.nodes)
      std::printf("  %-12s %-10s %-7s %-16s worker %d%s%s\n", n.name.c_str(), n.plugin.c_str(), kind_name(n.kind),
                  n.input >= 0 ? ("<- " + plan.nodes[n.input].name).c_str() : "", n.worker, n.fused ? " (fused)" : "",
                  n.in_policy == EdgePolicy::kDrop ? " (drop)" : "");
    std::printf("  threads: %s: %zu workers\n", plan.threads.text().c_str(), plan.workers.size());
    std::printf("  %s", plan.robot->describe().c_str());
    if (!plan.balance_run.empty())
      std::printf(
          "  balanced while it runs: %s to %s may move onto worker %d, one node at a time, by their measured "
          "costs\n",
          plan.nodes[plan.balance_run[0]].name.c_str(),
          plan.nodes[plan.balance_run[plan.balance_run.size() - 2]].name.c_str(), plan.nodes[0].worker);
    if (!plan.calibration.file.empty())
      std::printf("  calibration: %s (sha256 %s, created %s): %s\n", plan.calibration.file.c_str(),
                  plan.calibration.sha256.c_str(),
                  plan.calibration.created.empty() ? "?" : plan.calibration.created.c_str(),
                  plan.calibration.corrects.c_str());
    return kExitCompleted;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitUsage;
  }
}

}  // namespace sf::cli
