// SPDX-License-Identifier: Apache-2.0
// YAML graphs into the plan the engine runs, in three steps:
//   parse        the text and --set into a GraphDesc: plain data in which
//                every node and key keeps its file, line and column
//   resolve      plugins, schemas, parameter checks, inputs, channels'
//                producers, edge policies: a GraphPlan without instances
//   instantiate  create, io, bind, columns and the block pool
// Every error is a ConfigError (or LoadError) whose message names the
// file, line, column and key path.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "plan.hpp"
#include "value.hpp"

namespace sf {

struct NodeDesc {
  std::string name;
  Loc name_loc;
  const Value* body = nullptr;  // into GraphDesc::root
  std::string input;            // "" for none
  bool has_input = false;       // (`input:` present, even if empty)
};

struct GraphDesc {
  Source src;
  Value root;                    // the document after --set
  std::string resolved_yaml;     // the same, as YAML text (provenance)
  std::string base;              // folder that relative paths are resolved against
  std::string robot_file;        // resolved against `base`
  std::string calibration_file;  // the graph's `calibration:`, resolved ("" for none)
  std::vector<std::string> plugin_path;
  uint32_t block_size = 256;
  int64_t max_latency_ns = 2'000'000;
  uint64_t max_memory_bytes = 0;  // 0: what the machine has
  EdgePolicy default_policy = EdgePolicy::kBlock;
  size_t default_depth = 8;
  Threads threads;
  bool lock_memory = false;
  std::vector<NodeDesc> nodes;  // in the document's order

  GraphDesc() = default;
  GraphDesc(const GraphDesc&) = delete;  // nodes point into root
  GraphDesc& operator=(const GraphDesc&) = delete;
  GraphDesc(GraphDesc&&) = default;  // (a moved vector keeps its elements where they are)
  const NodeDesc& node(const std::string& name) const;
};

// An edge's {policy, depth, thread}, into `policy`, `depth` and (where
// given) `new_thread`.
void parse_edge(const Source& src, const Value& n, const std::string& path, EdgePolicy& policy, size_t& depth,
                bool* new_thread = nullptr);

// How a graph is loaded.
struct LoadOptions {
  // Whether scheduling refuses what this machine does not allow
  // (priority:, lock_memory:); `strainflow doctor` turns it off to report
  // those itself, with the fix.
  bool machine_checks = true;
};

// Graph step 3's scheduling: nodes onto worker threads (graph_schedule.cpp),
// and the real-time settings checked against what this machine allows.
void schedule_graph(const GraphDesc& desc, GraphPlan& plan, const LoadOptions& opts);

GraphDesc parse_graph(const std::string& text, const std::string& name, const std::vector<std::string>& overrides);
// `robots` reads the graph's robot and calibration files (robot_source.hpp):
// strainflow's own is the domain floor's (model/src/robot_files.hpp, which also
// has these functions without it).
GraphPlan resolve_graph(const RobotSource& robots, const GraphDesc& desc);
void instantiate_graph(const GraphDesc& desc, GraphPlan& plan, const LoadOptions& opts = {});

// All three. `name` is what messages call the text; relative paths in it
// are resolved against name's folder.
GraphPlan load_graph_text(const RobotSource& robots, const std::string& text, const std::string& name,
                          const std::vector<std::string>& overrides, const LoadOptions& opts);
GraphPlan load_graph(const RobotSource& robots, const std::string& path, const std::vector<std::string>& overrides);

// A node's parameters (`body`, at key path `np`) checked against its
// plugin's schema into n.params and n.values, defaults filled; a relative
// input file is resolved against `base`. Shared with the plugin harness.
void resolve_params(const Source& src, const Value& body, const std::string& np, const std::string& base, NodePlan& n);

// The channels visible at a node: each name's column and producer, and the
// flag columns on the path.
struct Visible {
  std::map<std::string, int32_t> cols;
  std::map<std::string, std::string> producer;
  std::vector<int32_t> flag_cols;
};

// A node's channels refused; at_input: the fault is in what its input
// carries (reported at `input:`), else in what it produces (at the node).
class ChannelError : public std::runtime_error {
 public:
  ChannelError(const std::string& what, bool at_input) : std::runtime_error(what), at_input(at_input) {}
  bool at_input;
};

// Assigns columns to the channels io() lists (new columns appended to
// `column_names`, a flag column from `n_flag_columns` unless a sink),
// fills `cols`, and returns what is visible downstream of `node`.
// Throws ChannelError; for a channel no node upstream makes, `robot` (if
// given) names the kind of node that would. Shared by graph instantiation
// and the plugin harness.
Visible assign_columns(NodeColumns& cols, const sf_io& io, const Visible& upstream, sf_kind kind,
                       const std::string& plugin, const std::string& node, const std::string& input_name,
                       std::vector<std::string>& column_names, size_t& n_flag_columns,
                       const LoadedRobot* robot = nullptr);
// Points cols.binding at its vectors (after they stop moving).
void make_binding(NodeColumns& cols, const char* graph_yaml, const char* robot_yaml, const sf_host* host);

}  // namespace sf
