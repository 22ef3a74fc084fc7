// SPDX-License-Identifier: Apache-2.0
// strainflow plugin SDK: a block's columns, and the run's statistics a
// plugin may read through its binding.
#pragma once

#include <strainflow/abi.h>

#include <cstdint>
#include <vector>

namespace sf {

// Column access: channel `col` of a block is contiguous across its scans.
inline double* column(sf_block& b, int32_t col) { return b.data + static_cast<size_t>(col) * b.capacity; }
inline const double* column(const sf_block& b, int32_t col) { return b.data + static_cast<size_t>(col) * b.capacity; }
inline uint32_t* flag_column(sf_block& b, int32_t col) { return b.flags + static_cast<size_t>(col) * b.capacity; }

// ABI >= 1.4: the run's per-node statistics through the binding's host
// (sf_host.node_stats), into `nodes`; false when the host offers none. Not
// for the hot path: it takes the host's lock and walks every histogram.
inline bool run_stats(const sf_binding& b, sf_run_stats& run, std::vector<sf_node_stats>& nodes) {
  if (!b.host || !b.host->node_stats) return false;
  run = sf_run_stats{};
  run.struct_size = sizeof run;
  const uint32_t n = b.host->node_stats(b.host->ctx, &run, nullptr, 0);
  nodes.resize(n);
  const uint32_t got = b.host->node_stats(b.host->ctx, &run, nodes.data(), n);
  nodes.resize(got < n ? got : n);
  return true;
}

}  // namespace sf
