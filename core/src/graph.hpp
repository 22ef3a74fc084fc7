// YAML graphs: parsed, checked against every plugin's schema and channel
// needs, and resolved into a plan (instances created, columns assigned)
// before any thread starts.
#pragma once

#include <strainflow/abi.h>

#include <map>
#include <string>
#include <vector>

#include "config_error.hpp"
#include "loader.hpp"

namespace sf {

enum class EdgePolicy { kBlock, kDrop };

struct NodePlan {
  std::string name;
  std::string plugin;
  std::shared_ptr<PluginLibrary> lib;
  Instance inst;
  sf_kind kind = SF_KIND_STAGE;
  int input = -1;              // index into GraphPlan::nodes, -1 for the driver
  std::vector<int> consumers;  // nodes whose input is this one
  EdgePolicy in_policy = EdgePolicy::kBlock;
  size_t in_depth = 8;  // blocks queued on the edge into this node
  std::vector<std::pair<std::string, std::string>> params;  // validated, defaults filled

  std::vector<std::string> in_names, out_names;
  std::vector<int32_t> in_cols, out_cols;
  int32_t flag_col = -1;
  uint32_t decimation = 1;  // a stage keeping one scan in N (sf_io.decimation)
  std::vector<std::string> visible_names;
  std::vector<const char*> visible_name_ptrs;
  std::vector<int32_t> visible_cols, visible_flag_cols;
  sf_binding binding{};
};

struct GraphPlan {
  std::string file;
  std::string robot_file;
  sf_robot robot{};
  std::vector<NodePlan> nodes;  // topological order, the driver first
  std::vector<std::string> column_names;
  size_t n_flag_columns = 0;
  uint32_t block_size = 256;
  int64_t max_latency_ns = 2'000'000;
  size_t pool_blocks = 0;
  std::string resolved_yaml;  // the graph after --set, for provenance
  std::string robot_yaml;     // the robot file's text
  std::vector<std::string> plugin_path;

  int index_of(const std::string& node) const;
};

// Parses "a.b.c=value" into the YAML tree; throws ConfigError.
void apply_override(YAML::Node& root, const std::string& assignment, std::set<std::string>& overridden);

// Loads and validates a graph. Every error is a ConfigError or LoadError
// whose message names the file, line, column and key path.
GraphPlan load_graph(const std::string& path, const std::vector<std::string>& overrides);

// Validates one parameter value against its schema entry; returns the
// normalised text. Shared by the graph loader and the tests.
std::string check_param(const YamlSource& src, const YAML::Node& value, const std::string& path,
                        const sf_param_desc& p);

}  // namespace sf
