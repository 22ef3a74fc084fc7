// SPDX-License-Identifier: Apache-2.0
// The CLI's DDS side: `strainflow echo`, `strainflow monitor`, and the
// statistics publisher behind `strainflow run --stats-dds NAME`.
#pragma once

#include <memory>
#include <string>

#include "core/src/stats.hpp"

namespace sf {

int cmd_echo(int argc, char** argv);     // argv[2..]: TOPIC and options
int cmd_monitor(int argc, char** argv);  // argv[2..]: options

class StatsPublisher {
 public:
  StatsPublisher(const std::string& pipeline, uint32_t domain, const std::string& partition);
  ~StatsPublisher();
  void publish(const RunSnapshot& s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sf
