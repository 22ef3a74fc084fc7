// SPDX-License-Identifier: Apache-2.0
// Condition-stage throughput on one core (Google Benchmark): 36 channels of
// quarter-bridge ratios converted to strain and low-passed (4th-order
// Butterworth), next to the same stage passing strains through untouched
// (the baseline: what reading and writing the columns costs), and next to
// the same conversion in the x86-64 baseline's kernels (STRAINFLOW_SIMD=
// baseline when the harness is made; strainflow/simd.hpp) to show what the
// AVX2 ones give.
#include <benchmark/benchmark.h>
#include <strainflow/simd.hpp>
#include <strainflow/testing/harness.hpp>

#include <cstdlib>

#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "bench_support.hpp"

namespace {

constexpr uint32_t kBlock = 1024;

// The sim declares the board's channels; condition runs on them.
sf::testing::Harness* make(const std::string& condition_params) {
  auto* h = new sf::testing::Harness(sf::bench::kRobot, kBlock);
  h->add("sim");
  h->add("condition", "{" + condition_params + "}");
  h->start();
  h->set_scans(kBlock);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-2e-4, 2e-4);
  for (const auto& c : h->outputs(0))
    for (uint32_t i = 0; i < kBlock; ++i) h->input(c)[i] = u(rng);
  return h;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  sf::testing::Harness* full =
      make("source: bridge, bridge: quarter, sample_rate_hz: 10000, lowpass_hz: 500, lowpass_order: 4");
  sf::testing::Harness* pass = make("source: strain");
  setenv("STRAINFLOW_SIMD", "baseline", 1);
  sf::testing::Harness* base =
      make("source: bridge, bridge: quarter, sample_rate_hz: 10000, lowpass_hz: 500, lowpass_order: 4");
  unsetenv("STRAINFLOW_SIMD");
  for (auto [name, b] : {std::pair{"condition/bridge+lowpass4", full}, std::pair{"condition/strain passthrough", pass},
                         std::pair{"condition/bridge+lowpass4 baseline kernels", base}}) {
    sf::testing::Harness* bb = b;
    benchmark::RegisterBenchmark(name,
                                 [bb](benchmark::State& st) {
                                   for (auto _ : st) bb->process(1);
                                   st.SetItemsProcessed(st.iterations() * kBlock);
                                 })
        ->Repetitions(5)
        ->ReportAggregatesOnly(true)
        ->MinTime(0.2);
  }
  sf::bench::RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  const double a = rep.rate["condition/bridge+lowpass4"], b = rep.rate["condition/strain passthrough"];
  if (a > 0 && b > 0)
    std::printf(
        "\ncondition, 36 channels, one core, blocks of %u: bridge + 4th-order low-pass %.2f M scans/s, "
        "strain passthrough %.2f M scans/s, ratio %.2f\n",
        kBlock, a / 1e6, b / 1e6, a / b);
  if (const double c = rep.rate["condition/bridge+lowpass4 baseline kernels"]; a > 0 && c > 0)
    std::printf(
        "bridge + low-pass in this CPU's kernels (%s) %.2f M scans/s, in the x86-64 baseline's %.2f M scans/s, "
        "ratio %.2f\n",
        sf::simd::name(sf::simd::detect()), a / 1e6, c / 1e6, a / c);
  benchmark::Shutdown();
  return 0;
}
