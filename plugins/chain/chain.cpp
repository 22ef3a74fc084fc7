// SPDX-License-Identifier: Apache-2.0
// chain: rigid-body motion effects along the arm (docs/model.md section 5,
// docs/robots.md "The chain"): the joints' values and every flexible
// link's tip values to the EECP's position, deflection and rotation vector
// (x .. rz) and each joint's deflected origin (p_<joint>_x ..), in the
// base link's frame, for any arm: its URDF's chain composed with its
// flexible links' tips (kinematics.hpp), a block at a time (kin_block.hpp).
#include <strainflow/channels.hpp>
#include <strainflow/estimation/kin_block.hpp>
#include <strainflow/estimation/kinematics.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/simd.hpp>

#include <algorithm>
#include <vector>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_enum("variant", "superposition|exact", "superposition",
                   "superposition: the paper's first-order sum over sources; exact: rotations composed exactly"),
    sf::param_bool("actuators", "false",
                   "add the turns of the robot's actuators' stroke changes act_<name> (off: the encoders see them)"),
};

class Chain : public sf::Node {
 public:
  Chain(const sf::Params& p, const sf_robot& r)
      : exact_(p.str("variant") == "exact"),
        actuators_(p.flag("actuators")),
        chain_(of(r, actuators_)),
        block_(chain_, kChunk),
        in_at_(chain_.moving() + sf::channels::kTipQuantities * chain_.flexible() + chain_.actuated()),
        out_at_(9 + 3 * chain_.joints()) {
    inputs_ = sf::joint_channels(r);
    for (auto& c : sf::channels::all_tips(r)) inputs_.push_back(c);
    if (actuators_)
      for (auto& c : sf::actuator_channels(r)) inputs_.push_back(c);
    outputs_ = sf::channels::eecp_outputs();
    for (auto& c : sf::channels::joint_positions(r)) outputs_.push_back(c);
    const std::vector<int> input = sf::joint_inputs(r);
    for (uint32_t k = 0; k < r.n_joints; ++k) {
      Limit l{static_cast<size_t>(input[k]), 0, 0};
      if (input[k] >= 0 && sf::limits_of(r, *sf_robot_joint(&r, k), l.lower, l.upper)) limits_.push_back(l);
    }
  }

  // In chunks of kChunk scans through the block kernel, in the CPU's
  // widest kernels (strainflow/simd.hpp).
  int process(sf_block& b) override {
    const size_t tips = chain_.moving(), strokes = tips + sf::channels::kTipQuantities * chain_.flexible();
    for (uint32_t first = 0; first < b.n; first += kChunk) {
      const uint32_t m = std::min(kChunk, b.n - first);
      for (size_t k = 0; k < in_at_.size(); ++k) in_at_[k] = sf::column(b, in_col(k)) + first;
      for (size_t k = 0; k < out_at_.size(); ++k) out_at_[k] = sf::column(b, out_col(k)) + first;
      const double* const* in = in_at_.data();
      block_.block(simd_, exact_, m, in, in + tips, out_at_.data(), in + strokes);
    }
    // A joint reading outside its URDF limits (NaN included) flags the
    // scan: a branch-free pass per limited joint, in the widest kernels.
    if (!limits_.empty())
      sf::simd::run(simd_, [&]() SF_KERNEL {
        uint32_t* __restrict flags = sf::flag_column(b, binding_.flag_col);
        for (const Limit& l : limits_) {
          const double* __restrict q = sf::column(b, in_col(l.moving));
          const double lo = l.lower, hi = l.upper;
          for (uint32_t i = 0; i < b.n; ++i)
            flags[i] |= static_cast<uint32_t>(!(q[i] >= lo) | !(q[i] <= hi)) * SF_FLAG_JOINT_LIMIT;
        }
        return 0;
      });
    return SF_OK;
  }

 private:
  static constexpr uint32_t kChunk = 128;  // its scratch stays near L1 (bench_kinematics: 128 is fastest)

  // The robot's chain; with its actuators when asked, each of which must
  // have its geometry (a robot file in the paper's form lists ab and de
  // whether it gives them or not).
  static sf::est::KinChain of(const sf_robot& r, bool actuators) {
    if (actuators) {
      if (r.n_actuators == 0)
        throw sf::ParamError("actuators", "true needs actuators in the robot file (docs/robots.md); it has none");
      for (const sf_actuator* a : sf::actuators(r))
        if (!(a->geometry.a > 0 && a->geometry.b > 0))
          throw sf::ParamError("actuators", std::string("true needs actuator '") + a->name +
                                                "''s geometry (a, b > 0) in the robot file; it has none");
    }
    return sf::est::KinChain::of(r, actuators);
  }

  struct Limit {
    size_t moving;  // the joint's index among the moving joints: its input column
    double lower, upper;
  };
  std::vector<Limit> limits_;  // the moving joints with URDF limits
  bool exact_, actuators_;
  sf::est::KinChain chain_;
  sf::est::KinBlock block_;
  std::vector<const double*> in_at_;  // the columns from a chunk's first scan, in inputs_' order
  std::vector<double*> out_at_;
  sf::simd::Level simd_ = sf::simd::detect();
};

}  // namespace

STRAINFLOW_PLUGIN(Chain, SF_KIND_STAGE, "chain", "2.0", "kinematics",
                  "rigid-body motion effects: joint and link tip values to the EECP's position, deflection and "
                  "rotation and each joint's deflected origin, in the base link's frame (docs/model.md 5)",
                  kParams)
