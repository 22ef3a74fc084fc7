// SPDX-License-Identifier: Apache-2.0
#include "reload.hpp"

#include <filesystem>
#include <stdexcept>

namespace sf {

std::string Carry::names() const {
  std::string s;
  for (const auto& k : kept) s += (s.empty() ? "" : ", ") + k;
  return s;
}

bool same_node(const GraphPlan& a, size_t i, const GraphPlan& b, size_t j) {
  const NodePlan &x = a.nodes[i], &y = b.nodes[j];
  const auto input = [](const GraphPlan& p, const NodePlan& n) {
    return n.input < 0 ? std::string() : p.nodes[n.input].name;
  };
  return x.name == y.name && x.plugin == y.plugin && x.kind == y.kind &&
         std::string(x.lib->desc().version) == y.lib->desc().version && x.params == y.params &&
         input(a, x) == input(b, y) && x.in_cols == y.in_cols && x.out_cols == y.out_cols && x.flag_col == y.flag_col &&
         x.visible_names == y.visible_names && x.visible_cols == y.visible_cols &&
         x.visible_flag_cols == y.visible_flag_cols && a.block_size == b.block_size;
}

namespace {

// The files a node writes: its output-file parameters' values.
std::vector<std::pair<std::string, std::string>> written(const NodePlan& n) {
  std::vector<std::pair<std::string, std::string>> out;
  const sf_plugin_descriptor& d = n.lib->desc();
  for (uint32_t k = 0; k < d.n_params && k < n.params.size(); ++k)
    if ((d.params[k].flags & SF_PARAM_OUTPUT_FILE) && !n.params[k].text.empty())
      out.emplace_back(n.params[k].key, n.params[k].text);
  return out;
}

}  // namespace

Carry mark_carry(GraphPlan& old, const GraphPlan& next) {
  Carry c;
  // Every node was created with the robot, calibrated: where the robot
  // file, its URDF (the text carries its digest) or the calibration
  // changed, none is carried, so none runs on the old geometry.
  const std::string model_changed =
      old.robot_yaml != next.robot_yaml
          ? "the robot file or its URDF changed"
          : (old.calibration.sha256 != next.calibration.sha256 ? "the calibration changed" : "");
  c.same_driver = model_changed.empty() && same_node(next, 0, old, 0);
  std::vector<bool> carried(next.nodes.size(), false);
  for (size_t i = 0; i < next.nodes.size() && model_changed.empty(); ++i) {
    const int j = old.index_of(next.nodes[i].name);
    if (j >= 0 && same_node(next, i, old, static_cast<size_t>(j))) {
      c.nodes.emplace_back(static_cast<int>(i), j);
      carried[i] = true;
    }
  }
  for (size_t i = 0; i < next.nodes.size(); ++i) {
    if (carried[i]) continue;
    for (const auto& [key, file] : written(next.nodes[i]))
      for (const auto& o : old.nodes)
        for (const auto& [okey, ofile] : written(o))
          if (std::filesystem::weakly_canonical(file) == std::filesystem::weakly_canonical(ofile))
            throw std::runtime_error(
                "nodes." + next.nodes[i].name + "." + key + ": '" + file + "' is the file node '" + o.name +
                "' is writing, and " +
                (model_changed.empty() ? "'" + next.nodes[i].name + "' changed"
                                       : model_changed + ", so every node is made anew with it") +
                ": it would start the file afresh and lose what was written before the reload (give it a new path" +
                (model_changed.empty() ? ", or leave its parameters as they are)" : ", or restart the run)"));
  }
  for (const auto& [i, j] : c.nodes) old.nodes[j].carry_out = true;
  return c;
}

void carry_instances(GraphPlan& old, GraphPlan& next, Carry& c) {
  for (const auto& [i, j] : c.nodes) {
    next.nodes[i].inst = std::move(old.nodes[j].inst);
    next.nodes[i].carried_in = true;
    c.kept.push_back(next.nodes[i].name);
  }
}

}  // namespace sf
