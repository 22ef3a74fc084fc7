// SPDX-License-Identifier: Apache-2.0
// The stage every shape estimator plugin is: per link, a tip matrix built
// once from the robot geometry by the estimator's station weights, then per
// block one pass over the scans for each of the 12 outputs. Each output is
// a short sum of strain channels times constants (the matrices are sparse:
// 4n or 2n terms a row), run down contiguous columns so it vectorizes.
#pragma once

#include <strainflow/channels.hpp>
#include <strainflow/estimation/shape.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/simd.hpp>

#include <cmath>
#include <functional>

namespace sf::est {

// The estimator: (link geometry, evaluation point) -> (bending, axial) weights.
using WeightsFn = std::function<std::pair<StationWeights, StationWeights>(const sf_link_geometry&, double)>;

class ShapeStage : public sf::Node {
 public:
  // Every flexible link of the robot, in its order: <prefix>_s1_g1 ... in,
  // <prefix>_u ... <prefix>_tz out.
  ShapeStage(const sf_robot& robot, const WeightsFn& weights) {
    if (robot.n_flexible == 0)
      throw std::invalid_argument("the robot has no flexible link: a rigid arm needs no shape stage");
    for (int l = 0; l < sf::channels::flexible_count(robot); ++l) {
      const sf_link_geometry& g = sf::channels::link_geometry(robot, l);
      const int first = static_cast<int>(inputs_.size());
      for (auto& s : sf::channels::link_strains(robot, l)) inputs_.push_back(s);
      for (auto& s : sf::channels::link_tip(sf::channels::link_prefix(robot, l))) outputs_.push_back(s);
      std::pair<StationWeights, StationWeights> w;
      try {
        w = weights(g, g.length);
      } catch (const std::exception& e) {
        throw std::invalid_argument(std::string("flexible link '") +
                                    sf_robot_flexible(&robot, static_cast<uint32_t>(l))->link + "': " + e.what());
      }
      const TipMatrixX m = tip_matrix(g, w.first, w.second, g.length);
      for (int r = 0; r < 6; ++r) {
        Row row;
        for (int c = 0; c < m.cols(); ++c)
          if (m(r, c) != 0) row.terms.push_back({first + c, m(r, c)});
        rows_.push_back(row);
      }
    }
  }

  // In AVX2 where the CPU has it (strainflow/simd.hpp).
  int process(sf_block& b) override {
    return sf::simd::run(simd_, [&]() SF_KERNEL { return sums(b); });
  }

 private:
  SF_KERNEL int sums(sf_block& b) {
    for (size_t r = 0; r < rows_.size(); ++r) {
      const Row& row = rows_[r];
      const double* in[kMaxTerms];
      for (size_t t = 0; t < row.terms.size(); ++t) in[t] = sf::column(b, in_col(row.terms[t].input));
      double* out = sf::column(b, out_col(r));
      switch (row.terms.size()) {  // 2n or 4n terms for n gage sets, 6 for twist
        case 6:
          row_sum<6>(row, in, out, b.n);
          break;
        case 12:
          row_sum<12>(row, in, out, b.n);
          break;
        case 8:
          row_sum<8>(row, in, out, b.n);
          break;
        case 16:
          row_sum<16>(row, in, out, b.n);
          break;
        default:
          row_sum_any(row, in, out, b.n);
      }
    }
    return SF_OK;
  }

  static constexpr size_t kMaxTerms = 4 * SF_MAX_GAGE_SETS + 6;
  struct Term {
    int input;  // index into inputs_
    double coef;
  };
  struct Row {
    std::vector<Term> terms;
  };

  // One pass per output, all terms at once: with N fixed the inner sum
  // unrolls and the scan loop vectorizes.
  template <size_t N>
  SF_KERNEL static void row_sum(const Row& row, const double* const* in, double* __restrict out, uint32_t n) {
    double k[N];
    const double* p[N];
    for (size_t t = 0; t < N; ++t) k[t] = row.terms[t].coef, p[t] = in[t];
    for (uint32_t i = 0; i < n; ++i) {
      double acc = 0;
      for (size_t t = 0; t < N; ++t) acc += k[t] * p[t][i];
      out[i] = acc;
    }
  }
  SF_KERNEL static void row_sum_any(const Row& row, const double* const* in, double* __restrict out, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) out[i] = 0;
    for (size_t t = 0; t < row.terms.size(); ++t)
      for (uint32_t i = 0; i < n; ++i) out[i] += row.terms[t].coef * in[t][i];
  }

  std::vector<Row> rows_;  // 12: l2 u..tz, l3 u..tz
  sf::simd::Level simd_ = sf::simd::detect();
};

}  // namespace sf::est
