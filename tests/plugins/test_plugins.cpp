// SPDX-License-Identifier: Apache-2.0
// Test plugins for the loader, built as separate shared objects: one good,
// one for another ABI, one whose create throws, one that fails in process,
// a counter driver, a slow sink, one with structured parameters (ABI 1.3)
// and one written as ABI 1.2 plugins were.
// TEST_PLUGIN selects which (see tests/CMakeLists.txt).
#include <strainflow/paper_arm.h>
#include <strainflow/plugin.hpp>

#include <time.h>

#include <algorithm>
#include <thread>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_double("gain", "", "2", -10, 10, "multiplies channel x into y"),
    sf::param_int("fail_after", "blocks", "0", 0, 1000000, "fail in process after this many blocks (0: never)"),
    sf::param_int("decimate", "", "1", 1, 1000, "keep one scan in N (the host decimates)"),
    sf::param_string("out", "y", "name of the output channel"),
    sf::param_list("work_ns", "",
                   "CPU time spent per scan (busy), phase by phase: [a, b, ...], each phase "
                   "phase_blocks blocks long, the last one to the end"),
    sf::param_int("phase_blocks", "blocks", "1000", 1, 1000000000, "blocks in each phase of work_ns"),
    sf::param_int("elsewhere_ns", "ns", "0", 0, 1000000000,
                  "more CPU time per scan while it runs on another thread than its first block's (a stage whose "
                  "data stayed in the other core's cache)"),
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
    if (p.has("work_ns"))
      for (const auto& w : p.list("work_ns")) work_ns_.push_back(std::stoll(w));
    phase_blocks_ = p.has("phase_blocks") ? p.integer("phase_blocks") : 1000;
    elsewhere_ns_ = p.has("elsewhere_ns") ? p.integer("elsewhere_ns") : 0;
  }
  int process(sf_block& b) override {
    ++seen_;
    if (fail_after_ && seen_ > fail_after_)
      return fail("failing on purpose after " + std::to_string(fail_after_) + " blocks");
    if (seen_ == 1) first_thread_ = std::this_thread::get_id();
    if (!work_ns_.empty() || elsewhere_ns_) {
      // A stage that costs what the test says, in this thread's CPU time
      // (however often other processes preempt it).
      const size_t phase = std::min<size_t>(static_cast<size_t>((seen_ - 1) / phase_blocks_),
                                            work_ns_.empty() ? 0 : work_ns_.size() - 1);
      long long per_scan = work_ns_.empty() ? 0 : work_ns_[phase];
      if (std::this_thread::get_id() != first_thread_) per_scan += elsewhere_ns_;
      const long long until = cpu_ns() + per_scan * b.n;
      while (cpu_ns() < until) {
      }
    }
    const double* x = sf::column(b, in_col(0));
    double* y = sf::column(b, out_col(0));
    for (uint32_t i = 0; i < b.n; ++i) y[i] = gain_ * x[i];
    return SF_OK;
  }

 private:
  static long long cpu_ns() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1000000000LL + ts.tv_nsec;
  }
  double gain_;
  long long fail_after_, seen_ = 0, phase_blocks_ = 1000, elsewhere_ns_ = 0;
  std::thread::id first_thread_;
  std::vector<long long> work_ns_;
};

}  // namespace

#if TEST_PLUGIN == 1
STRAINFLOW_PLUGIN(Scale, SF_KIND_STAGE, "tgood", "1.2.3", "filter", "test: y = gain x", kParams)
#elif TEST_PLUGIN == 2
// Built as if for a future ABI major.
STRAINFLOW_PLUGIN_EXPORT const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {
  static sf_plugin_descriptor d =
      sf::detail::make_descriptor<Scale>(SF_KIND_STAGE, "twrongabi", "1.0", "filter", "test: wrong ABI", kParams, 2);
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
      if (skip_ && seq_ % static_cast<uint64_t>(skip_) == static_cast<uint64_t>(skip_ - 1))
        ++seq_;  // the board lost this one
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

#if TEST_PLUGIN == 7
namespace {
constexpr sf_param_desc kStructParams[] = {
    sf::param_list("names", "", "each name becomes an output channel"),
    sf::param_map("table", "each entry becomes an output channel 'name.key=value'; a field 'reject' is refused"),
};
// ABI 1.3-1.5: a list and a map arrive structured. Its outputs spell out what
// it received, so a test reads them from the plan's column names.
class Struct : public sf::Node {
 public:
  Struct(const sf::Params& p, const sf_robot&) {
    inputs_ = {"x"};
    for (const auto& n : p.list("names")) outputs_.push_back(n);
    for (const auto& e : p.map("table")) {
      for (const auto& [k, v] : e.fields) {
        if (k == "reject") throw sf::ParamError("table." + e.name + ".reject", "refused on purpose: '" + v + "'");
        outputs_.push_back(e.name + "." + k + "=" + v);
      }
    }
  }
  int process(sf_block&) override { return SF_OK; }
};
}  // namespace
// Built as ABI 1.5 had it: create_values, no create_typed, so the host's
// 1.3-1.5 path (text and structure) stays tested.
STRAINFLOW_PLUGIN_EXPORT const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {
  static const sf_plugin_descriptor d = [] {
    sf_plugin_descriptor x = sf::detail::make_descriptor<Struct>(
        SF_KIND_STAGE, "tstruct", "1.0", "filter", "test: structured parameters (ABI 1.5)", kStructParams, 2);
    x.abi_major = 1;
    x.abi_minor = 5;
    x.create_typed = nullptr;
    return x;
  }();
  return &d;
}
#elif TEST_PLUGIN == 8
// A plugin as ABI 1.2 built them, by hand: the abi.h of 1.2 in effect
// (no create_values, a map as a string with flag 0x10, a list as a
// string). It proves the host still hands such plugins their values as
// text: each output channel spells out the text it received.
#include <string>
#include <vector>
namespace {
constexpr sf_param_desc kLegacyParams[] = {
    {"names", SF_PARAM_STRING, "", "", 0, 0, nullptr, "comma-joined list", 0},
    {"table", SF_PARAM_STRING, "", "", 0, 0, nullptr, "a 1.2 map", 0x10u},
    {"refuse", SF_PARAM_BOOL, "", "false", 0, 0, nullptr, "fail in create, naming a key in prose", 0},
};
struct Legacy {
  std::vector<std::string> outs;
  std::vector<const char*> ptrs;
  const char* in = "x";
};
sf_instance* legacy_create(const sf_kv* kv, uint32_t n, const sf_robot* robot, sf_error_sink* err) {
  // A 1.x plugin's robot is 1.x's: the paper's arm, of that struct's size.
  if (!robot || reinterpret_cast<const sf_paper_arm*>(robot)->struct_size != sizeof(sf_paper_arm)) {
    std::snprintf(err->buf, err->size, "not handed the 1.x robot");
    return nullptr;
  }
  auto* l = new Legacy;
  for (uint32_t i = 0; i < n; ++i) {
    std::string v = kv[i].value;
    if (std::string(kv[i].key) == "refuse" && v == "true") {
      std::snprintf(err->buf, err->size, "table: refused in prose, the 1.2 way");
      delete l;
      return nullptr;
    }
    if (std::string(kv[i].key) == "refuse" || v.empty()) continue;
    // (Spelled with characters a channel name may hold: tab |, newline ;, comma +.)
    for (char& c : v) c = c == '\t' ? '|' : c == '\n' ? ';' : c == ',' ? '+' : c;
    l->outs.push_back(std::string(kv[i].key) + ":" + v);
  }
  for (auto& s : l->outs) l->ptrs.push_back(s.c_str());
  return reinterpret_cast<sf_instance*>(l);
}
void legacy_destroy(sf_instance* p) { delete reinterpret_cast<Legacy*>(p); }
int legacy_io(sf_instance* p, sf_io* io, sf_error_sink*) {
  auto* l = reinterpret_cast<Legacy*>(p);
  *io = sf_io{1, &l->in, static_cast<uint32_t>(l->ptrs.size()), l->ptrs.data(), 0};
  return SF_OK;
}
int legacy_ok(sf_instance*, sf_error_sink*) { return SF_OK; }
int legacy_bind(sf_instance*, const sf_binding*, sf_error_sink*) { return SF_OK; }
int legacy_process(sf_instance*, sf_block*, sf_error_sink*) { return SF_OK; }
}  // namespace
STRAINFLOW_PLUGIN_EXPORT const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {
  static const sf_plugin_descriptor d = {
      1,
      2,
      static_cast<uint32_t>(sizeof(sf_plugin_descriptor)),  // 1.2 had the same size (reserved[8])
      SF_KIND_STAGE,
      "tlegacy",
      "1.0",
      "filter",
      "test: an ABI 1.2 plugin",
      kLegacyParams,
      3,
      legacy_create,
      legacy_destroy,
      legacy_io,
      legacy_bind,
      legacy_ok,
      legacy_ok,
      nullptr,
      legacy_process,
      nullptr,
      nullptr,
      {}};
  return &d;
}
#endif
