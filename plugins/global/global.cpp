// SPDX-License-Identifier: Apache-2.0
// global: the robot's mounting in the world. The chain gives every arm's
// EECP and joints in its base link's frame; this stage takes them into a
// world frame in which the base sits at (x, y, z) turned by (roll, pitch,
// yaw) as a URDF <origin> turns a frame (R = Rz(yaw) Ry(pitch) Rx(roll)):
// positions p_W = R p + t, the deflection and rotation vectors R v. Its
// outputs keep their names (x .. rz, p_<joint>_x ..). Mounted at the
// world's origin (every parameter 0, the default) it copies them.
#include <strainflow/channels.hpp>
#include <strainflow/estimation/kinematics.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/simd.hpp>

#include <cstring>
#include <vector>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_double("x", "m", "0", -1e4, 1e4, "the base link's origin in the world frame"),
    sf::param_double("y", "m", "0", -1e4, 1e4, "the base link's origin in the world frame"),
    sf::param_double("z", "m", "0", -1e4, 1e4, "the base link's origin in the world frame"),
    sf::param_double("roll", "rad", "0", -7, 7, "the base link's turn in the world frame, about x (URDF rpy)"),
    sf::param_double("pitch", "rad", "0", -7, 7, "the base link's turn in the world frame, about y (URDF rpy)"),
    sf::param_double("yaw", "rad", "0", -7, 7, "the base link's turn in the world frame, about z (URDF rpy)"),
};

class Global : public sf::Node {
 public:
  Global(const sf::Params& p, const sf_robot& r) {
    t_[0] = p.num("x"), t_[1] = p.num("y"), t_[2] = p.num("z");
    const sf::est::Mat3 rot = sf::est::rpy_matrix(p.num("roll"), p.num("pitch"), p.num("yaw"));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r_[3 * i + j] = rot(i, j);
    identity_ =
        t_[0] == 0 && t_[1] == 0 && t_[2] == 0 && p.num("roll") == 0 && p.num("pitch") == 0 && p.num("yaw") == 0;
    inputs_ = sf::channels::eecp_outputs();
    for (auto& c : sf::channels::joint_positions(r)) inputs_.push_back(c);
    outputs_ = inputs_;  // the same names, in the world frame (each shadows its input)
  }

  // In AVX2 or AVX-512 where the CPU has it (strainflow/simd.hpp).
  int process(sf_block& b) override {
    return sf::simd::run(simd_, [&]() SF_KERNEL { return place(b); });
  }

 private:
  SF_KERNEL int place(sf_block& b) {
    namespace ch = sf::channels;
    const size_t vectors = inputs_.size() / 3;
    for (size_t v = 0; v < vectors; ++v) {
      const double* in[3];
      double* out[3];
      for (size_t c = 0; c < 3; ++c)
        in[c] = sf::column(b, in_col(3 * v + c)), out[c] = sf::column(b, out_col(3 * v + c));
      if (identity_) {
        for (int c = 0; c < 3; ++c) std::memcpy(out[c], in[c], sizeof(double) * b.n);
        continue;
      }
      // The EECP's deflection and rotation are vectors: turned, not moved.
      const bool point = v != ch::kDeflection && v != ch::kRotation;
      const double tx = point ? t_[0] : 0, ty = point ? t_[1] : 0, tz = point ? t_[2] : 0;
      const double* __restrict x = in[0];
      const double* __restrict y = in[1];
      const double* __restrict z = in[2];
      double* __restrict ox = out[0];
      double* __restrict oy = out[1];
      double* __restrict oz = out[2];
      const double* m = r_;
      for (uint32_t i = 0; i < b.n; ++i) {
        ox[i] = (m[0] * x[i] + m[1] * y[i] + m[2] * z[i]) + tx;
        oy[i] = (m[3] * x[i] + m[4] * y[i] + m[5] * z[i]) + ty;
        oz[i] = (m[6] * x[i] + m[7] * y[i] + m[8] * z[i]) + tz;
      }
    }
    return SF_OK;
  }

  double t_[3] = {0, 0, 0};
  double r_[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  bool identity_ = true;
  sf::simd::Level simd_ = sf::simd::detect();
};

}  // namespace

STRAINFLOW_PLUGIN(Global, SF_KIND_STAGE, "global", "2.0", "transform",
                  "the robot's mounting in the world: the chain's EECP and joints from the base link's frame into a "
                  "world frame (x, y, z, roll, pitch, yaw of the base)",
                  kParams)
