// SPDX-License-Identifier: Apache-2.0
// poly: least-squares polynomial strain fit of a chosen degree through the
// gage stations of each link, integrated exactly; for links with more than
// three gage sets (degree < sets: the fit also averages gage noise).
#include <strainflow/estimation/estimators.hpp>
#include <strainflow/estimation/shape_stage.hpp>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_int("degree", "", "2", 0, SF_MAX_GAGE_SETS - 1,
                  "polynomial degree of the strain fit (at most gage sets - 1; 2 with 3 sets is lagrange)"),
};

class Poly : public sf::est::ShapeStage {
 public:
  Poly(const sf::Params& p, const sf_robot& robot)
      : ShapeStage(robot, [deg = static_cast<int>(p.integer("degree"))](const sf_link_geometry& g, double x) {
          const auto w = sf::est::poly_weights(sf::est::stations(g), g.length, deg, x);
          return std::make_pair(w, w);
        }) {}
};

}  // namespace

STRAINFLOW_PLUGIN(Poly, SF_KIND_STAGE, "poly", "1.0", "shape",
                  "least-squares polynomial strain fit of a chosen degree, integrated exactly", kParams)
