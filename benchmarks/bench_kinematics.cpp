// SPDX-License-Identifier: Apache-2.0
// The chain for any arm (kinematics.hpp) against the paper's hand-written
// chain (chain.hpp) on the paper's arm, in the same process; then the
// general chain's cost for 2, 3, 6 and 12 flexible links, which should
// grow linearly (a constant cost per link), scan by scan (KinChain) and
// over blocks (KinBlock, as the chain plugin runs it: chunks of 128 scans
// in the CPU's widest kernels). Medians of 11 repeats.
#include <strainflow/estimation/chain.hpp>
#include <strainflow/estimation/kin_block.hpp>
#include <strainflow/estimation/kinematics.hpp>
#include <strainflow/simd.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

namespace {

using namespace sf::est;

constexpr int kScans = 20000, kRepeats = 11;

template <class F>
double median_ns_per_scan(F&& f) {
  std::vector<double> t;
  for (int r = 0; r < kRepeats; ++r) {
    const auto a = std::chrono::steady_clock::now();
    f();
    const auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::nano>(b - a).count() / kScans);
  }
  std::nth_element(t.begin(), t.begin() + kRepeats / 2, t.end());
  return t[kRepeats / 2];
}

struct Inputs {
  std::vector<double> q;
  std::vector<Vec3> d, r;
  Inputs(size_t joints, size_t flex) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> ang(-1, 1), small(-0.01, 0.01);
    q.resize(joints * kScans);
    for (double& v : q) v = ang(rng);
    d.resize(flex * kScans);
    r.resize(flex * kScans);
    for (auto& v : d) v = {small(rng), small(rng), small(rng)};
    for (auto& v : r) v = {small(rng), small(rng), small(rng)};
  }
};

volatile double g_sink;

// KinBlock over the same scans, in columns, chunks of 128 as the plugin.
double block_ns_per_scan(const KinChain& c, const Inputs& in, bool exact) {
  namespace ch = sf::channels;
  constexpr uint32_t kChunk = 128;
  const size_t nq = c.moving(), nf = c.flexible();
  std::vector<std::vector<double>> cols(nq + ch::kTipQuantities * nf, std::vector<double>(kScans));
  std::vector<std::vector<double>> out(9 + 3 * c.joints(), std::vector<double>(kScans));
  for (int i = 0; i < kScans; ++i) {
    for (size_t k = 0; k < nq; ++k) cols[k][i] = in.q[nq * i + k];
    for (size_t f = 0; f < nf; ++f) {
      const size_t b = nq + ch::kTipQuantities * f;
      const Vec3 &d = in.d[nf * i + f], &r = in.r[nf * i + f];
      cols[b + ch::kTipU][i] = d.x(), cols[b + ch::kTipV][i] = d.y(), cols[b + ch::kTipW][i] = d.z();
      cols[b + ch::kTipTx][i] = r.x(), cols[b + ch::kTipTy][i] = r.y(), cols[b + ch::kTipTz][i] = r.z();
    }
  }
  KinBlock blk(c, kChunk);
  const sf::simd::Level level = sf::simd::detect();
  std::vector<const double*> ip(cols.size());
  std::vector<double*> op(out.size());
  return median_ns_per_scan([&] {
    for (uint32_t first = 0; first < kScans; first += kChunk) {
      const uint32_t m = std::min<uint32_t>(kChunk, kScans - first);
      for (size_t k = 0; k < ip.size(); ++k) ip[k] = cols[k].data() + first;
      for (size_t k = 0; k < op.size(); ++k) op[k] = out[k].data() + first;
      blk.block(level, exact, m, ip.data(), ip.data() + nq, op.data());
    }
    g_sink = out[0][kScans - 1];
  });
}

// The paper's arm both ways: yaw, shoulder, elbow, a fixed wrist.
void paper_arm() {
  ChainGeometry g;
  g.base = Vec3(0, 0.6, 0);
  g.l2 = 1.0, g.l3 = 0.9, g.l4 = 0.15;
  KinChain c;
  const double zero[3] = {0, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1}, b[3] = {0, 0.6, 0}, e[3] = {1.0, 0, 0},
               w[3] = {0.9, 0, 0}, off[3] = {0.15, 0, 0};
  c.add_flexible(1.0);
  c.add_flexible(0.9);
  c.add_joint(KinJoint::kRevolute, zero, zero, y, -1, false);
  c.add_joint(KinJoint::kRevolute, b, zero, z, -1, false);
  c.add_joint(KinJoint::kRevolute, e, zero, z, 0, true);
  c.add_joint(KinJoint::kFixed, w, zero, z, 1, false);
  c.set_eecp(off, -1);
  const Inputs in(3, 2);
  auto paper = [&](bool exact) {
    double acc = 0;
    for (int i = 0; i < kScans; ++i) {
      ChainInput ci;
      ci.shoulder = in.q[3 * i + 1], ci.elbow = in.q[3 * i + 2];
      ci.d2 = in.d[2 * i], ci.d3 = in.d[2 * i + 1], ci.r2 = in.r[2 * i], ci.r3 = in.r[2 * i + 1];
      const ChainOutput o = exact ? chain_exact(g, ci) : chain_superposition(g, ci);
      const Vec3 p = rot_y(in.q[3 * i]) * o.p4;  // to G, as the global stage does
      acc += p.x() + o.omega.y();
    }
    g_sink = acc;
  };
  auto general = [&](bool exact) {
    double acc = 0;
    KinChain::Output o;
    for (int i = 0; i < kScans; ++i) {
      const KinChain::Input ki{&in.q[3 * i], &in.d[2 * i], &in.r[2 * i]};
      exact ? c.exact(ki, o) : c.superposition(ki, o);
      acc += o.eecp.x() + o.rotation.y();
    }
    g_sink = acc;
  };
  std::printf("the paper's arm, ns per scan (median of %d x %d scans):\n", kRepeats, kScans);
  for (const bool exact : {false, true}) {
    const double a = median_ns_per_scan([&] { paper(exact); });
    const double b = median_ns_per_scan([&] { general(exact); });
    const double k = block_ns_per_scan(c, in, exact);
    std::printf("  %-13s hand-written %7.1f   general %7.1f (%.2f)   general over blocks %7.1f (%.2f)\n",
                exact ? "exact" : "superposition", a, b, b / a, k, k / a);
  }
}

// N flexible links in a row, joints alternating about +Z and +Y.
void scaling() {
  std::printf(
      "the general chain, N flexible links (each on its own revolute joint), ns per scan;\n"
      "scan by scan (KinChain) and over blocks (KinBlock, %s kernels):\n",
      sf::simd::name(sf::simd::detect()));
  std::printf("  %4s %12s %12s %8s %12s %12s %8s %14s\n", "N", "exact scan", "exact block", "ratio", "first scan",
              "first block", "ratio", "block ns/link");
  for (const int n : {2, 3, 6, 12}) {
    KinChain c;
    const double zero[3] = {0, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1}, next[3] = {0.5, 0, 0};
    for (int k = 0; k < n; ++k) c.add_flexible(0.5);
    for (int k = 0; k < n; ++k) c.add_joint(KinJoint::kRevolute, k ? next : zero, zero, k % 2 ? y : z, k - 1, false);
    c.set_eecp(next, n - 1);
    const Inputs in(static_cast<size_t>(n), static_cast<size_t>(n));
    auto run = [&](bool exact) {
      double acc = 0;
      KinChain::Output o;
      for (int i = 0; i < kScans; ++i) {
        const KinChain::Input ki{&in.q[static_cast<size_t>(n) * i], &in.d[static_cast<size_t>(n) * i],
                                 &in.r[static_cast<size_t>(n) * i]};
        exact ? c.exact(ki, o) : c.superposition(ki, o);
        acc += o.eecp.x();
      }
      g_sink = acc;
    };
    const double e = median_ns_per_scan([&] { run(true); }), s = median_ns_per_scan([&] { run(false); });
    const double eb = block_ns_per_scan(c, in, true), sb = block_ns_per_scan(c, in, false);
    std::printf("  %4d %12.1f %12.1f %8.2f %12.1f %12.1f %8.2f %14.1f\n", n, e, eb, e / eb, s, sb, s / sb, eb / n);
  }
}

}  // namespace

int main() {
  paper_arm();
  scaling();
  return 0;
}
