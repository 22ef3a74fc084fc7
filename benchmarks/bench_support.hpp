// What the single-core stage benchmarks share: one block, laid out as the
// engine lays it out, bound to the real plugins of a graph (no engine
// threads), and a Google Benchmark reporter that keeps the medians for the
// closing ratios.
#pragma once

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "engine.hpp"
#include "graph.hpp"

namespace sf::bench {

inline const std::string kRobot = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/unlv_three_link.yaml";

struct BoundBlock {
  sf::GraphPlan plan;
  std::vector<double> data;
  std::vector<uint64_t> seq;
  std::vector<int64_t> t;
  std::vector<uint32_t> flags;
  sf_block blk{};

  // `nodes` is the graph's nodes: section (the robot and block size are added).
  BoundBlock(const std::string& nodes, uint32_t scans) {
    const std::string g = "/tmp/sf_bench_" + std::to_string(::getpid()) + ".yaml";
    FILE* f = std::fopen(g.c_str(), "w");
    std::fprintf(f, "robot: %s\nblock_size: %u\nnodes:\n%s", kRobot.c_str(), scans, nodes.c_str());
    std::fclose(f);
    plan = sf::load_graph(g, {});
    std::remove(g.c_str());
    const uint32_t stride = static_cast<uint32_t>(sf::column_stride(scans));
    data.assign(plan.column_names.size() * stride, 0.0);
    seq.assign(scans, 0);
    t.assign(scans, 0);
    flags.assign(plan.n_flag_columns * stride, 0);
    blk = sf_block{scans, stride, data.data(), seq.data(), t.data(), flags.data(), {}};
  }
  double& at(int col, uint32_t i) { return data[static_cast<size_t>(col) * blk.capacity + i]; }
  double at(int col, uint32_t i) const { return data[static_cast<size_t>(col) * blk.capacity + i]; }
  int col_of(size_t node, const std::string& name) const {
    const auto& n = plan.nodes[node];
    for (size_t k = 0; k < n.out_names.size(); ++k)
      if (n.out_names[k] == name) return n.out_cols[k];
    return -1;
  }
  void start(size_t node) {
    char buf[256];
    sf_error_sink err{buf, sizeof buf};
    plan.nodes[node].lib->desc().start(plan.nodes[node].inst.get(), &err);
  }
  void process(size_t node) {
    char buf[256];
    sf_error_sink err{buf, sizeof buf};
    plan.nodes[node].lib->desc().process(plan.nodes[node].inst.get(), &blk, &err);
  }
};

// Keeps the median items/s of each benchmark, by name.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs)
      if (r.aggregate_name == "median") {
        const auto it = r.counters.find("items_per_second");
        if (it != r.counters.end()) rate[r.run_name.function_name] = it->second.value;
      }
  }
  std::map<std::string, double> rate;
};

}  // namespace sf::bench
