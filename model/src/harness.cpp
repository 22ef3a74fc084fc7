// SPDX-License-Identifier: Apache-2.0
#include <strainflow/testing/harness.hpp>

#include <algorithm>
#include <map>
#include <stdexcept>

#include "core/src/block_arena.hpp"
#include "core/src/files.hpp"
#include "core/src/yaml_value.hpp"
#include "robot.hpp"
#include "robot_abi.hpp"
#include "robot_files.hpp"

namespace sf::testing {

struct Harness::Impl {
  std::unique_ptr<RobotAbi> robot;
  std::string robot_yaml;
  uint32_t block_size = 256;
  PluginRegistry registry;
  HostServices host;  // before the nodes: it outlives their plugins (no run: its stats are empty)
  std::vector<std::unique_ptr<NodePlan>> nodes;  // stable: plugins keep pointers into their binding
  Visible visible;                               // downstream of the last plugin
  std::map<std::string, int32_t> inputs;         // the source's or the driver's columns
  std::vector<std::string> column_names;
  size_t n_flag_columns = 0;
  bool has_source = false;
  bool started = false;
  std::unique_ptr<BlockArena> arena;
  sf_block blk{};
  int64_t t0_ns = 0, period_ns = 1'000'000;  // 1 kHz unless set
  uint64_t next_seq = 0;
  std::string error;

  explicit Impl(const std::vector<std::string>& path) : registry(path) {}
  void seal() {
    if (arena) return;
    arena = std::make_unique<BlockArena>(1, block_size, column_names.size(), n_flag_columns);
    blk = arena->block(0);
  }
  int call(size_t i, int rc, const char* buf) {
    if (rc < 0) error = "plugin '" + nodes[i]->plugin + "': " + (buf[0] ? buf : "failed");
    return rc;
  }
};

Harness::Harness(const std::string& robot_file, uint32_t block_size, const std::vector<std::string>& plugin_path)
    : impl_(std::make_unique<Impl>(plugin_path)) {
  impl_->robot = std::make_unique<RobotAbi>(load_robot_model(robot_file, &impl_->robot_yaml), robot_file);
  if (block_size == 0) throw std::invalid_argument("harness: block_size must be at least 1");
  impl_->block_size = block_size;
}

Harness::~Harness() {
  try {
    stop();
  } catch (...) {
  }
}

void Harness::source(const std::vector<std::string>& channels) {
  Impl& h = *impl_;
  if (h.arena || !h.nodes.empty() || h.has_source) throw std::logic_error("harness: source() comes first, once");
  for (const auto& c : channels) {
    if (h.visible.cols.count(c)) throw std::invalid_argument("harness: source channel '" + c + "' given twice");
    h.visible.cols[c] = static_cast<int32_t>(h.column_names.size());
    h.visible.producer[c] = "source";
    h.column_names.push_back(c);
  }
  h.visible.flag_cols.push_back(static_cast<int32_t>(h.n_flag_columns++));  // the source's, as a driver's
  h.inputs = h.visible.cols;
  h.has_source = true;
}

namespace {

// One plugin onto the harness's chain, its parameters from `body` (at key
// path `np` of `src`), relative files against `base`.
size_t add_node(Harness::Impl& h, const std::string& plugin, const std::string& name, const Source& src,
                const Value& body, const std::string& np, const std::string& base) {
  if (h.arena) throw std::logic_error("harness: add() after the block is in use");
  auto n = std::make_unique<NodePlan>();
  n->name = name;
  n->plugin = plugin;
  n->lib = h.registry.find(plugin);
  n->kind = n->lib->desc().kind;
  if (n->kind == SF_KIND_DRIVER && (!h.nodes.empty() || h.has_source))
    throw std::invalid_argument("harness: driver '" + plugin + "' must be the first plugin, without source()");
  resolve_params(src, body, np, base, *n);
  n->inst = n->lib->create(n->params, *h.robot);
  char buf[1024] = "";
  sf_error_sink err{buf, sizeof buf};
  sf_io io{};
  if (n->lib->desc().io(n->inst.get(), &io, &err) != SF_OK)
    throw std::runtime_error("plugin '" + plugin + "' failed to describe its channels: " + buf);
  n->decimation = io.decimation > 1 ? io.decimation : 1;
  const std::string input = h.nodes.empty() ? "source" : h.nodes.back()->name;
  h.visible =
      assign_columns(*n, io, h.visible, n->kind, plugin, name, input, h.column_names, h.n_flag_columns, h.robot.get());
  if (n->kind == SF_KIND_DRIVER) h.inputs = h.visible.cols;
  make_binding(*n, "", h.robot_yaml.c_str(), h.host.host());
  if (n->lib->desc().bind(n->inst.get(), &n->binding, &err) != SF_OK)
    throw std::runtime_error("plugin '" + plugin + "' refused its channels: " + buf);
  h.nodes.push_back(std::move(n));
  return h.nodes.size() - 1;
}

}  // namespace

size_t Harness::add(const std::string& plugin, const std::string& params_yaml) {
  const YamlDocument doc = parse_yaml(params_yaml, plugin + " parameters");
  if (!doc.root.is_map() && !doc.root.is_null())
    throw ConfigError(plugin + " parameters: expected a YAML map, found " + describe(doc.root));
  return add_node(*impl_, plugin, plugin, doc.src, doc.root.is_map() ? doc.root : Value{Value::Kind::kMap}, plugin,
                  ".");
}

std::vector<std::string> Harness::add_graph_stages(const std::string& graph_file,
                                                   const std::vector<std::string>& overrides) {
  const GraphDesc desc = parse_graph(read_config_file(graph_file, "graph file"), graph_file, overrides);
  const GraphPlan plan = resolve_graph(desc);
  // The harness runs stages on its own robot: a calibration's geometry and
  // the gains it gives condition would not apply. Said, not ignored.
  if (!plan.calibration.file.empty())
    desc.src.fail(
        desc.root["calibration"], "calibration",
        "the harness does not apply a graph's calibration (" + plan.calibration.file + "); strainflow run does");
  std::vector<std::string> names;
  std::string prev = plan.nodes.empty() ? "" : plan.nodes[0].name;
  for (const auto& n : plan.nodes) {
    if (n.kind != SF_KIND_STAGE) continue;
    const NodeDesc& nd = desc.node(n.name);
    if (nd.input != prev)
      desc.src.fail(*nd.body, "nodes." + n.name + ".input",
                    "the harness runs one chain of stages, and '" + n.name + "' reads '" + nd.input + "', not '" +
                        prev + "' (the stage before it)");
    const size_t k = add_node(*impl_, n.plugin, n.name, desc.src, *nd.body, "nodes." + n.name, desc.base);
    if (impl_->nodes[k]->decimation > 1)
      desc.src.fail(*nd.body, "nodes." + n.name,
                    "'" + n.name + "' decimates, which the harness does not do (strainflow run does)");
    names.push_back(n.name);
    prev = n.name;
  }
  return names;
}

void Harness::start() {
  impl_->started = true;
  for (auto& n : impl_->nodes) {
    char buf[1024] = "";
    sf_error_sink err{buf, sizeof buf};
    if (n->lib->desc().start(n->inst.get(), &err) != SF_OK)
      throw std::runtime_error("plugin '" + n->plugin + "' failed to start: " + buf);
  }
}

void Harness::stop() {
  if (!impl_->started) return;
  impl_->started = false;
  std::string first;
  for (auto& n : impl_->nodes) {
    char buf[1024] = "";
    sf_error_sink err{buf, sizeof buf};
    if (n->lib->desc().stop(n->inst.get(), &err) != SF_OK && first.empty())
      first = "plugin '" + n->plugin + "' failed to stop: " + buf;
  }
  if (!first.empty()) throw std::runtime_error(first);
}

sf_block& Harness::block() {
  impl_->seal();
  return impl_->blk;
}

void Harness::set_scans(uint32_t n) {
  Impl& h = *impl_;
  h.seal();
  if (n > h.block_size)
    throw std::invalid_argument("harness: " + std::to_string(n) + " scans in a block of " +
                                std::to_string(h.block_size));
  h.blk.n = n;
  for (uint32_t i = 0; i < n; ++i) {
    h.blk.seq[i] = h.next_seq;
    h.blk.t_ns[i] = h.t0_ns + static_cast<int64_t>(h.next_seq) * h.period_ns;
    ++h.next_seq;
  }
  std::fill(h.blk.flags, h.blk.flags + h.arena->flag_columns() * h.arena->stride(), 0u);
}

double* Harness::column(const std::string& channel) {
  Impl& h = *impl_;
  h.seal();
  const auto it = h.visible.cols.find(channel);
  if (it == h.visible.cols.end()) throw std::invalid_argument("harness: no channel '" + channel + "' in the block");
  return h.blk.data + static_cast<size_t>(it->second) * h.blk.capacity;
}

double* Harness::input(const std::string& channel) {
  Impl& h = *impl_;
  h.seal();
  const auto it = h.inputs.find(channel);
  if (it == h.inputs.end()) throw std::invalid_argument("harness: no source or driver channel '" + channel + "'");
  return h.blk.data + static_cast<size_t>(it->second) * h.blk.capacity;
}

std::vector<std::string> Harness::outputs(size_t plugin) const { return impl_->nodes.at(plugin)->out_names; }

uint32_t Harness::flags(uint32_t scan) const {
  const Impl& h = *impl_;
  uint32_t f = 0;
  for (size_t c = 0; h.arena && c < h.n_flag_columns; ++c) f |= h.blk.flags[c * h.blk.capacity + scan];
  return f;
}

const sf_robot& Harness::robot() const { return impl_->robot->robot(); }
const sf_plugin_descriptor& Harness::descriptor(size_t plugin) const { return impl_->nodes.at(plugin)->lib->desc(); }
sf_instance* Harness::instance(size_t plugin) const { return impl_->nodes.at(plugin)->inst.get(); }

int Harness::process(size_t i) {
  Impl& h = *impl_;
  h.seal();
  const NodePlan& n = *h.nodes.at(i);
  if (n.kind == SF_KIND_DRIVER) throw std::logic_error("harness: plugin '" + n.plugin + "' is a driver: read()");
  char buf[1024] = "";
  sf_error_sink err{buf, sizeof buf};
  return h.call(i, n.lib->desc().process(n.inst.get(), &h.blk, &err), buf);
}

int Harness::push() {
  for (size_t i = 0; i < impl_->nodes.size(); ++i) {
    if (impl_->nodes[i]->kind == SF_KIND_DRIVER) continue;
    const int rc = process(i);
    if (rc < 0) return rc;
  }
  return SF_OK;
}

int Harness::read(uint32_t max, int64_t timeout_ns) {
  Impl& h = *impl_;
  h.seal();
  if (h.nodes.empty() || h.nodes[0]->kind != SF_KIND_DRIVER) throw std::logic_error("harness: no driver to read()");
  h.blk.n = 0;
  std::fill(h.blk.flags, h.blk.flags + h.arena->flag_columns() * h.arena->stride(), 0u);
  char buf[1024] = "";
  sf_error_sink err{buf, sizeof buf};
  const NodePlan& d = *h.nodes[0];
  return h.call(0, d.lib->desc().read(d.inst.get(), &h.blk, std::min(max, h.block_size), timeout_ns, &err), buf);
}

const std::string& Harness::error() const { return impl_->error; }

void Harness::set_clock(int64_t t0_ns, int64_t period_ns) {
  impl_->t0_ns = t0_ns;
  impl_->period_ns = period_ns;
}

}  // namespace sf::testing
