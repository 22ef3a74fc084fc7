// SPDX-License-Identifier: Apache-2.0
#include "fleet.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <set>
#include <stdexcept>

#include "core/src/files.hpp"
#include "model/src/robot_files.hpp"

namespace sf::cli {
namespace {

std::string substitute(std::string s, uint32_t id) {
  const std::string key = "{robot}", v = std::to_string(id);
  for (size_t at = s.find(key); at != std::string::npos; at = s.find(key, at + v.size())) s.replace(at, key.size(), v);
  return s;
}

bool parse_id(const std::string& t, uint64_t& out) {
  if (t.empty() || t.size() > 10 || t.find_first_not_of("0123456789") != std::string::npos) return false;
  out = std::strtoull(t.c_str(), nullptr, 10);
  return out <= 4294967295ull;
}

}  // namespace

bool parse_robot_list(const std::string& text, std::vector<uint32_t>& out, std::string& err) {
  out.clear();
  std::set<uint32_t> seen;
  size_t from = 0;
  while (from <= text.size()) {
    const size_t comma = std::min(text.find(',', from), text.size());
    const std::string item = text.substr(from, comma - from);
    const size_t dash = item.find('-');
    uint64_t lo = 0, hi = 0;
    const bool ok = dash == std::string::npos
                        ? parse_id(item, lo) && (hi = lo, true)
                        : parse_id(item.substr(0, dash), lo) && parse_id(item.substr(dash + 1), hi);
    if (!ok || hi < lo) {
      err = "--robots: expected robot ids like 1-16 or 1,3,5-8 (each in [0, 4294967295]), found '" + item + "'";
      return false;
    }
    if (hi - lo + 1 + out.size() > kMaxFleet) {
      err = "--robots: more than " + std::to_string(kMaxFleet) + " pipelines in one process ('" + text +
            "'); run several processes";
      return false;
    }
    for (uint64_t id = lo; id <= hi; ++id) {
      if (!seen.insert(static_cast<uint32_t>(id)).second) {
        err = "--robots: robot " + std::to_string(id) + " twice in '" + text + "'";
        return false;
      }
      out.push_back(static_cast<uint32_t>(id));
    }
    from = comma + 1;
  }
  return true;
}

std::vector<FleetMember> load_fleet(const GraphArgs& a, const LoadOptions& opts) {
  const std::string text = read_config_file(a.graph, "graph file");
  std::vector<FleetMember> fleet;
  if (a.robots.empty()) {
    fleet.push_back({0, std::make_unique<GraphPlan>(load_graph_text(text, a.graph, a.sets, opts))});
    return fleet;
  }
  // Which nodes take a robot id: resolved (plugins' parameter lists), not instantiated.
  const auto sets_for = [&](uint32_t id) {
    std::vector<std::string> s;
    for (const auto& x : a.sets) s.push_back(substitute(x, id));
    return s;
  };
  const GraphPlan probe = resolve_graph(parse_graph(substitute(text, a.robots[0]), a.graph, sets_for(a.robots[0])));
  std::vector<std::string> keyed;
  for (const auto& n : probe.nodes)
    if (n.find_param("robot_id")) keyed.push_back(n.name);
  if (keyed.empty())
    throw std::invalid_argument(a.graph +
                                ": --robots: no node has a robot_id parameter (dds, dds_in, ...): every "
                                "copy would be the same robot");
  for (const uint32_t id : a.robots) {
    std::vector<std::string> sets = sets_for(id);
    for (const auto& n : keyed) sets.push_back("nodes." + n + ".robot_id=" + std::to_string(id));
    fleet.push_back({id, std::make_unique<GraphPlan>(load_graph_text(
                             substitute(text, id), a.graph + " (robot " + std::to_string(id) + ")", sets, opts))});
  }
  // Copies that would write one file: a `path` without {robot}.
  if (fleet.size() > 1)
    for (size_t i = 0; i < fleet[0].plan->nodes.size(); ++i) {
      const ParamValue* p0 = fleet[0].plan->nodes[i].find_param("path");
      const ParamValue* p1 = fleet[1].plan->nodes[i].find_param("path");
      if (p0 && p1 && !p0->text.empty() && p0->text == p1->text)
        throw std::invalid_argument(a.graph + ": --robots: nodes." + fleet[0].plan->nodes[i].name + ".path is '" +
                                    p0->text + "' for every robot: put {robot} in it ('" + "est-{robot}.csv')");
    }
  // One robot's output on another's input or output.
  std::vector<FileUse> all{{"the graph file", a.graph, false}};
  for (const auto& m : fleet)
    for (FileUse u : m.plan->files) {
      u.key = "robot " + std::to_string(m.robot_id) + ": " + u.key;
      all.push_back(std::move(u));
    }
  if (const std::string why = file_clash(all); !why.empty())
    throw std::invalid_argument(a.graph + ": --robots: " + why);
  return fleet;
}

}  // namespace sf::cli
