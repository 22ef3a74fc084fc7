// SPDX-License-Identifier: Apache-2.0
// global: arm plane P to the global frame G by the base yaw,
// p_G = Ry(yaw) p_P (docs/model.md, eqs. 1.1 and 5.8).
#include <strainflow/channels.hpp>
#include <strainflow/estimation/fastmath.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/simd.hpp>

#include <cmath>
#include <vector>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_double("yaw_offset", "rad", "0", -7, 7, "added to the yaw encoder (encoder zero vs. the X axis)"),
};

class Global : public sf::Node {
 public:
  Global(const sf::Params& p, const sf_robot& r) : yaw_offset_(p.num("yaw_offset")) {
    sf_paper_arm a;
    if (const std::string why = sf::paper_arm_of(r, a); !why.empty())
      throw std::runtime_error(
          "this robot is not the paper's arm (" + why +
          "): its chain node gives the EECP in the base link's frame already (x .. rz); leave out the global node");
    inputs_ = {"yaw"};
    for (auto& c : sf::channels::chain_outputs()) inputs_.push_back(c);
    outputs_ = sf::channels::global_outputs();
  }

  // In AVX2 where the CPU has it (strainflow/simd.hpp).
  int process(sf_block& b) override {
    return sf::simd::run(simd_, [&]() SF_KERNEL { return rotate(b); });
  }

 private:
  SF_KERNEL int rotate(sf_block& b) {
    namespace ch = sf::channels;
    const double* yaw = sf::column(b, in_col(kInYaw));
    // Each output vector is the chain vector channels.hpp's kGlobalFrom
    // names, rotated about Y by the yaw.
    const double* in[ch::kGlobalVectors][3];
    double* out[ch::kGlobalVectors][3];
    for (int v = 0; v < ch::kGlobalVectors; ++v)
      for (int c = 0; c < 3; ++c) {
        in[v][c] = sf::column(b, in_col(kInChain + 3 * ch::kGlobalFrom[v] + c));
        out[v][c] = sf::column(b, out_col(3 * v + c));
      }
    double* __restrict c = trig_.data();
    double* __restrict s = c + kStride;
    for (uint32_t i = 0; i < b.n; ++i) sf::est::sincos_fast(yaw[i] + yaw_offset_, s[i], c[i]);
    for (int v = 0; v < ch::kGlobalVectors; ++v) {
      const double* __restrict x = in[v][0];
      const double* __restrict y = in[v][1];
      const double* __restrict z = in[v][2];
      double* __restrict ox = out[v][0];
      double* __restrict oy = out[v][1];
      double* __restrict oz = out[v][2];
      for (uint32_t i = 0; i < b.n; ++i) {
        ox[i] = c[i] * x[i] + s[i] * z[i];
        oy[i] = y[i];
        oz[i] = -s[i] * x[i] + c[i] * z[i];
      }
    }
    return SF_OK;
  }

  static constexpr int kInYaw = 0, kInChain = 1;  // positions in inputs_
  static constexpr size_t kStride = 65536 + 8;    // the graph's block_size limit, plus a line against set aliasing
  double yaw_offset_;
  sf::simd::Level simd_ = sf::simd::detect();
  std::vector<double> trig_ = std::vector<double>(2 * kStride);  // cos, sin of the yaw, per scan
};

}  // namespace

STRAINFLOW_PLUGIN(
    Global, SF_KIND_STAGE, "global", "1.0", "transform",
    "arm plane to global frame by the base yaw: EECP position, deflection and rotation in G (docs/model.md 5)", kParams)
