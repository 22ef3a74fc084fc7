#include "graph.hpp"

#include <strainflow/spsc_queue.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "robot.hpp"

namespace fs = std::filesystem;

namespace sf {

int GraphPlan::index_of(const std::string& node) const {
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].name == node) return static_cast<int>(i);
  return -1;
}

// The pieces of s between separators, empty ones kept (a key path's
// components, for --set and for locating a plugin's error).
static std::vector<std::string> split_list(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string p; std::getline(ss, p, sep);) out.push_back(p);
  return out;
}

void apply_override(YAML::Node& root, const std::string& assignment, std::set<std::string>& overridden) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set " + assignment + ": expected KEY=VALUE with KEY a dotted path such as nodes.acquire.rate_hz");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  const std::vector<std::string> parts = split_list(key, '.');
  for (const auto& p : parts)
    if (p.empty()) throw ConfigError("--set " + assignment + ": empty component in key path '" + key + "'");
  YAML::Node cur;
  cur.reset(root);
  std::string sofar;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    sofar += (sofar.empty() ? "" : ".") + parts[i];
    if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap())
      throw ConfigError("--set " + assignment + ": '" + sofar + "' is not a map");
    YAML::Node next = cur[parts[i]];
    cur.reset(next);
  }
  YAML::Node v;
  try {
    v = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ConfigError("--set " + assignment + ": value is not valid YAML: " + e.msg);
  }
  if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap())
    throw ConfigError("--set " + assignment + ": '" + sofar + "' is not a map");
  cur[parts.back()] = v;
  overridden.insert(key);
}

static const std::vector<std::string> kBoolTrue = {"true", "yes", "on", "1"};
static const std::vector<std::string> kBoolFalse = {"false", "no", "off", "0"};

static std::string fmt_num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string check_param(const YamlSource& src, const YAML::Node& value, const std::string& path,
                        const sf_param_desc& p) {
  const std::string type = param_type_name(p);
  std::string text;
  if (p.flags & SF_PARAM_MAP) {
    // name: scalar | {key: scalar, ...}, one line each (abi.h).
    if (!value.IsMap()) src.fail(value, path, "expected a map of named entries, found " + describe(value));
    auto clean = [&](const YAML::Node& n, const std::string& where) {
      if (!n.IsScalar()) src.fail(n, where, "expected a single value, found " + describe(n));
      const std::string v = n.Scalar();
      if (v.find_first_of("\t\n") != std::string::npos) src.fail(n, where, "tabs and line breaks are not allowed here");
      return v;
    };
    for (const auto& kv : value) {
      const std::string name = kv.first.Scalar();
      const std::string ep = path + "." + name;
      if (name.empty() || name.find_first_of("\t\n") != std::string::npos)
        src.fail(kv.first, ep, "an entry needs a plain name");
      text += name;
      if (kv.second.IsMap()) {
        for (const auto& f : kv.second) {
          const std::string key = f.first.Scalar();
          if (key.empty() || key.find_first_of("\t\n=") != std::string::npos)
            src.fail(f.first, ep + "." + key, "a field needs a plain name");
          text += "\t" + key + "=" + clean(f.second, ep + "." + key);
        }
      } else {
        text += "\t=" + clean(kv.second, ep);
      }
      text += "\n";
    }
    return text;
  }
  if (value.IsSequence() && p.type == SF_PARAM_STRING) {
    // A list of names is handed over comma-separated.
    for (const auto& e : value) {
      if (!e.IsScalar()) src.fail(e, path, "expected a list of names, found " + describe(e));
      text += (text.empty() ? "" : ",") + e.Scalar();
    }
    return text;
  }
  if (!value.IsScalar()) src.fail(value, path, "expected " + type + ", found " + describe(value));
  text = value.Scalar();
  const std::string range = (p.flags & SF_PARAM_HAS_RANGE)
                                ? " in [" + fmt_num(p.min) + ", " + fmt_num(p.max) + "]" +
                                      (p.unit && *p.unit ? std::string(" ") + p.unit : "")
                                : "";
  switch (p.type) {
    case SF_PARAM_BOOL: {
      std::string l = text;
      std::transform(l.begin(), l.end(), l.begin(), ::tolower);
      if (std::find(kBoolTrue.begin(), kBoolTrue.end(), l) != kBoolTrue.end()) return "true";
      if (std::find(kBoolFalse.begin(), kBoolFalse.end(), l) != kBoolFalse.end()) return "false";
      src.fail(value, path, "expected true or false, found '" + text + "'");
    }
    case SF_PARAM_INT: {
      if ((p.flags & SF_PARAM_ALLOW_MAX) && text == "max") return text;
      long long v = 0;
      if (!parse_integer(text, v))
        src.fail(value, path, "expected an integer" + range + ", found '" + text + "'");
      if ((p.flags & SF_PARAM_HAS_RANGE) && (v < p.min || v > p.max))
        src.fail(value, path, "expected an integer" + range + ", found " + text);
      return std::to_string(v);
    }
    case SF_PARAM_DOUBLE: {
      if ((p.flags & SF_PARAM_ALLOW_MAX) && text == "max") return text;
      double v = 0;
      if (!parse_number(text, v))
        src.fail(value, path,
                 "expected a number" + range + ((p.flags & SF_PARAM_ALLOW_MAX) ? " or 'max'" : "") + ", found '" +
                     text + "'");
      if ((p.flags & SF_PARAM_HAS_RANGE) && (v < p.min || v > p.max))
        src.fail(value, path, "expected a number" + range + ", found " + text);
      return fmt_num(v);
    }
    case SF_PARAM_STRING: return text;
    case SF_PARAM_ENUM: {
      std::vector<std::string> choices;
      std::stringstream ss(p.choices ? p.choices : "");
      for (std::string c; std::getline(ss, c, '|');) choices.push_back(c);
      if (std::find(choices.begin(), choices.end(), text) == choices.end())
        src.fail(value, path, "expected one of " + std::string(p.choices ? p.choices : "") + ", found '" + text +
                                  "'" + (nearest(text, choices).empty() ? "" : " (did you mean '" + nearest(text, choices) + "'?)"));
      return text;
    }
  }
  src.fail(value, path, "parameter has an unknown type in the plugin's schema");
}

namespace {

const std::vector<std::string> kTopKeys = {"description", "robot", "plugin_path", "block_size",
                                           "max_latency_us", "queue", "nodes", "edges"};

void check_map_keys(const YamlSource& src, const YAML::Node& map, const std::string& path,
                    const std::vector<std::string>& valid) {
  if (!map.IsMap()) src.fail(map, path, "expected a map, found " + describe(map));
  for (const auto& kv : map) {
    const std::string k = kv.first.Scalar();
    if (std::find(valid.begin(), valid.end(), k) == valid.end())
      src.fail(kv.first, path.empty() ? k : path + "." + k, "unknown key '" + k + "'" + did_you_mean(k, valid));
  }
}

void parse_edge(const YamlSource& src, const YAML::Node& n, const std::string& path, EdgePolicy& policy,
                size_t& depth) {
  check_map_keys(src, n, path, {"policy", "depth"});
  if (YAML::Node p = n["policy"]) {
    const std::string s = yaml_string(src, p, path + ".policy");
    if (s == "block")
      policy = EdgePolicy::kBlock;
    else if (s == "drop")
      policy = EdgePolicy::kDrop;
    else
      src.fail(p, path + ".policy", "expected 'block' (lossless) or 'drop' (oldest block goes), found '" + s + "'");
  }
  if (YAML::Node d = n["depth"]) {
    const long long v = yaml_integer(src, d, path + ".depth");
    if (v < 2 || v > 4096) src.fail(d, path + ".depth", "expected an integer in [2, 4096] blocks, found " + d.Scalar());
    depth = static_cast<size_t>(v);
  }
}

// A plugin's create() message that starts with a parameter's key path
// ("calibration: ...", "channel_map.AI0.unit: ...") is reported at that key's
// line in the graph; any other at the node.
[[noreturn]] void fail_at_param(const YamlSource& src, const YAML::Node& node, const std::string& np,
                                const std::string& plugin, const std::string& what) {
  const std::string tag = "failed to create: ";
  const size_t at = what.find(tag);
  if (at != std::string::npos) {
    const std::string msg = what.substr(at + tag.size());
    const size_t colon = msg.find(": ");
    const std::string key = colon == std::string::npos ? "" : msg.substr(0, colon);
    if (!key.empty() && key.find_first_of(" '\"") == std::string::npos) {
      std::vector<std::string> parts = split_list(key, '.');
      YAML::Node cur;
      cur.reset(node);
      std::string found;
      for (const auto& part : parts) {
        if (!cur.IsMap() || !cur[part]) break;
        YAML::Node next = cur[part];
        cur.reset(next);
        found += (found.empty() ? "" : ".") + part;
      }
      if (!found.empty())
        src.fail(cur, np + "." + key, "plugin '" + plugin + "': " + msg.substr(colon + 2));
    }
  }
  src.fail(node, np, what);
}

}  // namespace

GraphPlan load_graph(const std::string& path, const std::vector<std::string>& overrides) {
  GraphPlan plan;
  plan.file = path;
  YamlSource src{path, {}};
  YAML::Node root;
  try {
    std::ifstream in(path);
    if (!in) throw ConfigError(path + ": cannot open graph file");
    std::stringstream ss;
    ss << in.rdbuf();
    src.text = ss.str();
    root = YAML::Load(src.text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) + ": " +
                      e.msg);
  }
  if (!root.IsMap()) throw ConfigError(path + ": expected a map with 'robot' and 'nodes', found " + describe(root));
  for (const auto& o : overrides) apply_override(root, o, src.overridden);
  {
    YAML::Emitter e;
    e << root;
    plan.resolved_yaml = e.c_str();
  }
  check_map_keys(src, root, "", kTopKeys);
  const fs::path base = fs::path(path).parent_path();

  // Robot geometry, relative to the graph's folder.
  YAML::Node robot = root["robot"];
  if (!robot) src.fail(root, "", "missing required key 'robot' (a robot geometry file, e.g. robots/unlv_three_link.yaml)");
  std::string rf = yaml_string(src, robot, "robot");
  plan.robot_file = fs::path(rf).is_absolute() ? rf : (base / rf).string();
  if (!fs::exists(plan.robot_file)) src.fail(robot, "robot", "robot file '" + plan.robot_file + "' does not exist");
  plan.robot = load_robot(plan.robot_file, &plan.robot_yaml);

  if (YAML::Node pp = root["plugin_path"]) {
    if (pp.IsScalar()) {
      plan.plugin_path.push_back(pp.Scalar());
    } else if (pp.IsSequence()) {
      for (size_t i = 0; i < pp.size(); ++i)
        plan.plugin_path.push_back(yaml_string(src, pp[i], "plugin_path[" + std::to_string(i) + "]"));
    } else {
      src.fail(pp, "plugin_path", "expected a folder or a list of folders");
    }
    for (auto& p : plan.plugin_path)
      if (fs::path(p).is_relative()) p = (base / p).string();
  }
  if (YAML::Node b = root["block_size"]) {
    const long long v = yaml_integer(src, b, "block_size");
    if (v < 1 || v > 65536) src.fail(b, "block_size", "expected scans per block in [1, 65536], found " + b.Scalar());
    plan.block_size = static_cast<uint32_t>(v);
  }
  if (YAML::Node l = root["max_latency_us"]) {
    const double v = yaml_number(src, l, "max_latency_us");
    if (!(v >= 1 && v <= 10e6)) src.fail(l, "max_latency_us", "expected microseconds in [1, 1e7], found " + l.Scalar());
    plan.max_latency_ns = static_cast<int64_t>(v * 1000);
  }
  EdgePolicy default_policy = EdgePolicy::kBlock;
  size_t default_depth = 8;
  if (YAML::Node q = root["queue"]) parse_edge(src, q, "queue", default_policy, default_depth);

  PluginRegistry registry(plan.plugin_path);

  YAML::Node nodes = root["nodes"];
  if (!nodes) src.fail(root, "", "missing required key 'nodes'");
  if (!nodes.IsMap() || nodes.size() == 0) src.fail(nodes, "nodes", "expected a map of named nodes, found " + describe(nodes));

  struct Raw {
    std::string name;
    YAML::Node node, input_node;
    bool has_input = false;  // (a default YAML::Node is a defined null)
    std::string input;
  };
  std::vector<Raw> raws;
  std::vector<std::string> names;
  for (const auto& kv : nodes) names.push_back(kv.first.Scalar());
  for (const auto& kv : nodes) {
    Raw r;
    r.name = kv.first.Scalar();
    r.node = kv.second;
    const std::string np = "nodes." + r.name;
    if (!r.node.IsMap()) src.fail(r.node, np, "expected a map with 'plugin' and parameters, found " + describe(r.node));
    if (std::count(names.begin(), names.end(), r.name) > 1) src.fail(kv.first, np, "node defined twice");
    if (YAML::Node in = r.node["input"]) {
      r.input_node = in;
      r.has_input = true;
      r.input = yaml_string(src, in, np + ".input");
      if (std::find(names.begin(), names.end(), r.input) == names.end())
        src.fail(in, np + ".input", "no node named '" + r.input + "'" + did_you_mean(r.input, names));
      if (r.input == r.name) src.fail(in, np + ".input", "a node cannot be its own input");
    }
    raws.push_back(r);
  }

  // Cycles: follow inputs from each node; a chain that revisits a node loops.
  for (const auto& r : raws) {
    std::vector<std::string> chain{r.name};
    std::string cur = r.input;
    while (!cur.empty()) {
      if (std::find(chain.begin(), chain.end(), cur) != chain.end()) {
        std::string loop;
        for (const auto& c : chain) loop += c + " <- ";
        src.fail(r.input_node, "nodes." + r.name + ".input", "inputs form a cycle: " + loop + cur);
      }
      chain.push_back(cur);
      const auto it = std::find_if(raws.begin(), raws.end(), [&](const Raw& x) { return x.name == cur; });
      cur = it->input;
    }
  }

  // Plugins, kinds and parameters.
  std::vector<NodePlan> unordered;
  for (const auto& r : raws) {
    NodePlan n;
    n.name = r.name;
    const std::string np = "nodes." + r.name;
    YAML::Node pn = r.node["plugin"];
    if (!pn) src.fail(r.node, np, "missing required key 'plugin'");
    // `plugin: null` is the null sink, though YAML reads the word as null.
    const std::string raw = pn.IsNull() ? src.raw(pn) : "";
    n.plugin = (raw == "null" || raw == "Null" || raw == "NULL") ? "null" : yaml_string(src, pn, np + ".plugin");
    try {
      n.lib = registry.find(n.plugin);
    } catch (const LoadError& e) {
      src.fail(pn, np + ".plugin", e.what());
    }
    const sf_plugin_descriptor& d = n.lib->desc();
    n.kind = d.kind;
    if (d.kind == SF_KIND_DRIVER && r.has_input)
      src.fail(r.input_node, np + ".input", "plugin '" + n.plugin + "' is a driver and takes no input");
    if (d.kind != SF_KIND_DRIVER && !r.has_input)
      src.fail(r.node, np, "missing required key 'input' (plugin '" + n.plugin + "' is a " + kind_name(d.kind) + ")");
    std::vector<std::string> valid{"plugin", "input"};
    for (uint32_t i = 0; i < d.n_params; ++i) valid.emplace_back(d.params[i].name);
    for (const auto& kv : r.node) {
      const std::string k = kv.first.Scalar();
      if (std::find(valid.begin(), valid.end(), k) == valid.end())
        src.fail(kv.first, np + "." + k,
                 "unknown key '" + k + "' for plugin '" + n.plugin + "'" + did_you_mean(k, valid) +
                     " (strainflow plugins " + n.plugin + " lists them)");
    }
    for (uint32_t i = 0; i < d.n_params; ++i) {
      const sf_param_desc& p = d.params[i];
      YAML::Node v = r.node[p.name];
      const std::string kp = np + "." + p.name;
      if (!v || v.IsNull()) {
        if (!p.default_value || (p.flags & SF_PARAM_REQUIRED))
          src.fail(r.node, np, std::string("missing required parameter '") + p.name + "' (" + param_type_name(p) +
                                   ": " + (p.doc ? p.doc : "") + ")");
        n.params.emplace_back(p.name, p.default_value);
      } else {
        std::string value = check_param(src, v, kp, p);
        if ((p.flags & SF_PARAM_INPUT_FILE) && !value.empty() && fs::path(value).is_relative() &&
            !src.overridden.count(kp))
          value = (base / value).string();
        n.params.emplace_back(p.name, value);
      }
    }
    n.in_policy = default_policy;
    n.in_depth = default_depth;
    unordered.push_back(std::move(n));
  }
  for (size_t i = 0; i < raws.size(); ++i)
    if (!raws[i].input.empty()) {
      const auto& in = *std::find_if(unordered.begin(), unordered.end(), [&](const NodePlan& x) { return x.name == raws[i].input; });
      if (in.kind == SF_KIND_SINK)
        src.fail(raws[i].input_node, "nodes." + raws[i].name + ".input",
                 "'" + raws[i].input + "' is a sink (plugin '" + in.plugin + "') and produces nothing to consume");
    }

  // Exactly one driver: it owns the block pool.
  std::vector<std::string> drivers;
  for (const auto& n : unordered)
    if (n.kind == SF_KIND_DRIVER) drivers.push_back(n.name);
  if (drivers.empty()) src.fail(nodes, "nodes", "no driver node (a node whose plugin is a driver, such as sim or replay)");
  if (drivers.size() > 1)
    src.fail(nodes["" + drivers[1]], "nodes." + drivers[1], "a graph has one driver; '" + drivers[0] + "' is already one");

  // Topological order, breadth first from the driver.
  std::vector<std::string> order{drivers[0]};
  for (size_t i = 0; i < order.size(); ++i)
    for (const auto& r : raws)
      if (r.input == order[i]) order.push_back(r.name);
  for (const auto& name : order) {
    auto it = std::find_if(unordered.begin(), unordered.end(), [&](const NodePlan& x) { return x.name == name; });
    plan.nodes.push_back(std::move(*it));
  }
  for (size_t i = 0; i < plan.nodes.size(); ++i) {
    const auto& r = *std::find_if(raws.begin(), raws.end(), [&](const Raw& x) { return x.name == plan.nodes[i].name; });
    if (!r.input.empty()) {
      plan.nodes[i].input = plan.index_of(r.input);
      plan.nodes[plan.nodes[i].input].consumers.push_back(static_cast<int>(i));
    }
  }

  // Per-edge policies: edges: {"producer->consumer": {policy, depth}}.
  if (YAML::Node edges = root["edges"]) {
    if (!edges.IsMap()) src.fail(edges, "edges", "expected a map of 'producer->consumer' edges");
    std::vector<std::string> valid;
    for (const auto& n : plan.nodes)
      if (n.input >= 0) valid.push_back(plan.nodes[n.input].name + "->" + n.name);
    for (const auto& kv : edges) {
      const std::string k = kv.first.Scalar();
      const auto it = std::find(valid.begin(), valid.end(), k);
      if (it == valid.end()) src.fail(kv.first, "edges." + k, "no such edge '" + k + "'" + did_you_mean(k, valid));
      const size_t arrow = k.find("->");
      NodePlan& consumer = plan.nodes[plan.index_of(k.substr(arrow + 2))];
      parse_edge(src, kv.second, "edges." + k, consumer.in_policy, consumer.in_depth);
    }
  }

  // Recorded data is never dropped: the replay waits instead.
  if (std::string(plan.nodes[0].lib->desc().role) == "recorded")
    for (const auto& n : plan.nodes)
      if (n.input >= 0 && n.in_policy == EdgePolicy::kDrop) {
        const std::string edge = plan.nodes[n.input].name + "->" + n.name;
        const YAML::Node where = root["edges"] && root["edges"][edge] ? root["edges"][edge] : root["queue"];
        src.fail(where, root["edges"] && root["edges"][edge] ? "edges." + edge : "queue",
                 "edge " + edge + " drops, but driver '" + plan.nodes[0].name + "' (plugin " + plan.nodes[0].plugin +
                     ") replays recorded data, which is never dropped: use policy: block");
      }

  // Instances, and channels along each path.
  std::vector<std::map<std::string, int32_t>> visible(plan.nodes.size());
  std::vector<std::map<std::string, std::string>> producer_of(plan.nodes.size());
  std::vector<std::vector<int32_t>> vis_flags(plan.nodes.size());
  for (size_t i = 0; i < plan.nodes.size(); ++i) {
    NodePlan& n = plan.nodes[i];
    const std::string np = "nodes." + n.name;
    try {
      n.inst = n.lib->create(n.params, plan.robot);
    } catch (const LoadError& e) {
      fail_at_param(src, nodes[n.name], np, n.plugin, e.what());
    }
    char buf[1024] = "";
    sf_error_sink err{buf, sizeof buf};
    sf_io io{};
    if (n.lib->desc().io(n.inst.get(), &io, &err) != SF_OK)
      src.fail(nodes[n.name], np, std::string("plugin '") + n.plugin + "' failed to describe its channels: " + buf);
    if (io.decimation > 1) {
      if (n.kind != SF_KIND_STAGE)
        src.fail(nodes[n.name], np, "plugin '" + n.plugin + "' asks to decimate, but only a stage can");
      n.decimation = io.decimation;
    }
    if (n.input >= 0) {
      const NodePlan& in = plan.nodes[n.input];
      visible[i] = visible[n.input];
      producer_of[i] = producer_of[n.input];
      for (size_t k = 0; k < in.out_names.size(); ++k) {
        visible[i][in.out_names[k]] = in.out_cols[k];
        producer_of[i][in.out_names[k]] = in.name;
      }
      vis_flags[i] = vis_flags[n.input];
      if (in.flag_col >= 0) vis_flags[i].push_back(in.flag_col);
    }
    for (uint32_t k = 0; k < io.n_inputs; ++k) {
      const std::string c = io.inputs[k];
      if (c == "*") continue;
      n.in_names.push_back(c);
      const auto it = visible[i].find(c);
      if (it == visible[i].end()) {
        std::vector<std::string> have;
        for (const auto& v : visible[i]) have.push_back(v.first);
        const std::string near = nearest(c, have);
        src.fail(nodes[n.name]["input"], np + ".input",
                 "plugin '" + n.plugin + "' needs channel '" + c + "', which its input '" + plan.nodes[n.input].name +
                     "' does not carry" + (near.empty() ? "" : " (nearest: '" + near + "')"));
      }
      n.in_cols.push_back(it->second);
    }
    for (uint32_t k = 0; k < io.n_outputs; ++k) {
      const std::string c = io.outputs[k];
      // An output may shadow one of the node's own inputs (a filter's
      // conditioned strains keep their names): it gets a fresh column, so
      // nodes upstream of this one still see the raw values.
      const bool shadows = std::find(n.in_names.begin(), n.in_names.end(), c) != n.in_names.end();
      if (visible[i].count(c) && !shadows)
        src.fail(nodes[n.name], np,
                 "plugin '" + n.plugin + "' produces channel '" + c + "', already produced upstream by '" +
                     producer_of[i][c] + "'");
      if (std::find(n.out_names.begin(), n.out_names.end(), c) != n.out_names.end())
        src.fail(nodes[n.name], np, "plugin '" + n.plugin + "' lists output channel '" + c + "' twice");
      n.out_names.push_back(c);
      n.out_cols.push_back(static_cast<int32_t>(plan.column_names.size()));
      plan.column_names.push_back(c);
    }
    if (n.kind != SF_KIND_SINK) n.flag_col = static_cast<int32_t>(plan.n_flag_columns++);
    for (const auto& v : visible[i]) {
      n.visible_names.push_back(v.first);
      n.visible_cols.push_back(v.second);
    }
    // Present the visible channels in block (acquisition) order.
    std::vector<size_t> idx(n.visible_cols.size());
    for (size_t k = 0; k < idx.size(); ++k) idx[k] = k;
    std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return n.visible_cols[a] < n.visible_cols[b]; });
    std::vector<std::string> vn;
    std::vector<int32_t> vc;
    for (size_t k : idx) {
      vn.push_back(n.visible_names[k]);
      vc.push_back(n.visible_cols[k]);
    }
    n.visible_names = vn;
    n.visible_cols = vc;
    for (const auto& s : n.visible_names) n.visible_name_ptrs.push_back(s.c_str());
    n.visible_flag_cols = vis_flags[i];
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
                           plan.resolved_yaml.c_str(),
                           plan.robot_yaml.c_str(),
                           {}};
    buf[0] = '\0';
    if (n.lib->desc().bind(n.inst.get(), &n.binding, &err) != SF_OK)
      src.fail(nodes[n.name], np, std::string("plugin '") + n.plugin + "' refused its channels: " + buf);
  }
  for (const auto& n : plan.nodes)
    if (n.kind == SF_KIND_STAGE && n.consumers.empty())
      src.fail(nodes[n.name], "nodes." + n.name,
               "stage '" + n.name + "' has no consumer: its results would be computed and thrown away (add a sink, e.g. plugin: null)");
  // Every queue full while every node holds one block: the driver only waits
  // for the pool when a `block` edge is full, never on a `drop` path.
  // A decimating stage holds a second block (its output) while it fills it.
  plan.pool_blocks = 2;
  for (const auto& n : plan.nodes)
    plan.pool_blocks += 1 + (n.decimation > 1 ? 1 : 0) + (n.input >= 0 ? queue_capacity(n.in_depth) : 0);
  return plan;
}

}  // namespace sf
