// SPDX-License-Identifier: Apache-2.0
// Accuracy of the shape estimators on the default robot's link 2 (three
// gage sets at 0.1, 0.4, 0.7 m of 1 m): tip deflection error for static
// loads and for a link vibrating in its first two modes, from strains
// computed here by beam theory. Prints a Markdown table (in docs/estimators.md).
#include <strainflow/estimation/estimators.hpp>
#include <strainflow/estimation/lagrange.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "model/src/robot.hpp"

using namespace sf::est;

namespace {

struct Case {
  std::string name;
  std::function<double(double)> curvature;  // 1/m along the link
  double tip;                               // true tip deflection v(L), m
};

// Textbook clamped-free mode (the estimator uses a rearranged stable form).
double mode(int r, double L, double x, int deriv) {
  const double b = kClampedFreeBetaL[r] / L, bl = kClampedFreeBetaL[r];
  const double sg = (std::cosh(bl) + std::cos(bl)) / (std::sinh(bl) + std::sin(bl));
  const double z = b * x;
  if (deriv == 0) return std::cosh(z) - std::cos(z) - sg * (std::sinh(z) - std::sin(z));
  return b * b * (std::cosh(z) + std::cos(z) - sg * (std::sinh(z) + std::sin(z)));
}

struct Est {
  std::string name;
  StationWeights w;
};

void print_table(const std::vector<Case>& cases, const std::vector<double>& xs, const std::vector<Est>& ests,
                 double L) {
  std::printf("| case |");
  for (const auto& e : ests) std::printf(" %s |", e.name.c_str());
  std::printf("\n|---|");
  for (size_t i = 0; i < ests.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const auto& c : cases) {
    std::printf("| %s |", c.name.c_str());
    for (const auto& e : ests) {
      double v = 0;
      for (size_t k = 0; k < xs.size(); ++k) v += e.w.i2[k] * c.curvature(xs[k]);
      std::printf(" %+.3f%% / %+.1e%% |", 100 * (v - c.tip) / std::abs(c.tip), 100 * (v - c.tip) / L);
    }
    std::printf("\n");
  }
}

}  // namespace

int main() {
  const sf_paper_arm robot =
      sf::load_paper_arm(std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/unlv_three_link.yaml");
  const sf_link_geometry g = robot.link2;
  const double L = g.length, EI = 2.0e4;
  const double P = 100, M = 50, q = 200;
  std::vector<Case> cases = {
      {"tip force", [&](double x) { return P * (L - x) / EI; }, P * L * L * L / (3 * EI)},
      {"tip moment", [&](double) { return M / EI; }, M * L * L / (2 * EI)},
      {"uniform load", [&](double x) { return q * (L - x) * (L - x) / (2 * EI); }, q * L * L * L * L / (8 * EI)},
      {"triangular load", [&](double x) { return q * std::pow(L - x, 3) / (6 * L * EI); },
       q * L * L * L * L / (30 * EI)},
      {"mode 1", [&](double x) { return 1e-3 * mode(0, L, x, 2); }, 1e-3 * mode(0, L, L, 0)},
      {"mode 2", [&](double x) { return 1e-3 * mode(1, L, x, 2); }, 1e-3 * mode(1, L, L, 0)},
      // Two modes ringing: mode 2 at 30% of mode 1's tip amplitude, in phase
      // and in opposition.
      {"modes 1+2 (0.3)", [&](double x) { return 1e-3 * (mode(0, L, x, 2) + 0.3 * mode(1, L, x, 2)); },
       1e-3 * (mode(0, L, L, 0) + 0.3 * mode(1, L, L, 0))},
      {"modes 1-2 (0.3)", [&](double x) { return 1e-3 * (mode(0, L, x, 2) - 0.3 * mode(1, L, x, 2)); },
       1e-3 * (mode(0, L, L, 0) - 0.3 * mode(1, L, L, 0))},
  };
  const auto xs = stations(g);
  const std::vector<Est> ests = {{"lagrange", lagrange_weights(g, L)},
                                 {"ko", ko_weights(xs, L)},
                                 {"modal (modes 1-2 + static, default)", modal_weights(xs, L, 2, true, L)},
                                 {"modal (modes 1-3)", modal_weights(xs, L, 3, false, L)}};
  std::printf(
      "Tip deflection error of link 2 (L = %.2f m, gage sets at %.2f, %.2f, %.2f m): %% of the deflection / %% of "
      "L\n\n",
      L, xs[0], xs[1], xs[2]);
  print_table(cases, xs, ests, L);
  // A link with five gage sets, where poly has room to least-squares.
  sf_link_geometry g5 = g;
  g5.n_sets = 5;
  for (int k = 0; k < 5; ++k) g5.gage_x[k] = 0.1 + 0.2 * k;
  const auto xs5 = stations(g5);
  const std::vector<Est> ests5 = {{"ko", ko_weights(xs5, L)},
                                  {"poly (degree 2)", poly_weights(xs5, L, 2, L)},
                                  {"poly (degree 3)", poly_weights(xs5, L, 3, L)},
                                  {"modal (modes 1-4 + static)", modal_weights(xs5, L, 4, true, L)}};
  std::printf("\nThe same with five gage sets at 0.1, 0.3, 0.5, 0.7, 0.9 m:\n\n");
  print_table(cases, xs5, ests5, L);
  return 0;
}
