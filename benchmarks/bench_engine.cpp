// SPDX-License-Identifier: Apache-2.0
// Engine benchmark: the lock-free engine against the same engine built on a
// std::mutex + condition_variable channel, in the same process.
//
//  1. throughput: an in-memory source, four trivial stages and a null sink
//     (six nodes), scans/s; the engine's cost per scan per stage.
//  2. the same with the real stages (condition, lagrange, chain, global),
//     fed by the sim board at max rate.
//  3. latency: the real pipeline at a fixed 10 kHz input, acquisition to sink
//     p50/p99/max.
//  4. the sim board alone at max rate, its precomputed period cycled against
//     computing every scan.
//  5. the scheduler: threads: auto (linear runs fused onto few workers)
//     against per-node (a thread per node), at 10 kHz for latency and at
//     max rate for throughput; also auto with SCHED_FIFO and pinned CPUs
//     where the machine allows them, and a bare thread sleeping to the
//     same deadlines (the machine's own wake-up lateness, a floor under any
//     run's latency); auto's throughput against per-node,
//     against its first mapping never balanced (threads=2), and against
//     the x86-64 baseline's kernels.
// Medians of repeated runs; ratios lock-free / mutex. Machines are noisy:
// read the ratios, not the third digit.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "core/src/engine.hpp"
#include "core/src/machine.hpp"
#include "model/src/robot_files.hpp"

namespace {

const std::string kRobot = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/unlv_three_link_urdf.yaml";

// A graph's text on the default robot with the benchmark plugins on its path.
std::string graph_text(const std::string& body) {
  return "robot: " + kRobot + "\nplugin_path: " + STRAINFLOW_BENCH_PLUGIN_DIR + "\n" + body;
}

struct Result {
  double scans_per_s = 0;
  uint64_t p50 = 0, p99 = 0, max = 0;
};

template <class P>
Result run_once(const std::string& graph, const std::vector<std::string>& sets, double seconds) {
  sf::GraphPlan plan = sf::load_graph_text(graph, "bench.yaml", sets);
  P p(plan);
  p.start();
  const auto t0 = std::chrono::steady_clock::now();
  while (!p.finished()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    if (seconds > 0 && std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(seconds)) p.request_stop();
  }
  p.join();
  const sf::RunSnapshot s = p.snapshot();
  const sf::NodeSnapshot& sink = s.nodes.back();
  Result r;
  r.scans_per_s = sink.scans_in / s.elapsed_s;
  r.p50 = sink.lat_p50_ns;
  r.p99 = sink.lat_p99_ns;
  r.max = sink.lat_max_ns;
  if (p.outcome() == sf::Outcome::kFailed) std::fprintf(stderr, "run failed: %s\n", p.error().c_str());
  return r;
}

template <class T>
T median(std::vector<T> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Pair {
  Result lockfree, mutex;
};

// Interleaves lock-free and mutex runs so drift in machine load hits both.
Pair compare(const std::string& graph, const std::vector<std::string>& sets, double seconds, int reps) {
  std::vector<double> a, b;
  std::vector<uint64_t> a50, a99, amax, b50, b99, bmax;
  for (int i = 0; i < reps; ++i) {
    const Result x = run_once<sf::Pipeline>(graph, sets, seconds);
    const Result y = run_once<sf::MutexPipeline>(graph, sets, seconds);
    a.push_back(x.scans_per_s), a50.push_back(x.p50), a99.push_back(x.p99), amax.push_back(x.max);
    b.push_back(y.scans_per_s), b50.push_back(y.p50), b99.push_back(y.p99), bmax.push_back(y.max);
  }
  Pair p;
  p.lockfree = {median(a), median(a50), median(a99), median(amax)};
  p.mutex = {median(b), median(b50), median(b99), median(bmax)};
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  const int reps = quick ? 1 : 5;
  const long long scans = quick ? 5'000'000 : 50'000'000;
  std::printf("strainflow engine benchmark (%u hardware threads), medians of %d runs\n\n",
              std::thread::hardware_concurrency(), reps);

  const std::string trivial = graph_text(
      "block_size: 1024\nqueue: {depth: 8}\nnodes:\n  acquire: {plugin: bsource, count: " + std::to_string(scans) +
      "}\n  filter: {plugin: bpass, input: acquire}\n  shape: {plugin: bpass, input: filter}\n"
      "  rbme: {plugin: bpass, input: shape}\n  transform: {plugin: bpass, input: rbme}\n"
      "  publish: {plugin: null, input: transform}\n");
  Pair t = compare(trivial, {}, 0, reps);
  std::printf("1. six nodes, trivial stages, block 1024, in-memory source -> null\n");
  std::printf("   lock-free  %8.1f M scans/s   %6.2f ns per scan per stage\n", t.lockfree.scans_per_s / 1e6,
              1e9 / t.lockfree.scans_per_s / 6);
  std::printf("   mutex+cv   %8.1f M scans/s   %6.2f ns per scan per stage\n", t.mutex.scans_per_s / 1e6,
              1e9 / t.mutex.scans_per_s / 6);
  std::printf("   ratio lock-free/mutex: %.2f\n\n", t.lockfree.scans_per_s / t.mutex.scans_per_s);

  const std::string real = graph_text(
      "block_size: 1024\nnodes:\n  acquire: {plugin: sim, rate_hz: max, motion: sine}\n"
      "  filter: {plugin: condition, input: acquire}\n  shape: {plugin: lagrange, input: filter}\n"
      "  rbme: {plugin: chain, input: shape}\n  transform: {plugin: global, input: rbme}\n"
      "  publish: {plugin: null, input: transform}\n");
  Pair r = compare(real, {}, quick ? 1.0 : 3.0, reps);
  std::printf("2. real stages (sim at max rate -> condition -> lagrange -> chain -> global -> null)\n");
  std::printf("   lock-free  %8.2f M scans/s\n   mutex+cv   %8.2f M scans/s\n   ratio: %.2f\n\n",
              r.lockfree.scans_per_s / 1e6, r.mutex.scans_per_s / 1e6, r.lockfree.scans_per_s / r.mutex.scans_per_s);

  Pair l = compare(real, {"nodes.acquire.rate_hz=10000", "max_latency_us=1", "block_size=16"}, quick ? 1.0 : 4.0, reps);
  std::printf(
      "3. latency at 10 kHz, acquisition -> sink through the real stages (max_latency_us 1: every scan passed on at "
      "once)\n");
  std::printf("   lock-free  p50 %7.1f us  p99 %7.1f us  max %8.1f us\n", l.lockfree.p50 / 1e3, l.lockfree.p99 / 1e3,
              l.lockfree.max / 1e3);
  std::printf("   mutex+cv   p50 %7.1f us  p99 %7.1f us  max %8.1f us\n", l.mutex.p50 / 1e3, l.mutex.p99 / 1e3,
              l.mutex.max / 1e3);
  std::printf("   p99 ratio lock-free/mutex: %.2f\n", static_cast<double>(l.lockfree.p99) / l.mutex.p99);

  // 4. The sim board alone at max rate: cycling its precomputed period
  // against computing every scan (the baseline), interleaved.
  const std::string gen = graph_text(
      "block_size: 1024\nnodes:\n  acquire: {plugin: sim, rate_hz: max, motion: sine, payload: 5}\n"
      "  publish: {plugin: null, input: acquire}\n");
  std::vector<double> cycled, live;
  for (int i = 0; i < reps; ++i) {
    cycled.push_back(run_once<sf::Pipeline>(gen, {}, quick ? 1.0 : 2.0).scans_per_s);
    live.push_back(run_once<sf::Pipeline>(gen, {"nodes.acquire.precompute=false"}, quick ? 1.0 : 2.0).scans_per_s);
  }
  std::printf("\n4. sim board at max rate -> null (42 channels + 14 truth)\n");
  std::printf("   precomputed period %8.2f M scans/s\n   every scan live    %8.2f M scans/s\n   ratio: %.2f\n",
              median(cycled) / 1e6, median(live) / 1e6, median(cycled) / median(live));

  // 5. The scheduler, lock-free engine only; interleaved.
  const std::vector<std::string> at10k = {"nodes.acquire.rate_hz=10000", "max_latency_us=1", "block_size=16"};
  auto with = [](std::vector<std::string> v, std::initializer_list<const char*> more) {
    for (const char* m : more) v.emplace_back(m);
    return v;
  };
  // threads=2 is auto's mapping here (the sim; the stages and the null
  // sink fused) without the balancer: what balancing costs at 10 kHz.
  std::vector<std::vector<std::string>> lat_sets = {with(at10k, {"threads=per-node"}), with(at10k, {"threads=auto"}),
                                                    with(at10k, {"threads=2"})};
  std::vector<const char*> lat_names = {"per-node", "auto", "threads=2 (unbalanced)"};
  // Real-time settings, if this process may use them (validation refuses otherwise).
  const auto rt = with(at10k, {"threads=auto", "nodes.acquire.priority=fifo:80", "nodes.filter.priority=fifo:80",
                               "nodes.acquire.cpu=0", "nodes.filter.cpu=1", "nodes.publish.cpu=1"});
  bool rt_ok = std::thread::hardware_concurrency() > 1;
  try {
    if (rt_ok) sf::load_graph_text(real, "bench.yaml", rt);
  } catch (const std::exception& e) {
    std::printf("\n(auto with fifo:80 and pinned CPUs not run: %s)\n", e.what());
    rt_ok = false;
  }
  if (rt_ok) {
    lat_sets.push_back(rt);
    lat_names.push_back("auto, fifo:80, pinned");
  }
  // The machine alone, interleaved with the runs: a bare thread sleeping to
  // the same 10 kHz deadlines for as long as a run (its wake-up lateness is
  // a floor under any pipeline's latency here); with the pinned SCHED_FIFO
  // runs, pinned to CPU 0 at fifo:80 too.
  std::vector<std::vector<Result>> lat(lat_sets.size());
  std::vector<Result> bare, bare_rt;
  const auto probe = [&](std::vector<Result>& into, std::vector<int> cpus, int prio) {
    const sf::WakeupLateness w = sf::measure_wakeup_lateness(quick ? 1.0 : 4.0, 100'000, std::move(cpus), prio);
    Result r;
    r.p50 = w.p50_ns, r.p99 = w.p99_ns, r.max = w.max_ns;
    into.push_back(r);
  };
  for (int i = 0; i < reps; ++i) {
    for (size_t k = 0; k < lat_sets.size(); ++k)
      lat[k].push_back(run_once<sf::Pipeline>(real, lat_sets[k], quick ? 1.0 : 4.0));
    probe(bare, {}, 0);
    if (rt_ok) probe(bare_rt, {0}, 80);
  }
  std::printf("\n5. scheduler: latency at 10 kHz, acquisition -> sink, the real stages (as 3.)\n");
  // A row of medians over the runs; returns its (p99, max).
  const auto row = [](const char* name, const std::vector<Result>& v) {
    std::vector<uint64_t> a50, a99, amax;
    for (const auto& r : v) a50.push_back(r.p50), a99.push_back(r.p99), amax.push_back(r.max);
    std::printf("   %-28s p50 %7.1f us  p99 %7.1f us  max %8.1f us\n", name, median(a50) / 1e3, median(a99) / 1e3,
                median(amax) / 1e3);
    return std::pair<uint64_t, uint64_t>{median(a99), median(amax)};
  };
  std::vector<std::pair<uint64_t, uint64_t>> q(lat.size());
  for (size_t k = 0; k < lat.size(); ++k) q[k] = row(lat_names[k], lat[k]);
  std::printf("   the machine alone, a thread sleeping to the same deadlines (its wake-up lateness):\n");
  const auto floor = row("bare thread", bare);
  if (rt_ok) row("bare thread, fifo:80, cpu 0", bare_rt);
  const auto ratio = [](uint64_t a, uint64_t b) {
    return static_cast<double>(a) / static_cast<double>(std::max<uint64_t>(b, 1));
  };
  std::printf("   p99 ratio auto/per-node: %.2f; auto/bare thread: p99 %.2f, max %.2f\n", ratio(q[1].first, q[0].first),
              ratio(q[1].first, floor.first), ratio(q[1].second, floor.second));
  // Throughput: auto (balanced while it runs) against per-node, against
  // threads=2 (auto's first mapping, the sim alone and the stages fused,
  // never moved) and against auto with the x86-64 baseline's kernels
  // (STRAINFLOW_SIMD=baseline when the plugins are made).
  std::vector<double> tp_node, tp_auto, tp_fixed, tp_base;
  for (int i = 0; i < reps; ++i) {
    const double secs = quick ? 1.0 : 3.0;
    tp_node.push_back(run_once<sf::Pipeline>(real, {"threads=per-node"}, secs).scans_per_s);
    tp_auto.push_back(run_once<sf::Pipeline>(real, {"threads=auto"}, secs).scans_per_s);
    tp_fixed.push_back(run_once<sf::Pipeline>(real, {"threads=2"}, secs).scans_per_s);
    setenv("STRAINFLOW_SIMD", "baseline", 1);
    tp_base.push_back(run_once<sf::Pipeline>(real, {"threads=auto"}, secs).scans_per_s);
    unsetenv("STRAINFLOW_SIMD");
  }
  std::printf(
      "   throughput at max rate (as 2.), M scans/s: auto %.2f, per-node %.2f (auto/per-node %.2f), "
      "threads=2 unbalanced %.2f (auto/it %.2f), auto with baseline kernels %.2f (auto/it %.2f)\n",
      median(tp_auto) / 1e6, median(tp_node) / 1e6, median(tp_auto) / median(tp_node), median(tp_fixed) / 1e6,
      median(tp_auto) / median(tp_fixed), median(tp_base) / 1e6, median(tp_auto) / median(tp_base));
  return 0;
}
