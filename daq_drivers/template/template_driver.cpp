// SPDX-License-Identifier: Apache-2.0
// A working driver to copy: a "function generator" board that produces the
// robot's scan channels (t, its joints and actuators, every flexible link's
// strains) with a test sine on every strain, paced at rate_hz, for any
// arm the graph names. Replace the body of take_scans() with
// your board's API; keep the rest.
//
// What the engine expects of a driver (strainflow-conformance checks it):
//  - The constructor gets the validated parameters and the robot geometry.
//    It may throw; the message reaches the user, naming this node.
//    Declare the channels you produce in outputs_ (their names are the
//    contract with the stages: docs/model.md section 2, and
//    strainflow/channels.hpp, which names them).
//  - start() opens the board; stop() closes it; start() again must work.
//  - read() appends up to `max` scans at b.n, each with a sequence number
//    (strictly increasing; leave a gap where the board lost data, and the
//    sinks will count it) and an acquisition time (CLOCK_MONOTONIC ns).
//    It must return within about timeout_ns even when the board is silent,
//    and it never allocates or throws: return fail("why") on an error.
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <vector>

namespace {

// The parameter schema: name, unit, default, range, one-line doc. The host
// validates values against it before create, and `strainflow plugins
// template` prints it.
constexpr sf_param_desc kParams[] = {
    sf::param_double("rate_hz", "Hz", "1000", 1, 1e6, "scans per second"),
    sf::param_double("amplitude", "m/m", "1e-4", 0, 1, "amplitude of the test sine on every strain channel"),
    sf::param_double("frequency", "Hz", "5", 0, 1e5, "frequency of the test sine"),
};

class TemplateDriver : public sf::Node {
 public:
  TemplateDriver(const sf::Params& p, const sf_robot& robot)
      : rate_(p.num("rate_hz")), amplitude_(p.num("amplitude")), frequency_(p.num("frequency")) {
    // The robot's own scan: t, then its joints' and actuators' channels,
    // then every flexible link's strains, as many as the arm has (none
    // on a rigid arm). Each channel's part is looked up by name, never by
    // position: arms differ in how many of each they have.
    outputs_ = sf::channels::robot_scan(robot);
    const std::vector<std::string> strains = sf::channels::all_strains(robot);
    for (const auto& c : outputs_)
      part_.push_back(c == "t"                                                        ? Part::kTime
                      : std::find(strains.begin(), strains.end(), c) != strains.end() ? Part::kStrain
                                                                                      : Part::kAtRest);
  }

  void start() override {
    // Open the board here (and throw with a clear message if it is absent).
    t0_ = sf::mono_ns();
    next_ = 0;
  }

  void stop() override {
    // Close the board here. Must return promptly.
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const int64_t now = sf::mono_ns();
    // How many scans the board has by now; if none, wait for the next one,
    // but never past the timeout.
    const uint64_t due = static_cast<uint64_t>(static_cast<double>(now - t0_) * 1e-9 * rate_) + 1;
    if (due <= next_) {
      const int64_t next_time = t0_ + static_cast<int64_t>(static_cast<double>(next_) / rate_ * 1e9);
      const int64_t until = std::min(next_time, now + timeout_ns);
      sf::sleep_until_ns(until);
      return SF_OK;
    }
    const uint64_t n = std::min<uint64_t>(due - next_, max);
    take_scans(b, static_cast<uint32_t>(n), now);
    return SF_OK;
  }

 private:
  // Your board's read goes here: one scan per row, channel k of scan i into
  // sf::column(b, out_col(k))[i], a sequence number and a timestamp.
  void take_scans(sf_block& b, uint32_t n, int64_t now) {
    for (uint32_t s = 0; s < n; ++s) {
      const uint32_t i = b.n++;
      const double t = static_cast<double>(next_) / rate_;
      const double v = amplitude_ * std::sin(2 * M_PI * frequency_ * t);
      for (size_t k = 0; k < outputs_.size(); ++k)  // joints and actuators at rest, a sine on every gage
        sf::column(b, out_col(k))[i] = part_[k] == Part::kTime ? t : part_[k] == Part::kStrain ? v : 0.0;
      b.seq[i] = next_++;
      b.t_ns[i] = now;
    }
  }

  enum class Part { kTime, kAtRest, kStrain };
  std::vector<Part> part_;  // what each of outputs_ is
  double rate_, amplitude_, frequency_;
  int64_t t0_ = 0;
  uint64_t next_ = 0;
};

}  // namespace

// One macro exports the plugin: class, kind, name (the graph's `plugin:`),
// version, role, description, parameters. The file must be sf_<name>.so,
// which strainflow_add_plugin() arranges.
STRAINFLOW_PLUGIN(TemplateDriver, SF_KIND_DRIVER, "template", "1.0", "driver",
                  "a function-generator board: the template to copy for a new driver", kParams)
