// lagrange: strains to local link tip values by the quadratic Lagrange fit
// (shared/MODEL.md sections 3-4). The 6x18 tip matrix of each link is built
// once from the robot geometry; per block, each output channel is a short
// sum of strain channels times constants, run down contiguous columns so the
// compiler vectorizes it.
#include <strainflow/channels.hpp>
#include <strainflow/estimation/lagrange.hpp>
#include <strainflow/plugin.hpp>

#include <cmath>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_double("zero_tol", "", "0", 0, 1, "coefficients of the tip matrix below this magnitude are skipped"),
};

class Lagrange : public sf::Node {
 public:
  Lagrange(const sf::Params& p, const sf_robot& robot) {
    const double tol = p.num("zero_tol");
    const sf_link_geometry* links[2] = {&robot.link2, &robot.link3};
    for (int l = 0; l < 2; ++l) {
      for (auto& s : sf::channels::link_strains(l)) inputs_.push_back(s);
      for (auto& s : sf::channels::link_tip(l)) outputs_.push_back(s);
      const sf::est::TipMatrix m = sf::est::lagrange_tip_matrix(*links[l]);
      for (int r = 0; r < 6; ++r) {
        Row row;
        for (int c = 0; c < 18; ++c)
          if (std::abs(m(r, c)) > tol) row.terms.push_back({l * 18 + c, m(r, c)});
        rows_.push_back(row);
      }
    }
  }

  int process(sf_block& b) override {
    for (const Row& row : rows_) {
      const double* in[kMaxTerms];
      for (size_t t = 0; t < row.terms.size(); ++t) in[t] = sf::column(b, in_col(row.terms[t].input));
      double* out = sf::column(b, out_col(&row - rows_.data()));
      switch (row.terms.size()) {  // the rows of the tip matrix have 6 or 12 terms
        case 6: row_sum<6>(row, in, out, b.n); break;
        case 12: row_sum<12>(row, in, out, b.n); break;
        default: row_sum_any(row, in, out, b.n);
      }
    }
    return SF_OK;
  }

 private:
  static constexpr size_t kMaxTerms = 18;
  struct Term {
    int input;  // index into inputs_
    double coef;
  };
  struct Row {
    std::vector<Term> terms;
  };
  std::vector<Row> rows_;  // 12: l2 u..tz, l3 u..tz

  // One pass over the scans per output channel, all terms at once: with N
  // fixed the inner sum unrolls and the scan loop vectorizes.
  template <size_t N>
  static void row_sum(const Row& row, const double* const* in, double* __restrict out, uint32_t n) {
    double k[N];
    const double* p[N];
    for (size_t t = 0; t < N; ++t) k[t] = row.terms[t].coef, p[t] = in[t];
    for (uint32_t i = 0; i < n; ++i) {
      double acc = 0;
      for (size_t t = 0; t < N; ++t) acc += k[t] * p[t][i];
      out[i] = acc;
    }
  }
  static void row_sum_any(const Row& row, const double* const* in, double* __restrict out, uint32_t n) {
    for (uint32_t i = 0; i < n; ++i) out[i] = 0;
    for (size_t t = 0; t < row.terms.size(); ++t)
      for (uint32_t i = 0; i < n; ++i) out[i] += row.terms[t].coef * in[t][i];
  }
};

}  // namespace

STRAINFLOW_PLUGIN(Lagrange, SF_KIND_STAGE, "lagrange", "1.0", "shape",
                  "quadratic Lagrange strain fit, integrated twice: strains to link tip values (MODEL.md 3-4)",
                  kParams)
