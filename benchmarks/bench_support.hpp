// SPDX-License-Identifier: Apache-2.0
// What the single-core stage benchmarks share: the default robot and a
// Google Benchmark reporter that keeps the medians for the closing ratios.
// The plugins run in the plugin harness (strainflow/testing/harness.hpp):
// one block laid out as the engine lays it out, no engine threads.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace sf::bench {

inline const std::string kRobot =
    std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/unlv_three_link_urdf.yaml";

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
