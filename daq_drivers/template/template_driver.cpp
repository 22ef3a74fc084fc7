// SPDX-License-Identifier: Apache-2.0
// A working driver to copy: a "function generator" board that produces the
// robot's scan channels (t, joints, actuators, strains) with a test sine on
// every strain, paced at rate_hz. Replace the body of take_scans() with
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

#include <cmath>
#include <ctime>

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
    outputs_ = sf::channels::robot_scan(robot);  // t, yaw, shoulder, elbow, act_ab, act_de, strains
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
      // outputs_ is the robot's scan: positions from strainflow/channels.hpp.
      namespace ch = sf::channels;
      sf::column(b, out_col(ch::kScanTime))[i] = t;
      for (int k = ch::kScanFirstJoint; k < ch::kScanFirstStrain; ++k)
        sf::column(b, out_col(k))[i] = 0;  // joints and actuators at rest
      const double v = amplitude_ * std::sin(2 * M_PI * frequency_ * t);
      for (size_t k = ch::kScanFirstStrain; k < outputs_.size(); ++k) sf::column(b, out_col(k))[i] = v;
      b.seq[i] = next_++;
      b.t_ns[i] = now;
    }
  }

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
