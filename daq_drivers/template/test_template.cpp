// SPDX-License-Identifier: Apache-2.0
// The template driver alone in the plugin harness (strainflow::core): a
// unit test a driver's author can copy. The expected values come from the
// test signal's definition, a sine of the scan's time, not from the driver.
#include <strainflow/channels.hpp>
#include <strainflow/testing/harness.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: test_template ROBOT.yaml PLUGIN_DIR\n");
    return 2;
  }
  int passes = 0, failures = 0;
  auto check = [&](bool ok, const std::string& what) {
    std::printf("%s %s\n", ok ? "  ok  " : "  FAIL", what.c_str());
    (ok ? passes : failures) += 1;
  };
  try {
    sf::testing::Harness h(argv[1], 64, {argv[2]});
    h.add("template", "{rate_hz: 100000, amplitude: 2e-4, frequency: 50}");
    h.start();
    uint32_t got = 0;
    for (int tries = 0; tries < 100 && got == 0; ++tries) {
      if (h.read(64, 10'000'000) < 0) check(false, "read: " + h.error());
      got = h.block().n;
    }
    check(got > 0, "produces scans");
    // Every channel of the robot's scan, whichever arm it is: t, the test
    // sine on each gage of each flexible link, the rest (joints, actuators)
    // at rest.
    const std::vector<std::string> scan = sf::channels::robot_scan(h.robot());
    const std::vector<std::string> strains = sf::channels::all_strains(h.robot());
    check(h.outputs(0) == scan, "outputs the robot's scan: " + std::to_string(scan.size()) + " channels");
    double worst = 0;
    for (const auto& c : scan) {
      const bool strain = std::find(strains.begin(), strains.end(), c) != strains.end();
      for (uint32_t i = 0; i < got; ++i) {
        const double t = static_cast<double>(h.block().seq[i]) / 100000;  // scan k at k / rate_hz
        const double want = c == "t" ? t : strain ? 2e-4 * std::sin(2 * M_PI * 50 * t) : 0.0;
        worst = std::max(worst, std::abs(h.input(c)[i] - want));
      }
    }
    check(worst < 1e-15, "t, the test sine on all " + std::to_string(strains.size()) +
                             " gage channels and the joints at rest, to rounding");
    h.stop();
  } catch (const std::exception& e) {
    check(false, e.what());
  }
  std::printf("%d passed, %d failed\n", passes, failures);
  return failures ? 1 : 0;
}
