// Test plugins for the loader, built as separate shared objects: one good,
// one for another ABI, one whose create throws, one that fails in process.
// TEST_PLUGIN selects which (see tests/CMakeLists.txt).
#include <strainflow/plugin.hpp>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_double("gain", "", "2", -10, 10, "multiplies channel x into y"),
    sf::param_int("fail_after", "blocks", "0", 0, 1000000, "fail in process after this many blocks (0: never)"),
    sf::param_int("decimate", "", "1", 1, 1000, "keep one scan in N (the host decimates)"),
    sf::param_string("out", "y", "name of the output channel"),
};

class Scale : public sf::Node {
 public:
  Scale(const sf::Params& p, const sf_robot&) : gain_(p.num("gain")), fail_after_(p.integer("fail_after")) {
#if TEST_PLUGIN == 3
    throw std::runtime_error("sensor calibration file missing (thrown on purpose)");
#endif
    inputs_ = {"x"};
    // (The loader test creates it by hand with gain and fail_after only.)
    outputs_ = {p.has("out") ? p.str("out") : "y"};
    decimation_ = p.has("decimate") ? static_cast<uint32_t>(p.integer("decimate")) : 1;
  }
  int process(sf_block& b) override {
    if (fail_after_ && ++blocks_ > fail_after_) return fail("failing on purpose after " + std::to_string(fail_after_) + " blocks");
    const double* x = sf::column(b, in_col(0));
    double* y = sf::column(b, out_col(0));
    for (uint32_t i = 0; i < b.n; ++i) y[i] = gain_ * x[i];
    return SF_OK;
  }

 private:
  double gain_;
  long long fail_after_, blocks_ = 0;
};

}  // namespace

#if TEST_PLUGIN == 1
STRAINFLOW_PLUGIN(Scale, SF_KIND_STAGE, "tgood", "1.2.3", "filter", "test: y = gain x", kParams)
#elif TEST_PLUGIN == 2
// Built as if for a future ABI major.
STRAINFLOW_PLUGIN_EXPORT const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {
  static sf_plugin_descriptor d = sf::detail::make_descriptor<Scale>(SF_KIND_STAGE, "twrongabi", "1.0", "filter",
                                                                     "test: wrong ABI", kParams, 2);
  d.abi_major = SF_ABI_MAJOR + 1;
  d.abi_minor = 7;
  return &d;
}
#elif TEST_PLUGIN == 3
STRAINFLOW_PLUGIN(Scale, SF_KIND_STAGE, "tthrows", "1.0", "filter", "test: create throws", kParams)
#elif TEST_PLUGIN == 4
// No descriptor at all: a shared object that is not a plugin.
extern "C" __attribute__((visibility("default"))) int sf_something_else(void) { return 42; }
#endif

#if TEST_PLUGIN == 5
#include <ctime>
namespace {
constexpr sf_param_desc kCounterParams[] = {
    sf::param_int("count", "scans", "1000", 1, 1e12, "scans to produce, then end"),
    sf::param_int("skip_every", "scans", "0", 0, 1e9, "every Nth sequence number is lost by the 'board' (0: none)"),
    sf::param_bool("silent", "false", "produce nothing until stopped (a silent board)"),
};
// A driver whose channel x is its sequence number.
class Counter : public sf::Node {
 public:
  Counter(const sf::Params& p, const sf_robot&)
      : count_(p.integer("count")), skip_(p.integer("skip_every")), silent_(p.flag("silent")) {
    outputs_ = {"x"};
  }
  void start() override { seq_ = 0, made_ = 0; }
  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    if (silent_) {
      timespec ts{0, static_cast<long>(timeout_ns > 0 ? timeout_ns : 0)};
      nanosleep(&ts, nullptr);
      return SF_OK;
    }
    double* x = sf::column(b, out_col(0));
    for (uint32_t k = 0; k < max && made_ < count_; ++k) {
      if (skip_ && seq_ % static_cast<uint64_t>(skip_) == static_cast<uint64_t>(skip_ - 1)) ++seq_;  // the board lost this one
      const uint32_t i = b.n++;
      b.seq[i] = seq_;
      timespec now;
      clock_gettime(CLOCK_MONOTONIC, &now);
      b.t_ns[i] = now.tv_sec * 1000000000LL + now.tv_nsec;
      x[i] = static_cast<double>(seq_);
      ++seq_;
      ++made_;
    }
    return made_ >= count_ ? SF_END : SF_OK;
  }

 private:
  long long count_, skip_;
  bool silent_;
  uint64_t seq_ = 0;
  long long made_ = 0;
};
}  // namespace
STRAINFLOW_PLUGIN(Counter, SF_KIND_DRIVER, "tcounter", "1.0", "driver", "test: x = sequence number", kCounterParams)
#elif TEST_PLUGIN == 6
#include <thread>
namespace {
constexpr sf_param_desc kSlowParams[] = {
    sf::param_int("sleep_us", "us", "1000", 0, 1e7, "time spent on each block"),
};
class Slow : public sf::Node {
 public:
  Slow(const sf::Params& p, const sf_robot&) : sleep_us_(p.integer("sleep_us")) {}
  int process(sf_block&) override {
    std::this_thread::sleep_for(std::chrono::microseconds(sleep_us_));
    return SF_OK;
  }

 private:
  long long sleep_us_;
};
}  // namespace
STRAINFLOW_PLUGIN(Slow, SF_KIND_SINK, "tslow", "1.0", "sink", "test: a slow consumer", kSlowParams)
#endif
