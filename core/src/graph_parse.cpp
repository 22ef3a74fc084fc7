// SPDX-License-Identifier: Apache-2.0
// Graph step 1, parse: the text and --set into a GraphDesc. Checks what
// needs no plugin: the top-level keys and settings, node names, inputs
// that name a node, cycles.
#include <algorithm>
#include <cctype>
#include <filesystem>

#include "files.hpp"
#include "graph.hpp"
#include "yaml_value.hpp"

namespace fs = std::filesystem;

namespace sf {
namespace {

const std::vector<std::string> kTopKeys = {"robot",      "nodes",          "description",   "plugin_path",
                                           "block_size", "max_latency_us", "max_memory_mb", "queue",
                                           "edges",      "threads",        "lock_memory",   "calibration"};

// A thread each: far more than any rig needs, few enough for a small machine.
constexpr size_t kMaxNodes = 256;
constexpr size_t kMaxNameLength = 64;

// A node's name becomes part of key paths (nodes.NAME.key) and edge names
// (a->b): letters, digits, '_' and '-' only.
bool valid_node_name(const std::string& n) {
  if (n.empty() || n.size() > kMaxNameLength) return false;
  for (const char c : n)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') return false;
  return true;
}

void parse_settings(GraphDesc& g) {
  const Source& src = g.src;
  const Value& root = g.root;
  const Value& robot = root["robot"];
  if (!robot.defined()) src.fail(root, "", "missing required key 'robot' (the robot file, docs/robots.md)");
  const std::string rf = value_string(src, robot, "robot");
  g.robot_file = fs::path(rf).is_absolute() ? rf : (fs::path(g.base) / rf).string();
  if (const std::string why = not_a_regular_file(g.robot_file); !why.empty())
    src.fail(robot, "robot", "robot file '" + g.robot_file + "' " + why);

  if (const Value& cal = root["calibration"]; cal.defined()) {
    const std::string cf = value_string(src, cal, "calibration");
    g.calibration_file = fs::path(cf).is_absolute() ? cf : (fs::path(g.base) / cf).string();
    if (const std::string why = not_a_regular_file(g.calibration_file); !why.empty())
      src.fail(cal, "calibration", "calibration file '" + g.calibration_file + "' " + why);
  }

  if (const Value& pp = root["plugin_path"]; pp.defined()) {
    if (pp.is_scalar()) {
      g.plugin_path.push_back(pp.text);
    } else if (pp.is_list()) {
      for (size_t i = 0; i < pp.size(); ++i)
        g.plugin_path.push_back(value_string(src, pp[i], "plugin_path[" + std::to_string(i) + "]"));
    } else {
      src.fail(pp, "plugin_path", "expected a folder or a list of folders");
    }
    for (auto& p : g.plugin_path)
      if (fs::path(p).is_relative()) p = (fs::path(g.base) / p).string();
  }
  if (const Value& b = root["block_size"]; b.defined()) {
    const long long v = value_integer(src, b, "block_size");
    if (v < 1 || v > 65536) src.fail(b, "block_size", "expected scans per block in [1, 65536], found " + b.text);
    g.block_size = static_cast<uint32_t>(v);
  }
  if (const Value& l = root["max_latency_us"]; l.defined()) {
    const double v = value_number(src, l, "max_latency_us");
    if (!(v >= 1 && v <= 10e6)) src.fail(l, "max_latency_us", "expected microseconds in [1, 1e7], found " + l.text);
    g.max_latency_ns = static_cast<int64_t>(v * 1000);
  }
  if (const Value& m = root["max_memory_mb"]; m.defined()) {
    const double v = value_number(src, m, "max_memory_mb");
    if (!(v >= 1 && v <= 1e7)) src.fail(m, "max_memory_mb", "expected MiB in [1, 1e7], found " + m.text);
    g.max_memory_bytes = static_cast<uint64_t>(v * 1048576.0);
  }
  if (const Value& q = root["queue"]; q.defined()) parse_edge(src, q, "queue", g.default_policy, g.default_depth);
  if (const Value& t = root["threads"]; t.defined()) {
    const std::string v = value_string(src, t, "threads");
    const bool count = !v.empty() && v.size() <= 3 && v.find_first_not_of("0123456789") == std::string::npos;
    if (!(v == "auto" || v == "per-node" || (count && std::stoi(v) >= 1 && std::stoi(v) <= 256)))
      src.fail(t, "threads", "expected auto, per-node or a number of worker threads in [1, 256], found '" + v + "'");
    if (v == "per-node")
      g.threads.mode = Threads::Mode::kPerNode;
    else if (count)
      g.threads = Threads{Threads::Mode::kCount, std::stoi(v)};
  }
  if (const Value& l = root["lock_memory"]; l.defined()) {
    const std::string v = value_string(src, l, "lock_memory");
    if (v != "true" && v != "false") src.fail(l, "lock_memory", "expected true or false, found '" + v + "'");
    g.lock_memory = v == "true";
  }
}

void parse_nodes(GraphDesc& g) {
  const Source& src = g.src;
  const Value& nodes = g.root["nodes"];
  if (!nodes.defined()) src.fail(g.root, "", "missing required key 'nodes'");
  if (!nodes.is_map() || nodes.size() == 0)
    src.fail(nodes, "nodes", "expected a map of named nodes, found " + describe(nodes));
  const std::vector<std::string>& names = nodes.keys;
  if (nodes.size() > kMaxNodes)
    src.fail(nodes, "nodes",
             std::to_string(nodes.size()) + " nodes, more than the " + std::to_string(kMaxNodes) +
                 " a graph may have (each runs a thread of its own)");
  for (size_t i = 0; i < nodes.size(); ++i) {
    NodeDesc r;
    r.name = names[i];
    r.name_loc = nodes.key_locs[i];
    r.body = &nodes.items[i];
    const std::string np = "nodes." + r.name;
    if (!valid_node_name(r.name))
      src.fail(r.name_loc, np,
               "a node's name is 1 to " + std::to_string(kMaxNameLength) +
                   " letters, digits, '_' or '-' (it becomes part of key paths and edge names)");
    if (!r.body->is_map())
      src.fail(*r.body, np, "expected a map with 'plugin' and parameters, found " + describe(*r.body));
    if (const Value& in = (*r.body)["input"]; in.defined()) {
      r.has_input = true;
      r.input = value_string(src, in, np + ".input");
      if (std::find(names.begin(), names.end(), r.input) == names.end())
        src.fail(in, np + ".input", "no node named '" + r.input + "'" + did_you_mean(r.input, names));
      if (r.input == r.name) src.fail(in, np + ".input", "a node cannot be its own input");
    }
    g.nodes.push_back(r);
  }
}

// Follows inputs from each node; a chain that revisits a node loops.
void check_cycles(const GraphDesc& g) {
  for (const auto& r : g.nodes) {
    std::vector<std::string> chain{r.name};
    std::string cur = r.input;
    while (!cur.empty()) {
      if (std::find(chain.begin(), chain.end(), cur) != chain.end()) {
        std::string loop;
        for (const auto& c : chain) loop += c + " <- ";
        g.src.fail((*r.body)["input"], "nodes." + r.name + ".input", "inputs form a cycle: " + loop + cur);
      }
      chain.push_back(cur);
      cur = g.node(cur).input;
    }
  }
}

}  // namespace

void parse_edge(const Source& src, const Value& n, const std::string& path, EdgePolicy& policy, size_t& depth,
                bool* new_thread) {
  if (new_thread)
    check_keys(src, n, path, {"policy", "depth", "thread"});
  else
    check_keys(src, n, path, {"policy", "depth"});
  if (const Value& t = n["thread"]; new_thread && t.defined()) {
    const std::string s = value_string(src, t, path + ".thread");
    if (s != "new")
      src.fail(t, path + ".thread", "expected 'new' (a queue and a thread of its own), found '" + s + "'");
    *new_thread = true;
  }
  if (const Value& p = n["policy"]; p.defined()) {
    const std::string s = value_string(src, p, path + ".policy");
    if (s == "block")
      policy = EdgePolicy::kBlock;
    else if (s == "drop")
      policy = EdgePolicy::kDrop;
    else
      src.fail(p, path + ".policy", "expected 'block' (lossless) or 'drop' (oldest block goes), found '" + s + "'");
  }
  if (const Value& d = n["depth"]; d.defined()) {
    const long long v = value_integer(src, d, path + ".depth");
    if (v < 2 || v > 4096) src.fail(d, path + ".depth", "expected an integer in [2, 4096] blocks, found " + d.text);
    depth = static_cast<size_t>(v);
  }
}

const NodeDesc& GraphDesc::node(const std::string& name) const {
  for (const auto& n : nodes)
    if (n.name == name) return n;
  throw std::logic_error("graph has no node '" + name + "'");
}

GraphDesc parse_graph(const std::string& text, const std::string& name, const std::vector<std::string>& overrides) {
  YamlDocument doc = parse_yaml(text, name, overrides);
  GraphDesc g;
  g.src = std::move(doc.src);
  g.root = std::move(doc.root);
  g.resolved_yaml = std::move(doc.resolved_yaml);
  g.base = fs::path(name).parent_path().string();
  check_document(g.src, g.root, "graph", kTopKeys);
  parse_settings(g);
  parse_nodes(g);
  check_cycles(g);
  return g;
}

}  // namespace sf
