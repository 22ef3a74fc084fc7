// SPDX-License-Identifier: Apache-2.0
#include "host.hpp"

#include <algorithm>
#include <cstring>

namespace sf {

HostServices::HostServices() {
  host_.struct_size = sizeof(sf_host);
  host_.ctx = this;
  host_.node_stats = &HostServices::node_stats;
}

void HostServices::attach(std::function<RunSnapshot()> live) {
  std::lock_guard<std::mutex> g(m_);
  live_ = std::move(live);
  state_ = SF_RUN_ACTIVE;
}

void HostServices::detach(RunSnapshot final_figures) {
  std::lock_guard<std::mutex> g(m_);
  live_ = nullptr;
  final_ = std::move(final_figures);
  state_ = SF_RUN_ENDED;
}

uint32_t HostServices::node_stats(void* ctx, sf_run_stats* run, sf_node_stats* out, uint32_t max) {
  auto* self = static_cast<HostServices*>(ctx);
  std::lock_guard<std::mutex> g(self->m_);
  const RunSnapshot s = self->live_ ? self->live_() : self->final_;
  if (self->names_.empty() && !s.nodes.empty()) {
    for (const auto& n : s.nodes) {
      self->names_.push_back(n.name);
      self->plugins_.push_back(n.plugin);
      self->kinds_.push_back(n.kind);
    }
  }
  const uint32_t n_nodes = static_cast<uint32_t>(s.nodes.size());
  if (run) {
    run->state = self->state_;
    run->elapsed_s = s.elapsed_s;
    run->n_nodes = n_nodes;
  }
  const uint32_t k_max = std::min({n_nodes, max, static_cast<uint32_t>(self->names_.size())});
  for (uint32_t k = 0; k < k_max && out; ++k) {
    const NodeSnapshot& n = s.nodes[k];
    sf_node_stats& o = out[k];
    o = sf_node_stats{};
    o.name = self->names_[k].c_str();
    o.plugin = self->plugins_[k].c_str();
    o.kind = self->kinds_[k].c_str();
    o.scans_in = n.scans_in;
    o.scans_out = n.scans_out;
    o.blocks = n.blocks;
    o.dropped_scans = n.dropped_scans;
    o.dropped_blocks = n.dropped_blocks;
    o.queue_depth = n.queue_depth;
    o.queue_hwm = n.queue_hwm;
    o.queue_capacity = n.queue_capacity;
    o.gap_scans = n.gap_scans;
    o.drop_seen = n.drop_seen;
    o.disorder = n.disorder;
    o.busy_fraction = n.busy_fraction;
    o.busy_ns = n.busy_ns;
    o.lat_count = n.lat_count;
    o.lat_sum_ns = n.lat_sum_ns;
    o.lat_p50_ns = n.lat_p50_ns;
    o.lat_p99_ns = n.lat_p99_ns;
    o.lat_max_ns = n.lat_max_ns;
    static_assert(NodeSnapshot::kLatBuckets == SF_LAT_BUCKETS);
    std::memcpy(o.lat_below, n.lat_below, sizeof o.lat_below);
  }
  return n_nodes;
}

}  // namespace sf
