// SPDX-License-Identifier: Apache-2.0
// The plugin harness: one plugin, or a short chain of them, on one block,
// without the engine's threads (after GStreamer's GstHarness). A test or a
// benchmark loads plugins by name with parameters and a robot, fills the
// block's channels, pushes it through and reads what came out. Parameters
// are checked against each plugin's schema exactly as in a graph, and
// channels get their columns exactly as the engine gives them.
//
//   sf::testing::Harness h(robot_file);
//   h.source({"x"});                   // what a driver would produce
//   h.add("scale", "{gain: 2}");       // parameters as a YAML map
//   h.start();
//   h.set_scans(3);                    // seq and t_ns from the harness clock
//   h.input("x")[0] = 1.5;
//   h.push();                          // process() of every stage and sink
//   double y = h.column("y")[0];
//
// The clock is the harness's own: scan k of the run is stamped
// t0 + k * period (set_clock), so a test controls time exactly.
#pragma once

#include <strainflow/abi.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sf::testing {

class Harness {
 public:
  // `robot_file`: the robot every plugin receives. `plugin_path`: folders
  // searched before the usual search path ($STRAINFLOW_PLUGIN_PATH, the
  // build's and the install's plugin folders).
  explicit Harness(const std::string& robot_file, uint32_t block_size = 256,
                   const std::vector<std::string>& plugin_path = {});
  ~Harness();
  Harness(const Harness&) = delete;
  Harness& operator=(const Harness&) = delete;

  // Channels the block carries before the first plugin, as a driver would
  // produce them. Not with a driver as the first plugin.
  void source(const std::vector<std::string>& channels);
  // Adds a plugin with its parameters (a YAML map, "{}" for the defaults);
  // returns its index. A driver may only come first. Throws with the
  // message a graph would give (key path, expected, found).
  size_t add(const std::string& plugin, const std::string& params_yaml = "{}");
  // Every stage of a graph file (its nodes that are neither the driver nor
  // a sink), in the graph's order, with the graph's parameters: checked as
  // in the graph, files relative to its folder, `overrides` as --set. The
  // stages must form one chain from the driver, which source() stands for,
  // and keep every scan (no decimation). Returns their names. Errors name
  // the graph's file, line and key as strainflow run does.
  std::vector<std::string> add_graph_stages(const std::string& graph_file,
                                            const std::vector<std::string>& overrides = {});

  void start();  // every plugin's start(), in order; throws naming the plugin
  void stop();

  // The block. Adding a plugin after the block is first used is refused.
  sf_block& block();
  void set_scans(uint32_t n);  // n scans, sequence numbers and times from the clock, flags cleared
  // The column a channel's first producer (the source or the driver)
  // fills: where a test writes the board's values. A stage's output of the
  // same name (a filter's conditioned strains) gets a column of its own.
  double* input(const std::string& channel);
  double* column(const std::string& channel);             // the column of the channel's latest producer
  std::vector<std::string> outputs(size_t plugin) const;  // the channels a plugin writes
  uint32_t flags(uint32_t scan) const;                    // the OR of every flag column
  const sf_robot& robot() const;
  const sf_plugin_descriptor& descriptor(size_t plugin) const;
  sf_instance* instance(size_t plugin) const;

  // process() of plugin i alone, or of every stage and sink in order;
  // returns the first failure's status, its message in error().
  int process(size_t plugin);
  int push();
  // The driver (plugin 0): one read() into the empty block.
  int read(uint32_t max, int64_t timeout_ns);
  const std::string& error() const;

  void set_clock(int64_t t0_ns, int64_t period_ns);

  struct Impl;  // opaque

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace sf::testing
