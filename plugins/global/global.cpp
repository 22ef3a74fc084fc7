// global: arm plane P to the global frame G by the base yaw,
// p_G = Ry(yaw) p_P (shared/MODEL.md sections 1 and 5).
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <cmath>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_double("yaw_offset", "rad", "0", -7, 7, "added to the yaw encoder (encoder zero vs. the X axis)"),
};

class Global : public sf::Node {
 public:
  Global(const sf::Params& p, const sf_robot&) : yaw_offset_(p.num("yaw_offset")) {
    inputs_ = {"yaw"};
    for (auto& c : sf::channels::chain_outputs()) inputs_.push_back(c);
    outputs_ = sf::channels::global_outputs();
  }

  int process(sf_block& b) override {
    const double* yaw = sf::column(b, in_col(0));
    // chain outputs: p2 0-2, p3 3-5, p4 6-8, dp2 9-11, dp3 12-14, dp4 15-17, om 18-20.
    // global outputs: x,y,z <- p4; dx.. <- dp4; rx.. <- om; j2 <- p2; j3 <- p3.
    static constexpr int kFrom[5] = {6, 15, 18, 0, 3};
    const double* in[5][3];
    double* out[5][3];
    for (int v = 0; v < 5; ++v)
      for (int c = 0; c < 3; ++c) {
        in[v][c] = sf::column(b, in_col(1 + kFrom[v] + c));
        out[v][c] = sf::column(b, out_col(3 * v + c));
      }
    for (uint32_t i = 0; i < b.n; ++i) {
      const double a = yaw[i] + yaw_offset_;
      const double c = std::cos(a), s = std::sin(a);
      for (int v = 0; v < 5; ++v) {
        const double x = in[v][0][i], y = in[v][1][i], z = in[v][2][i];
        out[v][0][i] = c * x + s * z;
        out[v][1][i] = y;
        out[v][2][i] = -s * x + c * z;
      }
    }
    return SF_OK;
  }

 private:
  double yaw_offset_;
};

}  // namespace

STRAINFLOW_PLUGIN(Global, SF_KIND_STAGE, "global", "1.0", "transform",
                  "arm plane to global frame by the base yaw: EECP position, deflection and rotation in G (MODEL.md 5)",
                  kParams)
