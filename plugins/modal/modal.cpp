// SPDX-License-Identifier: Apache-2.0
// modal: modal strain-to-displacement for vibrating links. The bending
// curvatures at the gage stations are fitted (least squares) with the
// curvatures of the clamped-free Euler-Bernoulli modes of the link plus a
// constant-curvature static term (why: estimators.hpp); the fit is
// evaluated as tip deflection and slope. Axial strain is
// fitted with a polynomial (degree up to 2), twist as in docs/model.md eq. 4.9.
#include <strainflow/estimation/estimators.hpp>
#include <strainflow/estimation/shape_stage.hpp>

#include <algorithm>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_int("modes", "", "0", 0, 8,
                  "modes fitted per link; 0: as many as the gage sets allow (sets - 1 with the static term)"),
    sf::param_bool("static_term", "true",
                   "also fit a constant curvature (tip moments, quasi-static load); see estimators.hpp"),
};

class Modal : public sf::est::ShapeStage {
 public:
  Modal(const sf::Params& p, const sf_robot& robot)
      : ShapeStage(robot, [modes = static_cast<int>(p.integer("modes")), st = p.flag("static_term")](
                              const sf_link_geometry& g, double x) {
          const auto xs = sf::est::stations(g);
          const int m = modes > 0 ? modes : static_cast<int>(xs.size()) - (st ? 1 : 0);
          const int axial_degree = std::min(2, static_cast<int>(xs.size()) - 1);
          return std::make_pair(sf::est::modal_weights(xs, g.length, m, st, x),
                                sf::est::poly_weights(xs, g.length, axial_degree, x));
        }) {}
};

}  // namespace

STRAINFLOW_PLUGIN(Modal, SF_KIND_STAGE, "modal", "1.0", "shape",
                  "clamped-free Euler-Bernoulli mode fit of the bending strains, for vibrating links", kParams)
