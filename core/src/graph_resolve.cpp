// SPDX-License-Identifier: Apache-2.0
// Graph step 2, resolve: each node's plugin found and its parameters
// checked against the plugin's schema; the driver, the order, the edges.
// No plugin instance exists yet.
#include <algorithm>
#include <filesystem>

#include "files.hpp"
#include "graph.hpp"
#include "param_check.hpp"

namespace fs = std::filesystem;

namespace sf {
namespace {

// `plugin: null` is the null sink, though YAML reads the word as null.
std::string plugin_name(const Source& src, const Value& pn, const std::string& path) {
  if (pn.is_null() && (pn.text == "null" || pn.text == "Null" || pn.text == "NULL")) return "null";
  return value_string(src, pn, path);
}

}  // namespace

void resolve_params(const Source& src, const Value& body, const std::string& np, const std::string& base, NodePlan& n) {
  const sf_plugin_descriptor& d = n.lib->desc();
  std::vector<std::string> valid{"plugin", "input", "cpu", "priority"};  // the last two: graph_schedule.cpp
  for (uint32_t i = 0; i < d.n_params; ++i) valid.emplace_back(d.params[i].name);
  for (size_t i = 0; i < body.keys.size(); ++i) {
    const std::string& k = body.keys[i];
    if (std::find(valid.begin(), valid.end(), k) == valid.end())
      src.fail(body.key_locs[i], np + "." + k,
               "unknown key '" + k + "' for plugin '" + n.plugin + "'" + did_you_mean(k, valid) +
                   " (strainflow plugins " + n.plugin + " lists them)");
  }
  for (uint32_t i = 0; i < d.n_params; ++i) {
    const sf_param_desc& p = d.params[i];
    const Value& v = body[p.name];
    const std::string kp = np + "." + p.name;
    ParamValue value;
    if (!v.defined() || v.is_null()) {
      if (!p.default_value || (p.flags & SF_PARAM_REQUIRED))
        src.fail(body, np,
                 std::string("missing required parameter '") + p.name + "' (" + param_type_name(p) + ": " +
                     (p.doc ? p.doc : "") + ")");
      value = default_param(p);
    } else {
      value = check_param(src, v, kp, p);
      if ((p.flags & SF_PARAM_INPUT_FILE) && !value.text.empty() && fs::path(value.text).is_relative() &&
          !src.overridden.count(kp))
        value.text = (fs::path(base) / value.text).string();
      // Where a file is read or written, a FIFO, a device or a folder is
      // refused here: opening one would block or fail later, unnamed.
      if ((p.flags & SF_PARAM_INPUT_FILE) && !value.text.empty())
        if (const std::string why = not_a_regular_file(value.text); !why.empty())
          src.fail(v, kp, "'" + value.text + "' " + why);
      if ((p.flags & SF_PARAM_OUTPUT_FILE) && !value.text.empty())
        if (const std::string why = not_writable_as_file(value.text); !why.empty())
          src.fail(v, kp, "'" + value.text + "' " + why);
    }
    value.key = p.name;
    set_typed(value, p);
    n.params.push_back(std::move(value));
  }
}

namespace {

// What record and mcap store in their header's calibration field.
std::string calibration_header(const CalibrationInForce& c) {
  return "file: " + c.file + "\nsha256: " + c.sha256 + "\n---\n" + c.text;
}

// A graph's calibration is the default of every node's `calibration`
// parameter: the file for one that reads it (condition), the file's name,
// hash and text for one that stores notes (record, mcap). A node that names
// a calibration file of its own beside the graph's is refused: two would
// apply one on top of the other.
void apply_graph_calibration(const GraphDesc& g, const NodeDesc& r, const CalibrationInForce& cal, NodePlan& n) {
  if (cal.file.empty()) return;
  const sf_plugin_descriptor& d = n.lib->desc();
  for (uint32_t i = 0; i < d.n_params; ++i) {
    if (std::string(d.params[i].name) != "calibration") continue;
    const Value& own = (*r.body)["calibration"];
    const bool file = (d.params[i].flags & SF_PARAM_INPUT_FILE) != 0;
    if (own.defined() && !own.is_null()) {
      if (file)
        g.src.fail(own, "nodes." + r.name + ".calibration",
                   "the graph's calibration: (" + cal.file + ") applies to this node already; remove one of them");
      return;  // notes of the user's own
    }
    n.params[i].text = file ? cal.file : calibration_header(cal);
  }
}

NodePlan resolve_node(const GraphDesc& g, const NodeDesc& r, PluginRegistry& registry, const CalibrationInForce& cal) {
  const Source& src = g.src;
  NodePlan n;
  n.name = r.name;
  const std::string np = "nodes." + r.name;
  const Value& pn = (*r.body)["plugin"];
  if (!pn.defined()) src.fail(*r.body, np, "missing required key 'plugin'");
  n.plugin = plugin_name(src, pn, np + ".plugin");
  try {
    n.lib = registry.find(n.plugin);
  } catch (const LoadError& e) {
    src.fail(pn, np + ".plugin", e.what());
  }
  const sf_plugin_descriptor& d = n.lib->desc();
  n.kind = d.kind;
  if (d.kind == SF_KIND_DRIVER && r.has_input)
    src.fail((*r.body)["input"], np + ".input", "plugin '" + n.plugin + "' is a driver and takes no input");
  if (d.kind != SF_KIND_DRIVER && !r.has_input)
    src.fail(*r.body, np, "missing required key 'input' (plugin '" + n.plugin + "' is a " + kind_name(d.kind) + ")");
  resolve_params(src, *r.body, np, g.base, n);
  apply_graph_calibration(g, r, cal, n);
  n.in_policy = g.default_policy;
  n.in_depth = g.default_depth;
  return n;
}

// Breadth first from the one driver (it owns the block pool).
void order_nodes(const GraphDesc& g, std::vector<NodePlan>& unordered, GraphPlan& plan) {
  std::vector<std::string> drivers;
  for (const auto& n : unordered)
    if (n.kind == SF_KIND_DRIVER) drivers.push_back(n.name);
  const Value& nodes = g.root["nodes"];
  if (drivers.empty())
    g.src.fail(nodes, "nodes", "no driver node (a node whose plugin is a driver, such as sim or replay)");
  if (drivers.size() > 1)
    g.src.fail(nodes[drivers[1]], "nodes." + drivers[1], "a graph has one driver; '" + drivers[0] + "' is already one");
  std::vector<std::string> order{drivers[0]};
  for (size_t i = 0; i < order.size(); ++i)
    for (const auto& r : g.nodes)
      if (r.input == order[i]) order.push_back(r.name);
  for (const auto& name : order) {
    auto it = std::find_if(unordered.begin(), unordered.end(), [&](const NodePlan& x) { return x.name == name; });
    plan.nodes.push_back(std::move(*it));
  }
  for (size_t i = 0; i < plan.nodes.size(); ++i) {
    const NodeDesc& r = g.node(plan.nodes[i].name);
    if (r.input.empty()) continue;
    plan.nodes[i].input = plan.index_of(r.input);
    plan.nodes[plan.nodes[i].input].consumers.push_back(static_cast<int>(i));
  }
}

// Per-edge policies: edges: {"producer->consumer": {policy, depth}}; and
// recorded data is never dropped: the replay waits instead.
void resolve_edges(const GraphDesc& g, GraphPlan& plan) {
  const Source& src = g.src;
  const Value& edges = g.root["edges"];
  if (edges.defined()) {
    if (!edges.is_map()) src.fail(edges, "edges", "expected a map of 'producer->consumer' edges");
    std::vector<std::string> valid;
    for (const auto& n : plan.nodes)
      if (n.input >= 0) valid.push_back(plan.nodes[n.input].name + "->" + n.name);
    for (size_t i = 0; i < edges.keys.size(); ++i) {
      const std::string& k = edges.keys[i];
      if (std::find(valid.begin(), valid.end(), k) == valid.end())
        src.fail(edges.key_locs[i], "edges." + k, "no such edge '" + k + "'" + did_you_mean(k, valid));
      NodePlan& consumer = plan.nodes[plan.index_of(k.substr(k.find("->") + 2))];
      parse_edge(src, edges.items[i], "edges." + k, consumer.in_policy, consumer.in_depth, &consumer.new_thread);
    }
  }
  if (std::string(plan.nodes[0].lib->desc().role) != "recorded") return;
  for (const auto& n : plan.nodes) {
    if (n.input < 0 || n.in_policy != EdgePolicy::kDrop) continue;
    const std::string edge = plan.nodes[n.input].name + "->" + n.name;
    const bool own = edges[edge].defined();
    src.fail(own ? edges[edge] : g.root["queue"], own ? "edges." + edge : "queue",
             "edge " + edge + " drops, but driver '" + plan.nodes[0].name + "' (plugin " + plan.nodes[0].plugin +
                 ") replays recorded data, which is never dropped: use policy: block");
  }
}

// Every file the graph reads (itself, its robot and calibration, input-file
// parameters) and writes (output-file parameters) into plan.files; an
// output that is an input or another output is refused at its key.
void check_files(const GraphDesc& g, const std::vector<NodePlan>& nodes, GraphPlan& plan) {
  std::vector<const Value*> at;  // where each use is named (nullptr: the graph itself)
  auto use = [&](std::string key, const std::string& path, bool output, const Value* v) {
    if (path.empty()) return;
    plan.files.push_back({std::move(key), path, output});
    at.push_back(v);
  };
  use("the graph file", not_a_regular_file(g.src.file).empty() ? g.src.file : "", false, nullptr);
  use("robot", g.robot_file, false, &g.root["robot"]);
  use("calibration", g.calibration_file, false, &g.root["calibration"]);
  for (const bool output : {false, true})
    for (size_t i = 0; i < nodes.size(); ++i) {
      const sf_plugin_descriptor& d = nodes[i].lib->desc();
      const Value& body = *g.node(nodes[i].name).body;
      for (uint32_t k = 0; k < d.n_params && k < nodes[i].params.size(); ++k) {
        const uint32_t flag = output ? SF_PARAM_OUTPUT_FILE : SF_PARAM_INPUT_FILE;
        if (!(d.params[k].flags & flag)) continue;
        const Value& v = body[d.params[k].name];
        use("nodes." + nodes[i].name + "." + d.params[k].name, nodes[i].params[k].text, output,
            v.defined() ? &v : &body);
      }
    }
  if (const auto c = find_clash(plan.files)) {
    const FileUse& out = plan.files[c->first];
    g.src.fail(at[c->first] ? *at[c->first] : g.root, out.key, clash_message(out, plan.files[c->second]));
  }
}

}  // namespace

int GraphPlan::index_of(const std::string& node) const {
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].name == node) return static_cast<int>(i);
  return -1;
}

GraphPlan resolve_graph(const RobotSource& robots, const GraphDesc& g) {
  GraphPlan plan;
  plan.file = g.src.file;
  plan.robot_file = g.robot_file;
  RobotInForce r = robots.load(g.robot_file, g.calibration_file);
  plan.robot = std::move(r.robot);
  plan.robot_yaml = std::move(r.text);
  plan.calibration = std::move(r.calibration);
  plan.plugin_path = g.plugin_path;
  plan.block_size = g.block_size;
  plan.max_latency_ns = g.max_latency_ns;
  plan.resolved_yaml = g.resolved_yaml;
  PluginRegistry registry(plan.plugin_path);
  std::vector<NodePlan> unordered;
  for (const auto& r : g.nodes) unordered.push_back(resolve_node(g, r, registry, plan.calibration));
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const NodeDesc& r = g.nodes[i];
    if (r.input.empty()) continue;
    const auto& in =
        *std::find_if(unordered.begin(), unordered.end(), [&](const NodePlan& x) { return x.name == r.input; });
    if (in.kind == SF_KIND_SINK)
      g.src.fail((*r.body)["input"], "nodes." + r.name + ".input",
                 "'" + r.input + "' is a sink (plugin '" + in.plugin + "') and produces nothing to consume");
  }
  check_files(g, unordered, plan);
  order_nodes(g, unordered, plan);
  resolve_edges(g, plan);
  return plan;
}

}  // namespace sf
