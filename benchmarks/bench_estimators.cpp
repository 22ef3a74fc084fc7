// SPDX-License-Identifier: Apache-2.0
// Estimator benchmark (Google Benchmark): lagrange + chain on one core, as
// the plugins run them (whole blocks, channels contiguous across scans),
// next to a naive scan-at-a-time version (gather a scan, dense 6x18
// products, the paper's own chain and the yaw rotation into G) in the same
// run; then each stage alone. Prints the medians' ratio at the end.
#include <strainflow/channels.hpp>
#include <strainflow/estimation/chain.hpp>
#include <strainflow/estimation/lagrange.hpp>
#include <strainflow/simd.hpp>

#include <benchmark/benchmark.h>
#include <strainflow/testing/harness.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "model/src/robot.hpp"

namespace {

constexpr uint32_t kBlock = 1024;

// The real plugins on one block in the plugin harness (the sim declares
// the board's channels), and the naive version of the same computation.
struct Staged {
  explicit Staged(const std::string& variant) : h(sf::bench::kRobot, kBlock) {
    h.add("sim", "{output: strain}");
    h.add("lagrange");
    h.add("chain", "{variant: " + variant + "}");
    h.add("null");
    h.set_scans(kBlock);
  }
  sf::testing::Harness h;
  const double *sh = nullptr, *el = nullptr, *yaw = nullptr;
  std::vector<const double*> strain_cols;
  bool exact = false;
  std::vector<double> naive_out;
  sf::est::TipMatrix m2, m3;  // dense, for the naive version
  sf::est::ChainGeometry geom;

  void process(size_t n) { h.process(n); }
  void staged_pass() {
    for (size_t n = 1; n <= 2; ++n) process(n);
  }
  // The baseline of the exact chain: lagrange as staged, the chain by
  // chain_exact_reference (eq. 5.7 as 3x3 products, exp_so3, log_so3: the
  // paper's chain before its fast form) and the yaw into scratch columns.
  std::vector<const double*> tip_cols;
  std::vector<double> ref_out;
  void reference_pass() {
    namespace ch = sf::channels;
    process(1);
    for (uint32_t i = 0; i < kBlock; ++i) {
      sf::est::ChainInput in;
      in.shoulder = sh[i];
      in.elbow = el[i];
      const auto v = [&](int k) { return sf::est::Vec3(tip_cols[k][i], tip_cols[k + 1][i], tip_cols[k + 2][i]); };
      in.d2 = v(0), in.r2 = v(3), in.d3 = v(ch::kTipQuantities), in.r3 = v(ch::kTipQuantities + 3);
      const sf::est::ChainOutput o = sf::est::chain_exact_reference(geom, in);
      const sf::est::Mat3 ry = sf::est::rot_y(yaw[i]);
      const sf::est::Vec3 p = ry * o.p4, d = ry * o.dp4, r = ry * o.omega;
      for (int c = 0; c < 3; ++c) {
        ref_out[9 * i + c] = p[c];
        ref_out[9 * i + 3 + c] = d[c];
        ref_out[9 * i + 6 + c] = r[c];
      }
    }
  }
  // Naive: one scan at a time, dense 6x18 products, the chain, the yaw.
  void naive_pass() {
    for (uint32_t i = 0; i < kBlock; ++i) {
      sf::est::LinkStrains e2, e3;
      for (int k = 0; k < 18; ++k) {
        e2(k) = strain_cols[k][i];
        e3(k) = strain_cols[18 + k][i];
      }
      const sf::est::Tip t2 = m2 * e2, t3 = m3 * e3;
      sf::est::ChainInput in;
      in.shoulder = sh[i];
      in.elbow = el[i];
      in.d2 = t2.head<3>();
      in.r2 = t2.tail<3>();
      in.d3 = t3.head<3>();
      in.r3 = t3.tail<3>();
      const sf::est::ChainOutput o = exact ? sf::est::chain_exact(geom, in) : sf::est::chain_superposition(geom, in);
      const sf::est::Mat3 ry = sf::est::rot_y(yaw[i]);
      const sf::est::Vec3 p = ry * o.p4, d = ry * o.dp4, r = ry * o.omega;
      for (int c = 0; c < 3; ++c) {
        naive_out[9 * i + c] = p[c];
        naive_out[9 * i + 3 + c] = d[c];
        naive_out[9 * i + 6 + c] = r[c];
      }
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::vector<std::unique_ptr<Staged>> keep;
  std::vector<std::string> variants = {"superposition", "exact"};
  // Each variant twice: with the CPU's widest kernels, and capped at AVX2
  // (STRAINFLOW_SIMD when the nodes are made), for the ratio between them.
  const std::string widest = sf::simd::name(sf::simd::detect());
  std::map<std::string, Staged*> native;
  for (const std::string& variant : variants)
    for (const bool avx2 : {false, true}) {
      if (avx2) setenv("STRAINFLOW_SIMD", "avx2", 1);
      keep.push_back(std::make_unique<Staged>(variant));
      unsetenv("STRAINFLOW_SIMD");
      Staged& s = *keep.back();
      // Realistic inputs: strains of 1e-4, joints moving across the block.
      std::mt19937_64 rng(3);
      std::uniform_real_distribution<double> u(-1, 1);
      for (const std::string& name : s.h.outputs(0)) {
        double* c = s.h.input(name);
        for (uint32_t i = 0; i < kBlock; ++i)
          c[i] = name == "shoulder" ? 0.3 + 1e-3 * i
                 : name == "elbow"  ? -0.5 + 1e-3 * i
                 : name == "yaw"    ? 0.2 + 1e-4 * i
                                    : 1e-4 * u(rng);
      }
      s.sh = s.h.column("shoulder");
      s.el = s.h.column("elbow");
      s.yaw = s.h.column("yaw");
      const sf_paper_arm robot = sf::load_paper_arm(sf::bench::kRobot);  // the naive version's numbers
      for (const auto& name : sf::channels::all_strains(s.h.robot())) s.strain_cols.push_back(s.h.column(name));
      s.exact = variant == "exact";
      s.m2 = sf::est::lagrange_tip_matrix(robot.link2);
      s.m3 = sf::est::lagrange_tip_matrix(robot.link3);
      s.geom = sf::est::ChainGeometry::from(robot);
      s.naive_out.resize(kBlock * 9);
      s.ref_out.resize(kBlock * 9);
      for (const auto& name : sf::channels::all_tips(s.h.robot())) s.tip_cols.push_back(s.h.column(name));
      s.staged_pass();
      if (avx2) {  // the same bits as the widest kernels', or the ratio means nothing
        const double *a = s.h.column("dx"), *b = native[variant]->h.column("dx");
        if (!std::equal(a, a + kBlock, b)) {
          std::fprintf(stderr, "%s: the AVX2 and %s kernels disagree\n", variant.c_str(), widest.c_str());
          return 1;
        }
      }
      s.naive_pass();
      // The two must agree, or the ratio means nothing.
      double worst = 0;
      const double* dx = s.h.column("dx");
      for (uint32_t i = 0; i < kBlock; ++i) worst = std::max(worst, std::abs(dx[i] - s.naive_out[9 * i + 3]));
      if (worst > 1e-15) {
        std::fprintf(stderr, "staged and naive disagree by %g m\n", worst);
        return 1;
      }
      auto reg = [&](const std::string& name, auto fn) {
        benchmark::RegisterBenchmark(name.c_str(),
                                     [fn, &s](benchmark::State& st) {
                                       for (auto _ : st) fn(s);
                                       st.SetItemsProcessed(st.iterations() * kBlock);
                                     })
            ->Repetitions(5)
            ->ReportAggregatesOnly(true)
            ->MinTime(0.2);
      };
      if (avx2) {
        reg("staged-avx2/" + variant, [](Staged& x) { x.staged_pass(); });
        continue;
      }
      native[variant] = &s;
      reg("staged/" + variant, [](Staged& x) { x.staged_pass(); });
      reg("naive/" + variant, [](Staged& x) { x.naive_pass(); });
      if (s.exact) reg("reference/exact", [](Staged& x) { x.reference_pass(); });
      for (size_t n = 1; n <= 2; ++n)
        reg("alone/" + variant + "/" + s.h.descriptor(n).name, [n](Staged& x) { x.process(n); });
    }
  sf::bench::RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  std::printf("\nlagrange + chain, one core, blocks of %u scans (medians of 5):\n", kBlock);
  for (const auto& v : variants) {
    const double a = rep.rate["staged/" + v], b = rep.rate["naive/" + v];
    if (a > 0 && b > 0)
      std::printf("  %-13s staged %6.2f M scans/s, naive scan-at-a-time %6.2f M scans/s, ratio %.2f\n", v.c_str(),
                  a / 1e6, b / 1e6, a / b);
  }
  for (const auto& v : variants)
    if (const double a = rep.rate["staged/" + v], b = rep.rate["staged-avx2/" + v]; a > 0 && b > 0)
      std::printf("  %-13s %s kernels %6.2f M scans/s, capped at AVX2 %6.2f M scans/s, ratio %.2f\n", v.c_str(),
                  widest.c_str(), a / 1e6, b / 1e6, a / b);
  if (const double a = rep.rate["staged/exact"], r = rep.rate["reference/exact"]; a > 0 && r > 0)
    std::printf(
        "  exact against the matrix form (the code before, kept as the baseline): %.2f M scans/s against "
        "%.2f M scans/s, ratio %.2f\n",
        a / 1e6, r / 1e6, a / r);
  benchmark::Shutdown();
  return 0;
}
