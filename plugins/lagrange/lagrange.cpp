// SPDX-License-Identifier: Apache-2.0
// lagrange: strains to local link tip values by the quadratic Lagrange fit
// of the paper (docs/model.md sections 3-4). Three gage sets per link.
#include <strainflow/estimation/lagrange.hpp>
#include <strainflow/estimation/shape_stage.hpp>

namespace {

class Lagrange : public sf::est::ShapeStage {
 public:
  Lagrange(const sf::Params&, const sf_robot& robot)
      : ShapeStage(robot, [](const sf_link_geometry& g, double x) {
          const auto w = sf::est::lagrange_weights(g, x);
          return std::make_pair(w, w);
        }) {}
};

}  // namespace

STRAINFLOW_PLUGIN_NO_PARAMS(
    Lagrange, SF_KIND_STAGE, "lagrange", "1.1", "shape",
    "quadratic Lagrange strain fit, integrated twice: strains to link tip values (docs/model.md 3-4)")
