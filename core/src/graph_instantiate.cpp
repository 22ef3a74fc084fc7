// SPDX-License-Identifier: Apache-2.0
// Graph step 3, instantiate: each node's plugin created with its checked
// parameters, its channels given columns in the block and bound, and the
// block pool sized. Also load_graph(), all three steps.
#include <strainflow/simd.hpp>
#include <strainflow/spsc_queue.hpp>

#include <unistd.h>

#include <algorithm>
#include <string_view>
#include <unordered_set>

#include "block_arena.hpp"
#include "descriptor_check.hpp"
#include "files.hpp"
#include "graph.hpp"

namespace sf {

Visible assign_columns(NodeColumns& n, const sf_io& io, const Visible& upstream, sf_kind kind,
                       const std::string& plugin, const std::string& node, const std::string& input_name,
                       std::vector<std::string>& column_names, size_t& n_flag_columns, const LoadedRobot* robot) {
  if (const std::string why = check_io_table(io); !why.empty())
    throw ChannelError("plugin '" + plugin + "' " + why, false);
  std::unordered_set<std::string_view> own_inputs;
  for (uint32_t k = 0; k < io.n_inputs; ++k) {
    const std::string c = io.inputs[k];
    if (c == "*") continue;
    n.in_names.push_back(c);
    own_inputs.insert(io.inputs[k]);
    const auto it = upstream.cols.find(c);
    if (it == upstream.cols.end()) {
      std::vector<std::string> have;
      for (const auto& v : upstream.cols) have.push_back(v.first);
      const std::string near = nearest(c, have);
      const std::string maker = robot ? robot->maker_of(c) : "";
      throw ChannelError("plugin '" + plugin + "' needs channel '" + c + "', which its input '" + input_name +
                             "' does not carry" + (near.empty() ? "" : " (nearest: '" + near + "')") +
                             (maker.empty() ? "" : "; " + maker + " makes it: put one upstream of this node"),
                         true);
    }
    n.in_cols.push_back(it->second);
  }
  for (uint32_t k = 0; k < io.n_outputs; ++k) {
    const std::string c = io.outputs[k];
    // An output may shadow one of the node's own inputs (a filter's
    // outputs keep their inputs' names): it gets a fresh column, so
    // nodes upstream of this one still see the raw values.
    // (check_io_table refused an output listed twice.)
    const bool shadows = own_inputs.count(io.outputs[k]) != 0;
    if (upstream.cols.count(c) && !shadows)
      throw ChannelError("plugin '" + plugin + "' produces channel '" + c + "', already produced upstream by '" +
                             upstream.producer.at(c) + "'",
                         false);
    n.out_names.push_back(c);
    n.out_cols.push_back(static_cast<int32_t>(column_names.size()));
    column_names.push_back(c);
  }
  if (kind != SF_KIND_SINK) n.flag_col = static_cast<int32_t>(n_flag_columns++);
  // What this node sees, presented in block (acquisition) order.
  std::vector<std::pair<int32_t, std::string>> seen;
  for (const auto& v : upstream.cols) seen.emplace_back(v.second, v.first);
  std::sort(seen.begin(), seen.end());
  for (const auto& [col, name] : seen) {
    n.visible_names.push_back(name);
    n.visible_cols.push_back(col);
  }
  n.visible_flag_cols = upstream.flag_cols;
  Visible down = upstream;
  for (size_t k = 0; k < n.out_names.size(); ++k) {
    down.cols[n.out_names[k]] = n.out_cols[k];
    down.producer[n.out_names[k]] = node;
  }
  if (n.flag_col >= 0) down.flag_cols.push_back(n.flag_col);
  return down;
}

void make_binding(NodeColumns& n, const char* graph_yaml, const char* robot_yaml, const sf_host* host) {
  n.visible_name_ptrs.clear();
  for (const auto& s : n.visible_names) n.visible_name_ptrs.push_back(s.c_str());
  n.binding = sf_binding{static_cast<uint32_t>(n.in_cols.size()),
                         n.in_cols.data(),
                         static_cast<uint32_t>(n.out_cols.size()),
                         n.out_cols.data(),
                         n.flag_col,
                         static_cast<uint32_t>(n.visible_cols.size()),
                         n.visible_name_ptrs.data(),
                         n.visible_cols.data(),
                         static_cast<uint32_t>(n.visible_flag_cols.size()),
                         n.visible_flag_cols.data(),
                         graph_yaml,
                         robot_yaml,
                         host,
                         {}};
}

namespace {

// The pool is allocated whole at start: refuse, before anything runs, a
// graph whose pool the machine (or the graph's max_memory_mb) cannot hold.
void check_memory(const GraphDesc& g, GraphPlan& plan) {
  plan.pool_bytes = BlockArena::bytes(plan.pool_blocks, plan.block_size, plan.column_names.size(), plan.n_flag_columns);
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  const uint64_t machine = pages > 0 && page > 0 ? static_cast<uint64_t>(pages) * static_cast<uint64_t>(page) : 0;
  const uint64_t limit = g.max_memory_bytes ? g.max_memory_bytes : machine;
  if (!limit || plan.pool_bytes <= limit) return;
  auto mib = [](uint64_t b) { return std::to_string((b + 1048575) / 1048576) + " MiB"; };
  const bool own = g.max_memory_bytes != 0;
  const Value& at = own ? g.root["max_memory_mb"] : g.root["block_size"].defined() ? g.root["block_size"] : g.root;
  g.src.fail(at, own ? "max_memory_mb" : "block_size",
             "the block pool needs " + mib(plan.pool_bytes) + " (" + std::to_string(plan.pool_blocks) + " blocks of " +
                 std::to_string(plan.block_size) + " scans x " + std::to_string(plan.column_names.size()) +
                 " channels), more than " + (own ? "max_memory_mb, " : "this machine's memory, ") + mib(limit) +
                 ": lower block_size or the queue depths (queue.depth, edges.*.depth), or use fewer nodes");
}

// A plugin's create() refusal about one parameter key is reported at that
// key's line in the graph (as deep as the key path goes there); any other
// at the node.
[[noreturn]] void fail_create(const Source& src, const Value& node, const std::string& np, const std::string& plugin,
                              const CreateError& e) {
  if (!e.key().empty()) {
    const Value* cur = &node;
    bool found = false;
    for (const auto& part : split_keep_empty(e.key(), '.')) {
      const Value* next = cur->find(part);
      if (!next) break;
      cur = next;
      found = true;
    }
    if (found) src.fail(*cur, np + "." + e.key(), "plugin '" + plugin + "': " + e.reason());
  }
  src.fail(node, np, e.what());
}

void instantiate_node(const GraphDesc& g, GraphPlan& plan, size_t i, std::vector<Visible>& visible) {
  NodePlan& n = plan.nodes[i];
  const Value& body = *g.node(n.name).body;
  const std::string np = "nodes." + n.name;
  try {
    n.inst = n.lib->create(n.params, *plan.robot);
  } catch (const CreateError& e) {
    fail_create(g.src, body, np, n.plugin, e);
  }
  char buf[1024] = "";
  sf_error_sink err{buf, sizeof buf};
  sf_io io{};
  if (n.lib->desc().io(n.inst.get(), &io, &err) != SF_OK)
    g.src.fail(body, np, std::string("plugin '") + n.plugin + "' failed to describe its channels: " + buf);
  if (io.decimation > 1) {
    if (n.kind != SF_KIND_STAGE)
      g.src.fail(body, np, "plugin '" + n.plugin + "' asks to decimate, but only a stage can");
    n.decimation = io.decimation;
  }
  const Visible upstream = n.input >= 0 ? visible[n.input] : Visible{};
  try {
    visible[i] = assign_columns(n, io, upstream, n.kind, n.plugin, n.name, n.input >= 0 ? plan.nodes[n.input].name : "",
                                plan.column_names, plan.n_flag_columns, plan.robot.get());
  } catch (const ChannelError& e) {
    if (e.at_input) g.src.fail(body["input"], np + ".input", e.what());
    g.src.fail(body, np, e.what());
  }
  make_binding(n, plan.resolved_yaml.c_str(), plan.robot_yaml.c_str(), plan.host->host());
  buf[0] = '\0';
  if (n.lib->desc().bind(n.inst.get(), &n.binding, &err) != SF_OK)
    g.src.fail(body, np, std::string("plugin '") + n.plugin + "' refused its channels: " + buf);
}

}  // namespace

void instantiate_graph(const GraphDesc& g, GraphPlan& plan, const LoadOptions& opts) {
  std::vector<Visible> visible(plan.nodes.size());
  for (size_t i = 0; i < plan.nodes.size(); ++i) instantiate_node(g, plan, i, visible);
  for (const auto& n : plan.nodes)
    if (n.kind == SF_KIND_STAGE && n.consumers.empty())
      g.src.fail(
          *g.node(n.name).body, "nodes." + n.name,
          "stage '" + n.name +
              "' has no consumer: its results would be computed and thrown away (add a sink, e.g. plugin: null)");
  // Every queue full while every node holds one block: the driver only waits
  // for the pool when a `block` edge is full, never on a `drop` path.
  // A decimating stage holds a second block (its output) while it fills it.
  plan.pool_blocks = 2;
  for (const auto& n : plan.nodes)
    plan.pool_blocks += 1 + (n.decimation > 1 ? 1 : 0) + (n.input >= 0 ? queue_capacity(n.in_depth) : 0);
  check_memory(g, plan);
  schedule_graph(g, plan, opts);
}

GraphPlan load_graph_text(const RobotSource& robots, const std::string& text, const std::string& name,
                          const std::vector<std::string>& overrides, const LoadOptions& opts) {
  // Which block kernels the plugins will run (strainflow/simd.hpp): a value
  // nobody knows is refused, not taken as the default.
  if (const char* simd = std::getenv("STRAINFLOW_SIMD"); simd && !simd::known_setting(simd))
    throw ConfigError(std::string("STRAINFLOW_SIMD (environment): expected 'baseline', 'avx2' or 'native', found '") +
                      simd + "'");
  const GraphDesc desc = parse_graph(text, name, overrides);
  GraphPlan plan = resolve_graph(robots, desc);
  instantiate_graph(desc, plan, opts);
  return plan;
}

GraphPlan load_graph(const RobotSource& robots, const std::string& path, const std::vector<std::string>& overrides) {
  return load_graph_text(robots, read_config_file(path, "graph file"), path, overrides, {});
}

}  // namespace sf
