// SPDX-License-Identifier: Apache-2.0
// DDS benchmark, on loopback: scans/s that reach a subscriber in another
// process (`strainflow echo`), one sample per scan (the state topic) and
// batched (raw scan blocks), next to ddsperf's figures for samples of the
// same size measured in the same run. Medians of repeated runs.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kCli = STRAINFLOW_CLI;
const fs::path kConfigs = fs::path(STRAINFLOW_SOURCE_DIR) / "pipeline_configs";

pid_t spawn(const std::vector<std::string>& argv_s, const std::string& out) {
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* f = std::fopen(out.c_str(), "w");
    dup2(fileno(f), 1);
    dup2(fileno(f), 2);
    std::vector<char*> argv;
    for (const auto& a : argv_s) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}
void wait_for(pid_t p) {
  int st;
  waitpid(p, &st, 0);
}
std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// ddsperf pub/sub with samples of `size` bytes: samples/s at the subscriber.
double ddsperf(const std::string& size, int seconds) {
  const std::string log = "/tmp/sf_bench_ddsperf_" + std::to_string(getpid()) + ".log";
  const pid_t sub = spawn({"ddsperf", "-D", std::to_string(seconds + 2), "sub", "waitset"}, log);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const pid_t pub = spawn({"ddsperf", "-D", std::to_string(seconds), "pub", "size", size}, "/dev/null");
  wait_for(pub);
  kill(sub, SIGINT);
  wait_for(sub);
  // Lines like "... size 1024 total 1487582 lost 0 delta 254715 lost 0 rate 254.72 kS/s ..."
  std::vector<double> rates;
  std::stringstream ss(slurp(log));
  for (std::string line; std::getline(ss, line);) {
    const size_t at = line.find(" rate ");
    if (at == std::string::npos || line.find("kS/s") == std::string::npos) continue;
    rates.push_back(std::atof(line.c_str() + at + 6) * 1e3);
  }
  fs::remove(log);
  if (rates.size() > 2) rates.erase(rates.begin());  // the first second includes discovery
  return median(rates);
}

// A strainflow publisher process and `strainflow echo` in another: scans/s
// the subscriber received between its first and last sample.
double strainflow_rate(const std::string& graph, const std::string& topic, int seconds) {
  const std::string log = "/tmp/sf_bench_echo_" + std::to_string(getpid()) + ".log";
  const pid_t echo = spawn({kCli, "echo", topic, "--quiet", "--timeout", "2"}, log);
  const pid_t pub = spawn(
      {kCli, "run", graph, "--quiet", "--duration", std::to_string(seconds), "--set", "nodes.publish.wait_readers=1"},
      "/dev/null");
  wait_for(pub);
  wait_for(echo);
  const std::string e = slurp(log);
  fs::remove(log);
  unsigned long long samples = 0, scans = 0;
  double span = 0;
  const size_t base = e.find("strainflow echo: ");
  const size_t at = base == std::string::npos ? base : e.find(": ", base + 17);  // after the topic name
  if (at == std::string::npos ||
      std::sscanf(e.c_str() + at + 2, "%llu samples (%llu scans) over %lf s", &samples, &scans, &span) != 3 ||
      span <= 0) {
    std::fprintf(stderr, "bench_dds: no rate from echo: %s\n", e.c_str());
    return 0;
  }
  return scans / span;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  const int reps = quick ? 1 : 3, secs = quick ? 2 : 4;
  if (!std::getenv("CYCLONEDDS_URI"))
    setenv("CYCLONEDDS_URI", ("file://" + (kConfigs / "cyclonedds-loopback.xml").string()).c_str(), 1);
  const std::string dir = fs::temp_directory_path() / ("sf_bench_dds_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string robot = (kConfigs / "robots/unlv_three_link_urdf.yaml").string();
  const std::string state_graph = dir + "/state.yaml", raw_graph = dir + "/raw.yaml", raw1_graph = dir + "/raw1.yaml";
  std::ofstream(state_graph) << "robot: " << robot
                             << "\nblock_size: 1024\nnodes:\n  acquire: {plugin: sim, rate_hz: max}\n"
                                "  shape: {plugin: lagrange, input: acquire}\n  rbme: {plugin: chain, input: shape}\n"
                                "  transform: {plugin: global, input: rbme}\n"
                                "  publish: {plugin: dds, input: transform, topic: state, profile: reliable}\n";
  std::ofstream(raw_graph)
      << "robot: " << robot
      << "\nblock_size: 1024\nnodes:\n  acquire: {plugin: sim, rate_hz: max}\n"
         "  publish: {plugin: dds, input: acquire, topic: raw, profile: reliable, scans_per_sample: 1024}\n";
  // The same with the publisher on one thread, as ddsperf's is: on two
  // cores the subscriber process and Cyclone's own threads need the other.
  std::ofstream(raw1_graph) << "threads: 1\n" << slurp(raw_graph);
  // Serialized sizes (XCDR1): the state sample of the paper's arm (two
  // joints) is 164 bytes; a raw block of 1024 scans of 42 channels is
  // 1024 * (42 + 2) * 8 bytes plus a header.
  std::vector<double> s1, s2, s3, d1, d2;
  for (int r = 0; r < reps; ++r) {
    s1.push_back(strainflow_rate(state_graph, "state", secs));
    d1.push_back(ddsperf("164", secs));
    s2.push_back(strainflow_rate(raw_graph, "raw", secs));
    s3.push_back(strainflow_rate(raw1_graph, "raw", secs));
    d2.push_back(ddsperf("360k", secs));
  }
  fs::remove_all(dir);
  const double a = median(s1), b = median(d1), c = median(s2), c1 = median(s3), d = median(d2);
  std::printf("DDS on loopback, publisher and subscriber in separate processes, reliable, medians of %d runs\n", reps);
  std::printf("  one sample per scan (state, 164 B): strainflow %9.0f scans/s   ddsperf %9.0f samples/s   ratio %.2f\n",
              a, b, b > 0 ? a / b : 0);
  const double dscans = d * 1024;
  std::printf("  batched (raw, 1024 scans = 360 kB): ddsperf %9.0f samples/s = %9.0f scans/s\n", d, dscans);
  std::printf("    strainflow, threads: auto %9.0f scans/s   ratio %.2f\n", c, dscans > 0 ? c / dscans : 0);
  std::printf("    strainflow, threads: 1    %9.0f scans/s   ratio %.2f\n", c1, dscans > 0 ? c1 / dscans : 0);
  return 0;
}
