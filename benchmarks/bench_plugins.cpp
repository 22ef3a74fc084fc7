// SPDX-License-Identifier: Apache-2.0
// Benchmark plugins: an in-memory source that fills whole blocks with no
// work per scan beyond sequence and timestamp, and a trivial pass-through
// stage. With them a run measures the engine itself: handover, queues,
// refcounts and statistics. BENCH_PLUGIN selects which.
#include <strainflow/plugin.hpp>

#include <ctime>

namespace {

#if BENCH_PLUGIN == 1
constexpr sf_param_desc kParams[] = {
    sf::param_int("count", "scans", "100000000", 1, 1e15, "scans to produce, then end"),
};
class Source : public sf::Node {
 public:
  Source(const sf::Params& p, const sf_robot&) : count_(static_cast<uint64_t>(p.integer("count"))) { outputs_ = {"x"}; }
  void start() override { seq_ = 0; }
  int read(sf_block& b, uint32_t max, int64_t) override {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    const int64_t now = static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    uint32_t n = max;
    if (count_ - seq_ < n) n = static_cast<uint32_t>(count_ - seq_);
    for (uint32_t i = 0; i < n; ++i) {
      b.seq[b.n + i] = seq_ + i;
      b.t_ns[b.n + i] = now;  // one clock read per block: the acquisition time of the batch
    }
    b.n += n;
    seq_ += n;
    return seq_ >= count_ ? SF_END : SF_OK;
  }

 private:
  uint64_t count_, seq_ = 0;
};
}  // namespace
STRAINFLOW_PLUGIN(Source, SF_KIND_DRIVER, "bsource", "1.0", "driver", "benchmark: in-memory source", kParams)
#elif BENCH_PLUGIN == 2
constexpr sf_param_desc kParams[] = {
    sf::param_bool("touch", "false", "read the first scan's sequence number (keeps the block in cache)"),
};
class Pass : public sf::Node {
 public:
  Pass(const sf::Params& p, const sf_robot&) : touch_(p.flag("touch")) {}
  int process(sf_block& b) override {
    if (touch_ && b.n) sink_ += b.seq[0];
    return SF_OK;
  }

 private:
  bool touch_;
  uint64_t sink_ = 0;
};
}  // namespace
STRAINFLOW_PLUGIN(Pass, SF_KIND_STAGE, "bpass", "1.0", "filter", "benchmark: trivial stage", kParams)
#endif
