// SPDX-License-Identifier: Apache-2.0
// The template sink alone in the plugin harness (strainflow::model): a
// unit test a sink's author can copy. The scans are made up here, so the
// expected log follows from their definition, not from the sink.
#include <strainflow/channels.hpp>
#include <strainflow/testing/harness.hpp>

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: test_template_sink ROBOT.yaml PLUGIN_DIR WORK_DIR\n");
    return 2;
  }
  int passes = 0, failures = 0;
  auto check = [&](bool ok, const std::string& what) {
    std::printf("%s %s\n", ok ? "  ok  " : "  FAIL", what.c_str());
    (ok ? passes : failures) += 1;
  };
  const std::string log = std::string(argv[3]) + "/template_sink_test.csv";
  try {
    sf::testing::Harness h(argv[1], 16, {argv[2]});
    const std::vector<std::string> eecp = sf::channels::eecp_outputs();
    h.source({"t", eecp[3], eecp[4], eecp[5]});  // what the estimate's nodes would give it
    const size_t sink = h.add("template_sink", "{path: '" + log + "', limit_m: 0.001}");
    h.start();
    // Eight scans: under, under, three over (|d| = 0.002 m: 1.2 and 1.6
    // mm), under, then scan 6 comes three numbers after scan 5 (two lost).
    h.set_scans(8);
    const double over[8] = {0, 0, 1, 1, 1, 0, 0, 0};
    for (uint32_t i = 0; i < 8; ++i) {
      h.input("t")[i] = 0.001 * i;
      h.input(eecp[3])[i] = over[i] * 0.0012;
      h.input(eecp[4])[i] = over[i] * 0.0016;
      h.input(eecp[5])[i] = 0.0005 * (1 - over[i]);  // under: 0.5 mm
    }
    for (uint32_t i = 6; i < 8; ++i) h.block().seq[i] += 2;
    const uint64_t seq2 = h.block().seq[2], seq5 = h.block().seq[5];
    check(h.push() == 0, "process() takes the block");
    h.stop();
    std::ifstream f(log);
    std::stringstream text;
    text << f.rdbuf();
    const std::string want = "seq,t,deflection_m,event\n" + std::to_string(seq2) + ",0.002,0.002,over\n" +
                             std::to_string(seq5) + ",0.005,5e-04,under\n";  // std::to_chars' shortest form
    check(text.str() == want, "the log has a line where |d| crossed the limit each way:\n" + text.str());
    // Its counters, as the run's summary would show them.
    const char* names[8];
    double values[8];
    const uint32_t n = h.descriptor(sink).counters(h.instance(sink), names, values, 8);
    std::map<std::string, double> c;
    for (uint32_t k = 0; k < n && k < 8; ++k) c[names[k]] = values[k];
    check(c["scans"] == 8 && c["excursions"] == 1, "counts 8 scans and 1 excursion");
    check(c["scans_lost"] == 2, "counts the 2 scans the sequence numbers say were lost");
    check(c["max_deflection_m"] > 0.0019999 && c["max_deflection_m"] < 0.0020001, "the largest |d|, 2 mm");
  } catch (const std::exception& e) {
    check(false, e.what());
  }
  std::remove(log.c_str());
  std::printf("%d passed, %d failed\n", passes, failures);
  return failures ? 1 : 0;
}
