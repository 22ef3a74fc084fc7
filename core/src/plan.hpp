// SPDX-License-Identifier: Apache-2.0
// The plan the engine runs: every node's plugin instance, its channels'
// columns in the block and its queue, resolved from a graph before any
// thread starts. Plain data: no YAML here (graph.hpp builds it).
#pragma once

#include <strainflow/abi.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "files.hpp"
#include "host.hpp"
#include "loader.hpp"
#include "robot_source.hpp"

namespace sf {

enum class EdgePolicy { kBlock, kDrop };

// The graph's `threads:`: auto, per-node, or at most `count` workers.
struct Threads {
  enum class Mode { kAuto, kPerNode, kCount };
  Mode mode = Mode::kAuto;
  int count = 0;  // kCount's, in [1, 256]
  bool is(Mode m) const { return mode == m; }
  std::string text() const {
    return mode == Mode::kAuto ? "auto" : mode == Mode::kPerNode ? "per-node" : std::to_string(count);
  }
};

// Where a node's channels live: computed from what is visible upstream and
// what the node's io() lists (graph instantiation and the plugin harness).
struct NodeColumns {
  std::vector<std::string> in_names, out_names;
  std::vector<int32_t> in_cols, out_cols;
  int32_t flag_col = -1;
  std::vector<std::string> visible_names;  // in block (acquisition) order
  std::vector<const char*> visible_name_ptrs;
  std::vector<int32_t> visible_cols, visible_flag_cols;
  sf_binding binding{};  // points into the vectors above: do not copy a bound NodeColumns
};

struct NodePlan : NodeColumns {
  std::string name;
  std::string plugin;
  std::shared_ptr<PluginLibrary> lib;
  Instance inst;
  sf_kind kind = SF_KIND_STAGE;
  int input = -1;              // index into GraphPlan::nodes, -1 for the driver
  std::vector<int> consumers;  // nodes whose input is this one
  EdgePolicy in_policy = EdgePolicy::kBlock;
  size_t in_depth = 8;             // blocks queued on the edge into this node
  std::vector<ParamValue> params;  // in the schema's order: validated, typed, defaults filled
  uint32_t decimation = 1;         // a stage keeping one scan in N (sf_io.decimation)

  // Scheduling (graph_schedule.cpp): which worker thread runs this node and
  // whether it is fused into its producer's (no queue between them).
  bool new_thread = false;  // its input edge says {thread: new}
  std::vector<int> cpus;    // `cpu:` of the node: its worker's affinity ({} for any)
  int fifo_priority = 0;    // `priority: fifo:N` of the node (0: the normal scheduler)
  int worker = -1;
  bool fused = false;

  // Reload (SIGHUP): an instance carried from the run before, already
  // started (its start() is not called again), and one the run leaves
  // running for the next (flushed at the end, but not stopped).
  bool carried_in = false, carry_out = false;

  // A parameter of the plugin's schema, or nullptr.
  const ParamValue* find_param(const std::string& key) const {
    for (const auto& p : params)
      if (p.key == key) return &p;
    return nullptr;
  }
};

// A worker thread: the nodes it runs, the first with an input queue (or the
// driver), the rest fused behind it, in order.
struct WorkerPlan {
  std::vector<int> nodes;
  std::vector<int> cpus;  // affinity ({}: any CPU)
  int fifo_priority = 0;  // SCHED_FIFO priority (0: SCHED_OTHER)
};

struct GraphPlan {
  std::string file;
  std::string robot_file;
  std::shared_ptr<const LoadedRobot> robot;  // what the graph's plugins receive (robot_source.hpp)
  // What every node's binding.host points at: stable while the plan moves,
  // and declared before `nodes` so that it outlives their plugins.
  std::unique_ptr<HostServices> host = std::make_unique<HostServices>();
  std::vector<NodePlan> nodes;  // topological order, the driver first
  std::vector<std::string> column_names;
  size_t n_flag_columns = 0;
  uint32_t block_size = 256;
  int64_t max_latency_ns = 2'000'000;
  size_t pool_blocks = 0;
  uint64_t pool_bytes = 0;         // what the engine allocates for them at start
  std::string resolved_yaml;       // the graph after --set, for provenance
  std::string robot_yaml;          // the robot file's text
  CalibrationInForce calibration;  // the graph's `calibration:` (file "" for none)
  std::vector<std::string> plugin_path;
  Threads threads;                  // the graph's `threads:`
  std::vector<WorkerPlan> workers;  // what it became
  // threads: auto, a linear run behind the driver: its nodes (the driver's
  // consumer first). The engine moves the cut between the driver's worker
  // and the run's by their measured costs; empty for none.
  std::vector<int> balance_run;
  bool lock_memory = false;    // mlockall and a pre-faulted pool at start
  std::vector<FileUse> files;  // every file the graph reads and writes (none clash)

  int index_of(const std::string& node) const;
};

}  // namespace sf
