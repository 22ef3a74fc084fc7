// SPDX-License-Identifier: Apache-2.0
// The services the host offers every node through sf_binding.host (ABI
// 1.4): the run's statistics. One per plan; a pipeline attaches itself for
// the run and leaves its final figures behind when it ends, so a sink can
// still report them after every thread has stopped.
#pragma once

#include <strainflow/abi.h>

#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "stats.hpp"

namespace sf {

class HostServices {
 public:
  HostServices();
  HostServices(const HostServices&) = delete;
  HostServices& operator=(const HostServices&) = delete;

  const sf_host* host() const { return &host_; }

  // A run begins: `live` gives its snapshot while the threads run.
  void attach(std::function<RunSnapshot()> live);
  // The run ended: these are its final figures.
  void detach(RunSnapshot final_figures);

 private:
  static uint32_t node_stats(void* ctx, sf_run_stats* run, sf_node_stats* out, uint32_t max);

  std::mutex m_;
  std::function<RunSnapshot()> live_;
  RunSnapshot final_;
  sf_run_state state_ = SF_RUN_IDLE;
  // The names handed out: set once, so the pointers stay valid.
  std::vector<std::string> names_, plugins_, kinds_;
  sf_host host_{};
};

}  // namespace sf
