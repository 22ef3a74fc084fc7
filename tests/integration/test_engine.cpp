// SPDX-License-Identifier: Apache-2.0
// The engine end to end, in process, with real test plugins: lossless
// delivery, gaps told from drops, failures, prompt stop of a silent board.
// Also run under ThreadSanitizer (label tsan).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <thread>

#include <strainflow/plugin.hpp>
#include <strainflow/simd.hpp>

#include "core/src/engine.hpp"
#include "core/src/machine.hpp"
#include "core/src/reload.hpp"
#include "model/src/robot_files.hpp"
#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

class EngineTest : public sf::test::TempDirTest {
 protected:
  std::string write(const std::string& body) { return graph_text(body); }  // a graph's text
  // Runs to the end (or until `stop_after`), returns the final snapshot.
  sf::RunSnapshot run(sf::GraphPlan& plan, sf::Outcome& outcome, std::string& error,
                      std::chrono::milliseconds stop_after = std::chrono::milliseconds(0)) {
    sf::Pipeline p(plan);
    p.start();
    const auto t0 = std::chrono::steady_clock::now();
    while (!p.finished()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      if (stop_after.count() && std::chrono::steady_clock::now() - t0 > stop_after) p.request_stop();
    }
    p.join();
    outcome = p.outcome();
    error = p.error();
    return p.snapshot();
  }
  // A scan CSV of tcounter -> tgood: "seq,x,y" with seq 0, 1, ... and x =
  // seq, y = gain(seq) * seq. The rows read, and how many were not so.
  struct CounterRows {
    long long rows = 0, bad = 0;
  };
  static CounterRows read_counter_csv(const std::string& csv, const std::function<double(long long)>& gain) {
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "seq,x,y");
    CounterRows r;
    while (std::getline(in, line)) {
      long long seq;
      double x, y;
      if (std::sscanf(line.c_str(), "%lld,%lf,%lf", &seq, &x, &y) != 3 || seq != r.rows || x != seq ||
          y != gain(r.rows) * seq)
        ++r.bad;
      ++r.rows;
    }
    return r;
  }
  static const sf::NodeSnapshot& node(const sf::RunSnapshot& s, const std::string& name) {
    for (const auto& n : s.nodes)
      if (n.name == name) return n;
    throw std::runtime_error("no node " + name);
  }
};

#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
constexpr int kScans = 20000;
#else
constexpr int kScans = 300000;
#endif

TEST_F(EngineTest, EveryScanArrivesOnceInOrderThroughStagesAndFanOut) {
  const std::string csv = (dir_ / "out.csv").string();
  auto g = write("block_size: 100\nnodes:\n  src: {plugin: tcounter, count: " + std::to_string(kScans) +
                 "}\n  scale: {plugin: tgood, input: src, gain: 3}\n"
                 "  file: {plugin: csv, input: scale, format: scan, path: " +
                 csv + "}\n  other: {plugin: null, input: scale, require: y}\n  early: {plugin: null, input: src}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  sf::Outcome outcome;
  std::string error;
  const auto snap = run(plan, outcome, error);
  EXPECT_EQ(outcome, sf::Outcome::kCompleted) << error;
  for (const char* sink : {"file", "other", "early"}) {
    EXPECT_EQ(node(snap, sink).scans_in, static_cast<uint64_t>(kScans)) << sink;
    EXPECT_EQ(node(snap, sink).gap_scans, 0u);
    EXPECT_EQ(node(snap, sink).drop_seen, 0u);
  }
  const CounterRows r = read_counter_csv(csv, [](long long) { return 3.0; });
  EXPECT_EQ(r.rows, kScans);
  EXPECT_EQ(r.bad, 0);
}

TEST_F(EngineTest, SinkTellsDriverGapsFromOurDrops) {
  // The board loses every 10th sequence number; the slow sink's edge drops.
  const int count = 9000;
  auto g = write("block_size: 30\nnodes:\n  src: {plugin: tcounter, count: " + std::to_string(count) +
                 ", skip_every: 10}\n  slow: {plugin: tslow, input: src, sleep_us: 300}\n"
                 "  fast: {plugin: null, input: src}\nedges:\n  src->slow: {policy: drop, depth: 2}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  sf::Outcome outcome;
  std::string error;
  const auto snap = run(plan, outcome, error);
  ASSERT_EQ(outcome, sf::Outcome::kCompleted) << error;
  // 9000 scans emitted, with sequence numbers 0..9999 minus every 10th:
  // the board lost 1000 (the last one, 9999, comes after the final scan).
  const uint64_t lost = count / 9 - 1;
  const auto& slow = node(snap, "slow");
  const auto& fast = node(snap, "fast");
  EXPECT_EQ(fast.gap_scans, lost);
  EXPECT_EQ(fast.drop_seen, 0u);
  EXPECT_EQ(fast.scans_in, static_cast<uint64_t>(count));
  EXPECT_GT(slow.dropped_scans, 0u) << "the slow edge should have dropped";
  EXPECT_EQ(slow.scans_in + slow.dropped_scans, static_cast<uint64_t>(count));
  // What the slow sink sees missing splits exactly into board gaps and drops
  // (drops before its first block or after its last are not in a gap it sees).
  EXPECT_LE(slow.drop_seen, slow.dropped_scans);
  EXPECT_LE(slow.gap_scans, lost);
  EXPECT_GT(slow.gap_scans, 0u);
}

TEST_F(EngineTest, FailingStageStopsPipelineNamingNodeAndCause) {
  auto g = write(
      "block_size: 10\nnodes:\n  src: {plugin: tcounter, count: 100000000}\n"
      "  bad: {plugin: tgood, input: src, fail_after: 3}\n  out: {plugin: null, input: bad}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  sf::Outcome outcome;
  std::string error;
  run(plan, outcome, error);
  EXPECT_EQ(outcome, sf::Outcome::kFailed);
  EXPECT_NE(error.find("node 'bad' (plugin tgood)"), std::string::npos) << error;
  EXPECT_NE(error.find("failing on purpose after 3 blocks"), std::string::npos) << error;
}

// The scheduler (graph_schedule.cpp): the same graph under every mapping.
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST_F(EngineTest, FusedAndPerNodeMappingsWriteTheSameBytes) {
  // Two stages, a fan-out to a csv and to a third stage with its own csv.
  std::map<std::string, std::string> files;
  // (s2 feeds two consumers: at least 3 workers; auto makes 5.)
  for (const char* threads : {"per-node", "auto", "3", "4"}) {
    const std::string a = (dir_ / (std::string("a-") + threads + ".csv")).string();
    const std::string b = (dir_ / (std::string("b-") + threads + ".csv")).string();
    auto g = write(std::string("threads: ") + threads +
                   "\nblock_size: 64\nnodes:\n  src: {plugin: tcounter, count: " + std::to_string(kScans / 4) +
                   ", skip_every: 7}\n  s1: {plugin: tgood, input: src, gain: 3}\n"
                   "  s2: {plugin: tgood, input: s1, gain: 0.5, out: z}\n"
                   "  fa: {plugin: csv, input: s2, format: scan, path: " +
                   a +
                   "}\n"
                   "  s3: {plugin: tgood, input: s2, gain: 2, out: w, decimate: 3}\n"
                   "  fb: {plugin: csv, input: s3, format: scan, path: " +
                   b + "}\n");
    sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
    sf::Outcome outcome;
    std::string error;
    const auto snap = run(plan, outcome, error);
    ASSERT_EQ(outcome, sf::Outcome::kCompleted) << threads << ": " << error;
    files[std::string("a ") + threads] = slurp(a);
    files[std::string("b ") + threads] = slurp(b);
    // Statistics stay per node whatever the mapping.
    EXPECT_EQ(node(snap, "s2").scans_in, static_cast<uint64_t>(kScans / 4)) << threads;
    EXPECT_GT(node(snap, "fa").gap_scans, 0u) << threads;  // the board skips every 7th
    EXPECT_GT(node(snap, "s1").lat_count, 0u) << threads;
  }
  EXPECT_GT(files["a per-node"].size(), 1000u);
  for (const char* t : {"auto", "3", "4"}) {
    EXPECT_EQ(files[std::string("a ") + t], files["a per-node"]) << t;
    EXPECT_EQ(files[std::string("b ") + t], files["b per-node"]) << t;
  }
}

// The block kernels built for AVX2 and AVX-512F (strainflow/simd.hpp) do
// the baseline's arithmetic in wider registers: the whole chain of real
// stages writes the same bytes under each this CPU has. Bridge ratios with
// noise and both filters feed condition; lagrange, chain (exact) and
// global follow.
TEST_F(EngineTest, WideKernelsWriteTheBaselinesBytes) {
  std::vector<std::string> levels = {"baseline"};
#ifdef SF_SIMD_X86
  if (__builtin_cpu_supports("avx2")) levels.push_back("avx2");
  if (__builtin_cpu_supports("avx512f")) levels.push_back("native");
#endif
  if (levels.size() == 1) GTEST_SKIP() << "this CPU (or build) has only the baseline kernels";
  for (const std::string variant : {"exact", "superposition"}) {
    std::map<std::string, std::string> bytes;
    for (const std::string& level : levels) {
      setenv("STRAINFLOW_SIMD", level.c_str(), 1);
      const std::string csv = (dir_ / (level + "_" + variant + ".csv")).string();
      auto g = write(
          "threads: auto\nblock_size: 100\nnodes:\n"
          "  src: {plugin: sim, rate_hz: max, motion: sine, frequency: 3, output: bridge, noise: 2e-6, payload: 4, "
          "yaw: 0.7}\n"
          "  cond: {plugin: condition, input: src, sample_rate_hz: 10000, lowpass_hz: 800, notch_hz: 60}\n"
          "  shape: {plugin: lagrange, input: cond}\n  rbme: {plugin: chain, input: shape, variant: " +
          variant +
          "}\n"
          "  glob: {plugin: global, input: rbme}\n"
          "  f: {plugin: csv, input: glob, format: scan, path: " +
          csv + "}\n");
      sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
      sf::Pipeline p(plan, sf::RunLimits{3000});
      p.start();
      p.join();
      ASSERT_EQ(p.outcome(), sf::Outcome::kCompleted) << level << ": " << p.error();
      bytes[level] = slurp(csv);
    }
    unsetenv("STRAINFLOW_SIMD");
    EXPECT_GT(bytes["baseline"].size(), 100000u);
    for (const std::string& level : levels)
      EXPECT_TRUE(bytes[level] == bytes["baseline"])
          << "the " << level << " kernels changed a result (" << variant << ")";
  }
}

TEST_F(EngineTest, MappingsFuseLinearRunsAndKeepQueuesWhereTheyMust) {
  const std::string csv = (dir_ / "m.csv").string();
  const std::string body =
      "block_size: 64\nnodes:\n  src: {plugin: tcounter, count: 1000}\n"
      "  s1: {plugin: tgood, input: src}\n  s2: {plugin: tgood, input: s1, out: z}\n"
      "  s3: {plugin: tgood, input: s2, out: w}\n  n1: {plugin: null, input: s3}\n"
      "  f: {plugin: csv, input: s3, format: scan, path: " +
      csv + "}\n";
  const auto workers = [&](const std::string& extra) {
    sf::GraphPlan plan = sf::load_graph_text(write(extra + body), "engine.yaml");
    std::string o;
    for (const auto& n : plan.nodes) o += n.name + ":" + std::to_string(n.worker) + (n.fused ? "f " : " ");
    return o;
  };
  // auto: the driver alone; s1..s3 fused; s3 has two consumers, so n1 and
  // f get queues (and the csv, an "io" node, would anyway).
  EXPECT_EQ(workers("threads: auto\n"), "src:0 s1:1 s2:1f s3:1f n1:2 f:3 ");
  EXPECT_EQ(workers("threads: per-node\n"), "src:0 s1:1 s2:2 s3:3 n1:4 f:5 ");
  // N: the mandatory heads (src, n1, f), then the longest run split at the driver.
  EXPECT_EQ(workers("threads: 3\n"), "src:0 s1:0f s2:0f s3:0f n1:1 f:2 ");
  EXPECT_EQ(workers("threads: 4\n"), "src:0 s1:1 s2:1f s3:1f n1:2 f:3 ");
  // An explicit edge: a queue and a thread of its own.
  EXPECT_EQ(workers("threads: auto\nedges:\n  s1->s2: {thread: new}\n"), "src:0 s1:1 s2:2 s3:2f n1:3 f:4 ");
  // auto balances the run behind the driver (s1..s3: s3 feeds two heads)
  // while it runs; nothing else is balanced: not N, not per-node, not a
  // run of one node, not a pinned one.
  const auto balanced = [&](const std::string& extra) {
    return sf::load_graph_text(write(extra + body), "engine.yaml").balance_run;
  };
  EXPECT_EQ(balanced("threads: auto\n"), (std::vector<int>{1, 2, 3}));
  EXPECT_TRUE(balanced("threads: 4\n").empty());
  EXPECT_TRUE(balanced("threads: per-node\n").empty());
  EXPECT_TRUE(balanced("threads: auto\nedges:\n  s1->s2: {thread: new}\n").empty());
  EXPECT_TRUE(
      sf::load_graph_text(write("threads: auto\n" + body), "engine.yaml", {"nodes.s2.cpu=[0]"}).balance_run.empty());
  try {
    workers("threads: 2\n");
    ADD_FAILURE() << "threads: 2 accepted for a graph that needs 3";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("needs at least 3 threads"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("n1: its input has several consumers"), std::string::npos) << e.what();
  }
  for (const char* bad : {"threads: 0\n", "threads: fast\n", "threads: 1000\n"}) {
    try {
      workers(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("threads: expected auto, per-node or a number"), std::string::npos)
          << e.what();
    }
  }
  try {
    workers("threads: auto\nedges:\n  s1->s2: {thread: old}\n");
    ADD_FAILURE() << "thread: old accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("edges.s1->s2.thread"), std::string::npos) << e.what();
  }
}

// threads: auto moves the cut between the driver's worker and the run
// behind it by the costs it measures. The stages spin on the clock for the
// time per scan the graph gives them, so the right mapping is known from
// the costs alone (the engine's rule: move one node when the slower side
// would get at least 5% faster). Every scan still arrives once, in order,
// with its values.
class BalanceTest : public EngineTest {
 protected:
  // src -> s1 -> s2 -> s3 -> csv (an "io" sink: a worker of its own). Rows
  // seq,x,y,z,w with x = seq, y = 3x, z = x/2, w = 2x.
  sf::RunSnapshot run_costs(const std::string& w1, const std::string& w2, const std::string& w3, long long scans,
                            int phase_blocks, const std::string& csv,
                            std::chrono::milliseconds stop_after = std::chrono::milliseconds(0),
                            const std::string& s1_more = "") {
    auto g = write("threads: auto\nblock_size: 64\nnodes:\n  src: {plugin: tcounter, count: " + std::to_string(scans) +
                   "}\n  s1: {plugin: tgood, input: src, gain: 3" + s1_more + ", work_ns: " + w1 +
                   "}\n  s2: {plugin: tgood, input: s1, gain: 0.5, out: z, work_ns: " + w2 +
                   "}\n  s3: {plugin: tgood, input: s2, gain: 2, out: w, work_ns: " + w3 +
                   ", phase_blocks: " + std::to_string(phase_blocks) +
                   "}\n  f: {plugin: csv, input: s3, format: scan, path: " + csv + "}\n");
    sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
    EXPECT_EQ(plan.balance_run, (std::vector<int>{1, 2, 3}));
    sf::Outcome outcome;
    std::string error;
    const auto snap = run(plan, outcome, error, stop_after);
    EXPECT_EQ(outcome, stop_after.count() ? sf::Outcome::kStopped : sf::Outcome::kCompleted) << error;
    return snap;
  }
  static void expect_every_scan(const std::string& csv, long long scans) {
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    ASSERT_EQ(line, "seq,x,y,z,w");
    long long rows = 0, bad = 0;
    while (std::getline(in, line)) {
      long long seq;
      double x, y, z, w;
      if (std::sscanf(line.c_str(), "%lld,%lf,%lf,%lf,%lf", &seq, &x, &y, &z, &w) != 5 || seq != rows || x != seq ||
          y != 3.0 * seq || z != 0.5 * seq || w != 2.0 * seq)
        ++bad;
      ++rows;
    }
    EXPECT_EQ(rows, scans);
    EXPECT_EQ(bad, 0);
  }
  static std::string mapping(const sf::RunSnapshot& s) {
    std::string o;
    for (const auto& n : s.nodes) o += n.name + ":" + std::to_string(n.worker) + (n.fused ? "f " : " ");
    return o;
  }
};

TEST_F(BalanceTest, TheCutMovesToTheCheaperSideAndNoScanIsLost) {
  // 2 us a scan in each stage: all three on one worker cost 6 us; s1 on the
  // driver's gives 2 against 4 (a move); s2 too would give 4 against 2 (no
  // gain), so it stops there.
  const std::string csv = (dir_ / "pull.csv").string();
  const auto snap = run_costs("[2000]", "[2000]", "[2000]", 60000, 1, csv);
  EXPECT_EQ(snap.balance_moves, 1);
  EXPECT_EQ(mapping(snap), "src:0 s1:0f s2:1 s3:1f f:2 ");
  EXPECT_NE(format_workers(snap).find("worker 0: src -> s1 "), std::string::npos) << format_workers(snap);
  expect_every_scan(csv, 60000);
}

TEST_F(BalanceTest, AStopAfterAMoveDrainsEveryScan) {
  const std::string csv = (dir_ / "stop.csv").string();
  const auto snap = run_costs("[2000]", "[2000]", "[2000]", 100000000, 1, csv, std::chrono::milliseconds(400));
  // At least the one move the costs call for (how many is the previous
  // test's point; on a loaded machine under ASan a second, measured on
  // noisier windows, was seen once): then the stop must drain every scan.
  EXPECT_GE(snap.balance_moves, 1);
  const uint64_t produced = node(snap, "src").scans_out;
  EXPECT_EQ(node(snap, "f").scans_in, produced);
  expect_every_scan(csv, static_cast<long long>(produced));
}

TEST_F(BalanceTest, AMoveThatDoesNotPayIsUndone) {
  // The costs say s1 should move (2 against 4 us, from 6), but s1 costs 6
  // us more on any thread but its first: the slower side costs more (8
  // against 4) than before (6), so the move is undone, and not tried again
  // within the run: windows are at least 50 ms, the undo comes at the 4th
  // at the earliest (the move, two to settle, one measured) and a retry 20
  // windows after it, so not before 1.2 s; the run's 1.1 s leaves a loaded
  // machine (a sanitizer build beside another test) time for the first move.
  const std::string csv = (dir_ / "undo.csv").string();
  const auto snap = run_costs("[2000]", "[2000]", "[2000]", 100000000, 1, csv, std::chrono::milliseconds(1100),
                              ", elsewhere_ns: 6000");
  EXPECT_EQ(snap.balance_moves, 2);
  EXPECT_EQ(snap.balance_undone, 1);
  EXPECT_EQ(mapping(snap), "src:0 s1:1 s2:1f s3:1f f:2 ");
  EXPECT_NE(format_workers(snap).find("1 of them back after a move that did not pay"), std::string::npos)
      << format_workers(snap);
  expect_every_scan(csv, static_cast<long long>(node(snap, "src").scans_out));
}

TEST_F(BalanceTest, APacedBoardKeepsItsWorkerToItself) {
  // The real stages behind the sim at 20 kHz: far from saturated, the
  // driver waits for its next scans; nothing moves.
  auto g = write(
      "block_size: 16\nnodes:\n  acquire: {plugin: sim, rate_hz: 20000, motion: sine}\n"
      "  filter: {plugin: condition, input: acquire}\n  shape: {plugin: lagrange, input: filter}\n"
      "  rbme: {plugin: chain, input: shape}\n  transform: {plugin: global, input: rbme}\n"
      "  sink: {plugin: null, input: transform}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  ASSERT_EQ(plan.balance_run.size(), 5u);
  sf::Outcome outcome;
  std::string error;
  const auto snap = run(plan, outcome, error, std::chrono::milliseconds(400));
  EXPECT_EQ(outcome, sf::Outcome::kStopped) << error;
  EXPECT_EQ(snap.balance_moves, 0);
  EXPECT_EQ(mapping(snap), "acquire:0 filter:1 shape:1f rbme:1f transform:1f sink:1f ");
  EXPECT_GT(node(snap, "sink").scans_in, 4000u);
}

TEST_F(BalanceTest, TheCutFollowsCostsThatChangeBothWays) {
  // s3 costs 1, then 10, then 1 us a scan (phases of 1000 blocks); s1 and s2
  // 5 us. Phase 1: s1 moves to the driver's worker (5 against 6). Phase 2:
  // s2 follows (10 against 10, from 5 against 15). Phase 3: s2 goes back
  // (5 against 6, from 10 against 1): three moves, the last one back.
  const std::string csv = (dir_ / "both.csv").string();
  const auto snap = run_costs("[5000]", "[5000]", "[1000, 10000, 1000]", 3 * 1000 * 64, 1000, csv);
  EXPECT_EQ(snap.balance_moves, 3);
  EXPECT_EQ(mapping(snap), "src:0 s1:0f s2:1 s3:1f f:2 ");
  expect_every_scan(csv, 3 * 1000 * 64);
}

TEST_F(EngineTest, RealTimeSettingsAreCheckedAndConflictsRefused) {
  const std::string body =
      "threads: auto\nblock_size: 64\nnodes:\n  src: {plugin: tcounter, count: 1000}\n"
      "  s1: {plugin: tgood, input: src}\n  s2: {plugin: tgood, input: s1, out: z}\n"
      "  n1: {plugin: null, input: s2}\n";
  const auto refused = [&](const std::string& sets, const std::string& want) {
    try {
      sf::load_graph_text(write(body), "engine.yaml", {sets});
      ADD_FAILURE() << sets << " accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << sets << ": " << e.what();
    }
  };
  refused("nodes.s1.cpu=[100000]", "nodes.s1.cpu: CPU 100000 is not one this process may run on");
  refused("nodes.s1.cpu=[-1]", "nodes.s1.cpu");
  refused("nodes.s1.priority=rr:5", "nodes.s1.priority: expected fifo:N");
  refused("nodes.s1.priority=fifo:1000", "nodes.s1.priority: expected fifo:N");
  // s1 and s2 share a worker: different CPUs for them cannot both hold.
  try {
    sf::load_graph_text(write(body), "engine.yaml", {"nodes.s1.cpu=[0]", "nodes.s2.cpu=[0, 1]"});
    if (std::thread::hardware_concurrency() > 1) ADD_FAILURE() << "two CPU sets on one worker accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("nodes.s2.cpu: differs from nodes.s1.cpu"), std::string::npos) << e.what();
  }
  // Pinned where the machine allows: the run completes on its CPU.
  sf::GraphPlan plan = sf::load_graph_text(write(body), "engine.yaml", {"nodes.s1.cpu=[0]"});
  ASSERT_EQ(plan.workers[1].cpus, std::vector<int>{0});
  sf::Outcome outcome;
  std::string error;
  const auto snap = run(plan, outcome, error);
  EXPECT_EQ(outcome, sf::Outcome::kCompleted) << error;
  EXPECT_EQ(node(snap, "n1").scans_in, 1000u);
}

// The probe doctor and bench_engine share: it sleeps to every deadline (so
// it takes at least samples x period), its quantiles are in order, and a
// setting the system refuses is said, the measurement made without it.
TEST(WakeupLateness, SleepsToEachDeadlineAndSaysWhatWasRefused) {
  const int64_t t0 = sf::mono_ns();
  const sf::WakeupLateness l = sf::measure_wakeup_lateness(0.1, 1'000'000);
  const int64_t took = sf::mono_ns() - t0;
  EXPECT_EQ(l.samples, 100u);
  EXPECT_GE(took, 100'000'000);
  EXPECT_TRUE(l.p50_ns <= l.p99_ns && l.p99_ns <= l.max_ns) << l.p50_ns << " " << l.p99_ns << " " << l.max_ns;
  EXPECT_EQ(l.refused, "");
  const sf::WakeupLateness r = sf::measure_wakeup_lateness(0.01, 1'000'000, {1000});
  EXPECT_EQ(r.refused.rfind("cpu: pthread_setaffinity_np: ", 0), 0u) << r.refused;
  EXPECT_EQ(r.samples, 10u);
  EXPECT_EQ(sf::measure_wakeup_lateness(0.01, 0).samples, 0u);
}

TEST_F(EngineTest, AFusedStageThatFailsNamesItselfAndTheRunStops) {
  for (const char* threads : {"auto", "1"}) {
    auto g = write(std::string("threads: ") + threads +
                   "\nblock_size: 10\nnodes:\n  src: {plugin: tcounter, count: 100000000}\n"
                   "  ok: {plugin: tgood, input: src}\n  bad: {plugin: tgood, input: ok, fail_after: 3, out: z}\n"
                   "  out: {plugin: null, input: bad}\n");
    sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
    ASSERT_TRUE(plan.nodes[plan.index_of("bad")].fused) << threads;
    sf::Outcome outcome;
    std::string error;
    const auto snap = run(plan, outcome, error);
    EXPECT_EQ(outcome, sf::Outcome::kFailed) << threads;
    EXPECT_NE(error.find("node 'bad' (plugin tgood)"), std::string::npos) << error;
    EXPECT_NE(error.find("failing on purpose after 3 blocks"), std::string::npos) << error;
    EXPECT_EQ(node(snap, "out").scans_in, 30u) << threads;  // what passed before the failure, no more
  }
}

TEST_F(EngineTest, StopDrainsEveryScanOnFusedWorkers) {
  const std::string csv = (dir_ / "drain.csv").string();
  auto g = write(
      "threads: auto\nblock_size: 50\nnodes:\n  src: {plugin: tcounter, count: 100000000}\n"
      "  s1: {plugin: tgood, input: src, gain: 2}\n  s2: {plugin: tgood, input: s1, out: z}\n"
      "  f: {plugin: csv, input: s2, format: scan, path: " +
      csv + "}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  sf::Outcome outcome;
  std::string error;
  const auto snap = run(plan, outcome, error, std::chrono::milliseconds(200));
  EXPECT_EQ(outcome, sf::Outcome::kStopped) << error;
  const uint64_t produced = node(snap, "src").scans_out;
  EXPECT_GT(produced, 0u);
  EXPECT_EQ(node(snap, "s2").scans_out, produced);
  EXPECT_EQ(node(snap, "f").scans_in, produced);
  std::ifstream in(csv);
  std::string line;
  uint64_t rows = 0;
  for (std::getline(in, line); std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, produced) << "every scan the driver produced is in the file";
}

TEST_F(EngineTest, SilentBoardStopsPromptly) {
  auto g = write("nodes:\n  src: {plugin: tcounter, silent: true}\n  out: {plugin: null, input: src}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  sf::Pipeline p(plan);
  p.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto t0 = std::chrono::steady_clock::now();
  p.request_stop();
  p.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(500));
  EXPECT_EQ(p.outcome(), sf::Outcome::kStopped);
}

TEST_F(EngineTest, PartialBlocksFlushAfterMaxLatency) {
  // A 100 Hz-like trickle into 1024-scan blocks: scans still arrive within
  // about max_latency, not when a block fills.
  auto g = write(
      "block_size: 1024\nmax_latency_us: 5000\nnodes:\n  src: {plugin: sim, rate_hz: 200}\n"
      "  out: {plugin: null, input: src}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  sf::Outcome outcome;
  std::string error;
  const auto snap = run(plan, outcome, error, std::chrono::milliseconds(400));
  const auto& out = node(snap, "out");
  EXPECT_GT(out.scans_in, 40u);
  EXPECT_GT(out.blocks, 20u) << "blocks should be flushed part-full";
  EXPECT_LT(out.lat_p50_ns, 50'000'000u);
}

// Sequence numbers and one column of a scan CSV the csv sink wrote.
static std::vector<std::pair<long long, double>> read_seq_col(const std::string& path, const std::string& col) {
  const sf::test::Table t = sf::test::read_table(path);
  std::vector<std::pair<long long, double>> out;
  for (size_t r = 0; r < t.rows.size(); ++r) out.emplace_back(static_cast<long long>(t.at(r, "seq")), t.at(r, col));
  return out;
}

TEST_F(EngineTest, DecimatingStagesKeepOneScanInNWithoutShorteningSharedBlocks) {
  // src fans out to a full-rate sink and to a stage keeping 1 in 4, which
  // feeds a sink and a second stage keeping 1 in 3 (1 in 12 overall).
  // Blocks of 100 are not multiples of 4 or 12: the grid spans blocks.
  const std::string d4 = (dir_ / "d4.csv").string(), d12 = (dir_ / "d12.csv").string();
  auto g = write("block_size: 100\nnodes:\n  src: {plugin: tcounter, count: " + std::to_string(kScans) +
                 "}\n  full: {plugin: null, input: src}\n"
                 "  by4: {plugin: tgood, input: src, gain: 3, decimate: 4}\n"
                 "  f4: {plugin: csv, input: by4, format: scan, path: " +
                 d4 +
                 "}\n"
                 "  by12: {plugin: tgood, input: by4, gain: 5, decimate: 3, out: z}\n"
                 "  f12: {plugin: csv, input: by12, format: scan, path: " +
                 d12 + "}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  sf::Outcome outcome;
  std::string error;
  const auto snap = run(plan, outcome, error);
  ASSERT_EQ(outcome, sf::Outcome::kCompleted) << error;
  const uint64_t n4 = (kScans + 3) / 4, n12 = (kScans + 11) / 12;
  EXPECT_EQ(node(snap, "full").scans_in, static_cast<uint64_t>(kScans));
  EXPECT_EQ(node(snap, "by4").scans_out, n4);
  EXPECT_EQ(node(snap, "f4").scans_in, n4);
  EXPECT_EQ(node(snap, "f12").scans_in, n12);
  for (const char* sink : {"full", "f4", "f12"}) {
    EXPECT_EQ(node(snap, sink).gap_scans, 0u) << sink;
    EXPECT_EQ(node(snap, sink).drop_seen, 0u) << sink;
    EXPECT_EQ(node(snap, sink).disorder, 0u) << sink;
  }
  const auto r4 = read_seq_col(d4, "y");
  ASSERT_EQ(r4.size(), n4);
  long long bad = 0;
  for (size_t k = 0; k < r4.size(); ++k)
    if (r4[k].first != static_cast<long long>(4 * k) || r4[k].second != 3.0 * static_cast<double>(4 * k)) ++bad;
  EXPECT_EQ(bad, 0);
  const auto r12 = read_seq_col(d12, "z");
  ASSERT_EQ(r12.size(), n12);
  for (size_t k = 0; k < r12.size(); ++k)
    if (r12[k].first != static_cast<long long>(12 * k) || r12[k].second != 5.0 * static_cast<double>(12 * k)) ++bad;
  EXPECT_EQ(bad, 0);
}

TEST_F(EngineTest, DecimationKeepsBoardTimeGridAcrossBoardGaps) {
  // The board loses every 5th sequence number (4, 9, 14, ...); one in five
  // of those (4, 24, 44, ...) is on the grid of 4. The grid stays anchored
  // at the board's sequence numbers; the sink counts the board's lost scans
  // as gaps and sees no drop.
  const int count = 40000;
  const std::string d4 = (dir_ / "d4.csv").string();
  auto g = write("block_size: 64\nnodes:\n  src: {plugin: tcounter, count: " + std::to_string(count) +
                 ", skip_every: 5}\n  by4: {plugin: tgood, input: src, decimate: 4}\n"
                 "  f4: {plugin: csv, input: by4, format: scan, path: " +
                 d4 + "}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  sf::Outcome outcome;
  std::string error;
  const auto snap = run(plan, outcome, error);
  ASSERT_EQ(outcome, sf::Outcome::kCompleted) << error;
  // 40000 scans carry sequence numbers 0..49999 without those = 4 mod 5;
  // the last (49999 = 4 mod 5) is never sent: 9999 lost before the end.
  const auto rows = read_seq_col(d4, "y");
  uint64_t expect = 0;
  for (long long s = 0; s < 50000; s += 4)
    if (s % 5 != 4) ++expect;
  EXPECT_EQ(rows.size(), expect);
  long long bad = 0;
  for (const auto& r : rows)
    if (r.first % 4 != 0 || r.first % 5 == 4 || r.second != 2.0 * static_cast<double>(r.first)) ++bad;
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(node(snap, "f4").gap_scans, 9999u);
  EXPECT_EQ(node(snap, "f4").drop_seen, 0u);
}

}  // namespace

namespace {

// ABI 1.4: what a sink reads through binding.host, from another thread
// while the run is on and after it ended, against the pipeline's own figures.
TEST_F(EngineTest, HostStatsThroughTheBindingMatchTheRunAndStayAfterIt) {
  auto g = write(
      "block_size: 64\nnodes:\n  src: {plugin: tcounter, count: 20000}\n"
      "  scale: {plugin: tgood, input: src, gain: 3}\n  out: {plugin: null, input: scale}\n");
  sf::GraphPlan plan = sf::load_graph_text(g, "engine.yaml");
  const sf_binding& b = plan.nodes.back().binding;
  ASSERT_NE(b.host, nullptr);
  EXPECT_EQ(b.host, plan.host->host());
  sf_run_stats run{};
  std::vector<sf_node_stats> nodes;
  ASSERT_TRUE(sf::run_stats(b, run, nodes));
  EXPECT_EQ(run.state, SF_RUN_IDLE);
  EXPECT_TRUE(nodes.empty());
  sf::RunSnapshot final_snap;
  {
    sf::Pipeline p(plan);
    // A reader on its own thread, as a sink's server would be (TSan watches
    // it), reading before the run starts and all through it: the fused run
    // of 20000 scans can be over before a thread started after it is.
    std::atomic<bool> done{false};
    std::atomic<int> reads{0};
    std::thread reader([&] {
      sf_run_stats r{};
      std::vector<sf_node_stats> ns;
      while (!done.load()) {
        sf::run_stats(b, r, ns);
        if (r.state == SF_RUN_ACTIVE) {
          EXPECT_EQ(ns.size(), 3u);
        }
        reads++;
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    });
    while (reads.load() == 0) std::this_thread::sleep_for(std::chrono::microseconds(100));
    const int before = reads.load();
    p.start();
    while (!p.finished()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    p.join();
    // A whole read or more after the start (a loaded machine may not run
    // the reader for a while: wait for it, within a bound, not a fixed time).
    for (int k = 0; k < 5000 && reads.load() < before + 2; ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    done = true;
    reader.join();
    EXPECT_GT(reads.load(), before);
    final_snap = p.snapshot();
  }
  // The pipeline is gone; its final figures stay.
  ASSERT_TRUE(sf::run_stats(b, run, nodes));
  EXPECT_EQ(run.state, SF_RUN_ENDED);
  ASSERT_EQ(nodes.size(), 3u);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const sf::NodeSnapshot& n = final_snap.nodes[i];
    EXPECT_STREQ(nodes[i].name, n.name.c_str());
    EXPECT_STREQ(nodes[i].plugin, n.plugin.c_str());
    EXPECT_EQ(nodes[i].scans_in, n.scans_in);
    EXPECT_EQ(nodes[i].scans_out, n.scans_out);
    EXPECT_EQ(nodes[i].lat_count, n.lat_count);
    EXPECT_EQ(nodes[i].lat_below[SF_LAT_BUCKETS - 1], n.lat_count);  // 8.6 s covers every latency here
  }
  EXPECT_EQ(nodes[0].scans_out, 20000u);
  EXPECT_EQ(nodes[2].scans_in, 20000u);
}

// The Prometheus buckets: counts below each power of two, against counting
// the recorded values one by one.
// A reload: the driver and the sink carried over running, the stage between
// them new; every scan once in the one file, the new gain from where the
// new stage took over (also under ThreadSanitizer: the carry flags are set
// while the old run's threads are going).
TEST_F(EngineTest, ReloadCarriesRunningNodesAndLosesNoScan) {
  const std::string csv = (dir_ / "reload.csv").string();
  const auto graph = [&](int gain) {
    return write(
        "block_size: 64\nnodes:\n  src: {plugin: tcounter, count: 100000000}\n"
        "  scale: {plugin: tgood, input: src, gain: " +
        std::to_string(gain) +
        "}\n"
        "  file: {plugin: csv, input: scale, format: scan, path: " +
        csv + "}\n");
  };
  sf::GraphPlan a = sf::load_graph_text(graph(3), "engine.yaml");
  auto p1 = std::make_unique<sf::Pipeline>(a);
  p1->start();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  sf::GraphPlan b = sf::load_graph_text(graph(5), "engine.yaml");
  sf::Carry carry = sf::mark_carry(a, b);
  EXPECT_TRUE(carry.same_driver);
  p1->request_stop();
  p1->join();
  ASSERT_EQ(p1->outcome(), sf::Outcome::kStopped) << p1->error();
  const int64_t last = p1->last_seq();
  ASSERT_GT(last, 0);
  p1.reset();
  sf::carry_instances(a, b, carry);
  EXPECT_EQ(carry.names(), "src, file");
  sf::RunLimits limits;
  limits.continue_after_seq = last;
  auto p2 = std::make_unique<sf::Pipeline>(b, limits);
  p2->start();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  p2->request_stop();
  p2->join();
  ASSERT_EQ(p2->outcome(), sf::Outcome::kStopped) << p2->error();
  const int64_t end = p2->last_seq();
  EXPECT_GT(end, last);
  p2.reset();
  b.nodes.clear();  // the carried instances go first: they point into a's columns
  const CounterRows r = read_counter_csv(csv, [last](long long seq) { return seq <= last ? 3.0 : 5.0; });
  EXPECT_EQ(r.rows, end + 1);
  EXPECT_EQ(r.bad, 0);
}

TEST(LatencyHistogram, CountsBelowPowersOfTwoAreExact) {
  sf::LatencyHistogram h;
  std::vector<uint64_t> values;
  uint64_t x = 88172645463325252ull;
  for (int i = 0; i < 20000; ++i) {
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    const uint64_t v = (x % 40) < 4 ? (uint64_t{1} << (x % 34)) - (x % 2) : x % (uint64_t{1} << (x % 34));
    values.push_back(v);
    h.record(static_cast<int64_t>(v));
  }
  uint64_t below[24];
  h.below_pow2(10, below, 24);
  uint64_t sum = 0;
  for (uint64_t v : values) sum += v;
  EXPECT_EQ(h.sum(), sum);
  for (int k = 0; k < 24; ++k) {
    const uint64_t edge = uint64_t{1} << (10 + k);
    const auto want =
        static_cast<uint64_t>(std::count_if(values.begin(), values.end(), [&](uint64_t v) { return v < edge; }));
    EXPECT_EQ(below[k], want) << "below 2^" << 10 + k;
  }
}

}  // namespace
