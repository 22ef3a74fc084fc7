// Estimator benchmark: lagrange + chain + global on one core, as the
// plugins run them (whole blocks, channels contiguous across scans), next
// to a naive scan-at-a-time version (gather a scan, dense 6x18 products,
// the chain, the yaw rotation) in the same run. Medians of repeated passes.
#include <strainflow/channels.hpp>
#include <strainflow/estimation/chain.hpp>
#include <strainflow/estimation/lagrange.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "engine.hpp"
#include "graph.hpp"
#include "robot.hpp"

namespace {

const std::string kRobot = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/unlv_three_link.yaml";
constexpr uint32_t kBlock = 1024;

struct Staged {
  sf::GraphPlan plan;
  std::vector<double> data;
  std::vector<uint64_t> seq;
  std::vector<int64_t> t;
  std::vector<uint32_t> flags;
  sf_block blk{};
};

template <class T>
T median(std::vector<T> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  const int passes = quick ? 200 : 2000, reps = quick ? 3 : 7;
  // A graph supplies the real plugins, bound to real columns.
  const std::string g = "/tmp/sf_bench_est.yaml";
  for (const char* variant : {"superposition", "exact"}) {
    FILE* f = std::fopen(g.c_str(), "w");
    std::fprintf(f,
                 "robot: %s\nblock_size: %u\nnodes:\n  acquire: {plugin: sim}\n  shape: {plugin: lagrange, input: acquire}\n"
                 "  rbme: {plugin: chain, input: shape, variant: %s}\n  transform: {plugin: global, input: rbme}\n"
                 "  out: {plugin: null, input: transform}\n",
                 kRobot.c_str(), kBlock, variant);
    std::fclose(f);
    Staged s;
    s.plan = sf::load_graph(g, {});
    const size_t ncol = s.plan.column_names.size();
    const uint32_t stride = static_cast<uint32_t>(sf::column_stride(kBlock));  // as the engine lays blocks out
    s.data.assign(ncol * stride, 0.0);
    s.seq.assign(kBlock, 0);
    s.t.assign(kBlock, 0);
    s.flags.assign(s.plan.n_flag_columns * stride, 0);
    s.blk = sf_block{kBlock, stride, s.data.data(), s.seq.data(), s.t.data(), s.flags.data(), {}};
    // Realistic inputs: strains of 1e-4, joints moving across the block.
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    const sf::NodePlan& drv = s.plan.nodes[0];
    int sh_col = -1, el_col = -1, yaw_col = -1;
    for (size_t k = 0; k < drv.out_names.size(); ++k) {
      double* c = s.data.data() + static_cast<size_t>(drv.out_cols[k]) * stride;
      const std::string& name = drv.out_names[k];
      for (uint32_t i = 0; i < kBlock; ++i)
        c[i] = name == "shoulder" ? 0.3 + 1e-3 * i : name == "elbow" ? -0.5 + 1e-3 * i : name == "yaw" ? 0.2 + 1e-4 * i : 1e-4 * u(rng);
      if (name == "shoulder") sh_col = drv.out_cols[k];
      if (name == "elbow") el_col = drv.out_cols[k];
      if (name == "yaw") yaw_col = drv.out_cols[k];
    }
    std::vector<int> strain_cols;
    for (const auto& name : sf::channels::all_strains(s.plan.robot))
      for (size_t k = 0; k < drv.out_names.size(); ++k)
        if (drv.out_names[k] == name) strain_cols.push_back(drv.out_cols[k]);

    char buf[256];
    sf_error_sink err{buf, sizeof buf};
    auto staged_pass = [&] {
      for (size_t n = 1; n <= 3; ++n) s.plan.nodes[n].lib->desc().process(s.plan.nodes[n].inst.get(), &s.blk, &err);
    };
    // Naive: one scan at a time, dense products, results to a small array.
    const sf_robot robot = s.plan.robot;
    const sf::est::TipMatrix m2 = sf::est::lagrange_tip_matrix(robot.link2), m3 = sf::est::lagrange_tip_matrix(robot.link3);
    const sf::est::ChainGeometry geom = sf::est::ChainGeometry::from(robot);
    const bool exact = std::string(variant) == "exact";
    std::vector<double> naive_out(kBlock * 9);
    auto naive_pass = [&] {
      for (uint32_t i = 0; i < kBlock; ++i) {
        sf::est::LinkStrains e2, e3;
        for (int k = 0; k < 18; ++k) {
          e2(k) = s.data[static_cast<size_t>(strain_cols[k]) * stride + i];
          e3(k) = s.data[static_cast<size_t>(strain_cols[18 + k]) * stride + i];
        }
        const sf::est::Tip t2 = m2 * e2, t3 = m3 * e3;
        sf::est::ChainInput in;
        in.shoulder = s.data[static_cast<size_t>(sh_col) * stride + i];
        in.elbow = s.data[static_cast<size_t>(el_col) * stride + i];
        in.d2 = t2.head<3>();
        in.r2 = t2.tail<3>();
        in.d3 = t3.head<3>();
        in.r3 = t3.tail<3>();
        const sf::est::ChainOutput o = exact ? sf::est::chain_exact(geom, in) : sf::est::chain_superposition(geom, in);
        const sf::est::Mat3 ry = sf::est::rot_y(s.data[static_cast<size_t>(yaw_col) * stride + i]);
        const sf::est::Vec3 p = ry * o.p4, d = ry * o.dp4, r = ry * o.omega;
        for (int c = 0; c < 3; ++c) {
          naive_out[9 * i + c] = p[c];
          naive_out[9 * i + 3 + c] = d[c];
          naive_out[9 * i + 6 + c] = r[c];
        }
      }
    };
    auto time = [&](auto&& pass) {
      std::vector<double> rates;
      for (int r = 0; r < reps; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        for (int p = 0; p < passes; ++p) pass();
        const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        rates.push_back(static_cast<double>(passes) * kBlock / dt);
      }
      return median(rates);
    };
    staged_pass();
    naive_pass();
    // The two must agree, or the ratio means nothing.
    int x_col = -1;
    for (size_t k = 0; k < s.plan.nodes[3].out_names.size(); ++k)
      if (s.plan.nodes[3].out_names[k] == "dx") x_col = s.plan.nodes[3].out_cols[k];
    double worst = 0;
    for (uint32_t i = 0; i < kBlock; ++i)
      worst = std::max(worst, std::abs(s.data[static_cast<size_t>(x_col) * stride + i] - naive_out[9 * i + 3]));
    const double a = time(staged_pass), b = time(naive_pass);
    for (size_t n = 1; n <= 3; ++n) {
      const double r = time([&] { s.plan.nodes[n].lib->desc().process(s.plan.nodes[n].inst.get(), &s.blk, &err); });
      std::printf("  %-9s alone: %7.2f M scans/s (%5.1f ns/scan)\n", s.plan.nodes[n].name.c_str(), r / 1e6, 1e9 / r);
    }
    std::printf("lagrange + chain(%s) + global, one core, block %u: staged %6.2f M scans/s, naive scan-at-a-time "
                "%6.2f M scans/s, ratio %.2f (max |dx| difference %.1e m)\n",
                variant, kBlock, a / 1e6, b / 1e6, a / b, worst);
  }
  std::remove(g.c_str());
  return 0;
}
