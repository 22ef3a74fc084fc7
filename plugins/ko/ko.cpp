// SPDX-License-Identifier: Apache-2.0
// ko: the Ko displacement theory (NASA), the classic cross-check of strain
// based shape sensing: strain linear between gage stations, integrated
// exactly, over any number of stations. Known bias: a uniform load over n
// equal intervals is overestimated by 1/(3 n^2). See estimators.hpp.
#include <strainflow/estimation/estimators.hpp>
#include <strainflow/estimation/shape_stage.hpp>

namespace {

class Ko : public sf::est::ShapeStage {
 public:
  Ko(const sf::Params&, const sf_robot& robot)
      : ShapeStage(robot, [](const sf_link_geometry& g, double x) {
          const auto w = sf::est::ko_weights(sf::est::stations(g), x);
          return std::make_pair(w, w);
        }) {}
};

}  // namespace

STRAINFLOW_PLUGIN_NO_PARAMS(Ko, SF_KIND_STAGE, "ko", "1.0", "shape",
                            "Ko displacement theory: piecewise-linear strain between any number of gage stations")
