// Condition-stage throughput on one core (Google Benchmark): 36 channels of
// quarter-bridge ratios converted to strain and low-passed (4th-order
// Butterworth), next to the same stage passing strains through untouched
// (the baseline: what reading and writing the columns costs).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "engine.hpp"
#include "graph.hpp"

namespace {

constexpr uint32_t kBlock = 1024;

struct Bench {
  sf::GraphPlan plan;
  std::vector<double> data;
  std::vector<uint64_t> seq;
  std::vector<int64_t> t;
  std::vector<uint32_t> flags;
  sf_block blk{};
};

Bench* make(const std::string& condition_params) {
  const std::string g = "/tmp/sf_bench_cond_" + std::to_string(::getpid()) + ".yaml";
  FILE* f = std::fopen(g.c_str(), "w");
  std::fprintf(f, "robot: %s/pipeline_configs/robots/unlv_three_link.yaml\nblock_size: %u\nnodes:\n"
               "  acquire: {plugin: sim}\n  filter: {plugin: condition, input: acquire%s}\n  out: {plugin: null, input: filter}\n",
               STRAINFLOW_SOURCE_DIR, kBlock, condition_params.c_str());
  std::fclose(f);
  auto* b = new Bench;
  b->plan = sf::load_graph(g, {});
  std::remove(g.c_str());
  const uint32_t stride = static_cast<uint32_t>(sf::column_stride(kBlock));
  b->data.assign(b->plan.column_names.size() * stride, 0.0);
  b->seq.assign(kBlock, 0);
  b->t.assign(kBlock, 0);
  b->flags.assign(b->plan.n_flag_columns * stride, 0);
  b->blk = sf_block{kBlock, stride, b->data.data(), b->seq.data(), b->t.data(), b->flags.data(), {}};
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-2e-4, 2e-4);
  for (auto& x : b->data) x = u(rng);
  char buf[256];
  sf_error_sink err{buf, sizeof buf};
  b->plan.nodes[1].lib->desc().start(b->plan.nodes[1].inst.get(), &err);
  return b;
}

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs)
      if (r.aggregate_name == "median") rate[r.run_name.function_name] = r.counters.at("items_per_second").value;
  }
  std::map<std::string, double> rate;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  Bench* full = make(", source: bridge, bridge: quarter, sample_rate_hz: 10000, lowpass_hz: 500, lowpass_order: 4");
  Bench* pass = make("");
  for (auto [name, b] : {std::pair{"condition/bridge+lowpass4", full}, std::pair{"condition/strain passthrough", pass}}) {
    Bench* bb = b;
    benchmark::RegisterBenchmark(name, [bb](benchmark::State& st) {
      char buf[256];
      sf_error_sink err{buf, sizeof buf};
      const auto& d = bb->plan.nodes[1].lib->desc();
      for (auto _ : st) d.process(bb->plan.nodes[1].inst.get(), &bb->blk, &err);
      st.SetItemsProcessed(st.iterations() * kBlock);
    })->Repetitions(5)->ReportAggregatesOnly(true)->MinTime(0.2);
  }
  RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  const double a = rep.rate["condition/bridge+lowpass4"], b = rep.rate["condition/strain passthrough"];
  if (a > 0 && b > 0)
    std::printf("\ncondition, 36 channels, one core, blocks of %u: bridge + 4th-order low-pass %.2f M scans/s, "
                "strain passthrough %.2f M scans/s, ratio %.2f\n",
                kBlock, a / 1e6, b / 1e6, a / b);
  benchmark::Shutdown();
  return 0;
}
