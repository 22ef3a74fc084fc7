// SPDX-License-Identifier: Apache-2.0
// chain: rigid-body motion effects along the arm (docs/model.md section
// 5, eqs. 5.1-5.8). Link tip values and encoder angles to deflected joint 2, joint 3 and
// EECP positions and the EECP rotation, in the arm plane P.
#include <strainflow/channels.hpp>
#include <strainflow/estimation/chain.hpp>
#include <strainflow/estimation/kin_block.hpp>
#include <strainflow/estimation/kinematics.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/simd.hpp>

#include <algorithm>
#include <memory>
#include <vector>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_enum("variant", "superposition|exact", "superposition",
                   "superposition: the paper's first-order sum over sources; exact: rotations composed exactly"),
    sf::param_bool("actuators", "false",
                   "add the rotations of actuator stroke changes act_ab, act_de (off: the encoders see them)"),
};

// Any other arm (docs/robots.md): the chain of its URDF composed with its
// flexible links' tips (kinematics.hpp), straight into the base link's
// frame: the EECP's position, deflection and rotation (x .. rz, the names
// `global` gives the paper's arm) and each joint's deflected origin
// (p_<joint>_x ..).
class GeneralChain {
 public:
  GeneralChain(const sf_robot& r, bool exact)
      : chain_(sf::est::KinChain::of(r)),
        block_(chain_, kChunk),
        exact_(exact),
        positions_(sf::channels::joint_positions(r)),
        in_at_(chain_.moving() + sf::channels::kTipQuantities * chain_.flexible()),
        out_at_(9 + 3 * chain_.joints()) {}
  std::vector<std::string> inputs(const sf_robot& r) const {
    std::vector<std::string> in = sf::joint_channels(r);
    for (auto& c : sf::channels::all_tips(r)) in.push_back(c);
    return in;
  }
  std::vector<std::string> outputs() const {
    std::vector<std::string> out = sf::channels::eecp_outputs();
    out.insert(out.end(), positions_.begin(), positions_.end());
    return out;
  }
  // `in`, `out`: the columns in the order inputs() and outputs() list them.
  // In chunks of kChunk scans through the block kernel (kin_block.hpp:
  // KinChain's bits), in the CPU's widest kernels.
  void run(uint32_t n, const double* const* in, double* const* out, sf::simd::Level simd) {
    for (uint32_t first = 0; first < n; first += kChunk) {
      const uint32_t m = std::min(kChunk, n - first);
      for (size_t k = 0; k < in_at_.size(); ++k) in_at_[k] = in[k] + first;
      for (size_t k = 0; k < out_at_.size(); ++k) out_at_[k] = out[k] + first;
      const double* const* q = in_at_.data();
      block_.block(simd, exact_, m, q, q + chain_.moving(), out_at_.data());
    }
  }

 private:
  static constexpr uint32_t kChunk = 128;  // its scratch stays near L1 (bench_kinematics: 128 is fastest)

  sf::est::KinChain chain_;
  sf::est::KinBlock block_;
  bool exact_;
  std::vector<std::string> positions_;  // p_<joint>_x .. for every joint
  std::vector<const double*> in_at_;    // the columns from a chunk's first scan
  std::vector<double*> out_at_;
};

class Chain : public sf::Node {
 public:
  Chain(const sf::Params& p, const sf_robot& r) {
    exact_ = p.str("variant") == "exact";
    actuators_ = p.flag("actuators");
    sf_paper_arm arm;
    if (sf::paper_arm_of(r, arm).empty()) {
      paper_arm(arm);
      return;
    }
    if (actuators_)
      throw sf::ParamError("actuators", "true takes the paper's arm only, so far; this arm's encoders must see them");
    general_ = std::make_unique<GeneralChain>(r, exact_);
    inputs_ = general_->inputs(r);
    outputs_ = general_->outputs();
  }

  void bind(const sf_binding& b) override {
    Node::bind(b);
    if (!general_) trig_.resize(4 * kStride);  // scratch, allocated before start
    in_.resize(inputs_.size());
    out_.resize(outputs_.size());
  }

  int process(sf_block& b) override {
    if (general_) {
      for (size_t k = 0; k < in_.size(); ++k) in_[k] = sf::column(b, in_col(k));
      for (size_t k = 0; k < out_.size(); ++k) out_[k] = sf::column(b, out_col(k));
      general_->run(b.n, in_.data(), out_.data(), simd_);
      return SF_OK;
    }
    // One loop per variant, so that each inlines into straight-line code.
    if (exact_) return actuators_ ? run<true, true>(b) : run<true, false>(b);
    return actuators_ ? run<false, true>(b) : run<false, false>(b);
  }

 private:
  // The paper's arm: its own chain (chain.hpp), in the arm plane P.
  void paper_arm(const sf_paper_arm& robot) {
    geom_ = sf::est::ChainGeometry::from(robot);
    if (actuators_ && (robot.act_ab.a <= 0 || robot.act_de.a <= 0))
      throw sf::ParamError("actuators", "true needs actuators.ab and actuators.de in the robot file");
    inputs_ = {"shoulder", "elbow"};
    for (auto& s : sf::channels::all_tips()) inputs_.push_back(s);
    if (actuators_)
      for (auto& s : sf::channels::actuators()) inputs_.push_back(s);
    outputs_ = sf::channels::chain_outputs();
  }

  template <bool Exact, bool Actuators>
  int run(sf_block& b) {
    namespace ch = sf::channels;
    Columns c;
    c.sh = sf::column(b, in_col(kInShoulder));
    c.el = sf::column(b, in_col(kInElbow));
    for (int k = 0; k < ch::kTipChannels; ++k) c.tip[k] = sf::column(b, in_col(kInTips + k));
    c.ab = Actuators ? sf::column(b, in_col(kInActuators)) : nullptr;
    c.de = Actuators ? sf::column(b, in_col(kInActuators + 1)) : nullptr;
    for (int k = 0; k < ch::kChainOutputs; ++k) c.out[k] = sf::column(b, out_col(k));
    // Trigonometry for the whole block first, into column scratch: this
    // loop vectorizes.
    const uint32_t n = b.n;
    c.c1 = trig_.data();
    c.s1 = c.c1 + kStride;
    c.c2 = c.s1 + kStride;
    c.s2 = c.c2 + kStride;
    for (uint32_t i = 0; i < n; ++i) {
      sf::est::sincos_fast(c.sh[i], c.s1[i], c.c1[i]);
      sf::est::sincos_fast(c.sh[i] + c.el[i], c.s2[i], c.c2[i]);
    }
    if constexpr (Exact && !Actuators) {
      // A block whose tip rotations are all small (every block of a real
      // arm: milliradians) runs the exact chain without a branch, which
      // vectorizes, in the CPU's widest kernels; the same bits.
      const double* const* t = c.tip;
      const double m0 = geom_.m.x(), m1 = geom_.m.y(), m2 = geom_.m.z();
      const double *r2x = t[ch::kTipTx], *r2y = t[ch::kTipTy], *r2z = t[ch::kTipTz];
      const double* const* t3 = t + ch::kTipQuantities;
      const double *r3x = t3[ch::kTipTx], *r3y = t3[ch::kTipTy], *r3z = t3[ch::kTipTz];
      int large = 0;  // scans that are not small (a NaN counts)
      for (uint32_t i = 0; i < n; ++i) {
        const double x = m0 * r2x[i], y = m1 * r2y[i], z = m2 * r2z[i];
        large += !(x * x + y * y + z * z < sf::est::kSmallTip2) |
                 !(r3x[i] * r3x[i] + r3y[i] * r3y[i] + r3z[i] * r3z[i] < sf::est::kSmallTip2);
      }
      if (large == 0) return sf::simd::run(simd_, [&]() SF_KERNEL { return scans<true, false, true>(c, n); });
    }
    if constexpr (!Exact && !Actuators)  // no branch in it: always the widest kernels
      return sf::simd::run(simd_, [&]() SF_KERNEL { return scans<false, false, false>(c, n); });
    return scans<Exact, Actuators, false>(c, n);
  }

  // A block's columns: the inputs, the outputs and the trigonometry scratch.
  struct Columns {
    const double *sh = nullptr, *el = nullptr, *ab = nullptr, *de = nullptr;
    const double* tip[sf::channels::kTipChannels] = {};
    double* out[sf::channels::kChainOutputs] = {};
    double *c1 = nullptr, *s1 = nullptr, *c2 = nullptr, *s2 = nullptr;
  };

  template <bool Exact, bool Actuators, bool Small>
  SF_KERNEL int scans(const Columns& c, uint32_t n) {
    namespace ch = sf::channels;
    const double ce = std::cos(geom_.ee_angle), se = std::sin(geom_.ee_angle);
    const double* const* t2 = c.tip;
    const double* const* t3 = c.tip + ch::kTipQuantities;
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC ivdep  // the columns never overlap: no runtime alias checks (too many for GCC to version)
#endif
    for (uint32_t i = 0; i < n; ++i) {
      sf::est::ChainInput in;
      // Local tip values: (u, v, w) and (thx, thy, thz) per link.
      in.d2 = {t2[ch::kTipU][i], t2[ch::kTipV][i], t2[ch::kTipW][i]};
      in.r2 = {t2[ch::kTipTx][i], t2[ch::kTipTy][i], t2[ch::kTipTz][i]};
      in.d3 = {t3[ch::kTipU][i], t3[ch::kTipV][i], t3[ch::kTipW][i]};
      in.r3 = {t3[ch::kTipTx][i], t3[ch::kTipTy][i], t3[ch::kTipTz][i]};
      if constexpr (Actuators) {
        in.dphi_ab = sf::est::actuator_dphi(geom_.ab, c.sh[i], c.ab[i]);
        in.dphi_de = sf::est::actuator_dphi(geom_.de, c.el[i], c.de[i]);
      }
      sf::est::Angles a;
      a.phi1 = c.sh[i];
      a.phi2 = c.sh[i] + c.el[i];
      a.phi3 = a.phi2 + geom_.ee_angle;
      a.c1 = c.c1[i], a.s1 = c.s1[i], a.c2 = c.c2[i], a.s2 = c.s2[i];
      a.c3 = c.c2[i] * ce - c.s2[i] * se;  // phi3 = phi2 + the wrist's constant angle
      a.s3 = c.s2[i] * ce + c.c2[i] * se;
      sf::est::ChainOutput o;
      if constexpr (Exact)
        o = sf::est::chain_exact<Small>(geom_, in, a);
      else
        o = sf::est::chain_superposition(geom_, in, a);
      const sf::est::Vec3* v[ch::kChainVectors];
      v[ch::kP2] = &o.p2, v[ch::kP3] = &o.p3, v[ch::kP4] = &o.p4;
      v[ch::kDp2] = &o.dp2, v[ch::kDp3] = &o.dp3, v[ch::kDp4] = &o.dp4, v[ch::kOmega] = &o.omega;
      for (int k = 0; k < ch::kChainVectors; ++k)
        for (int d = 0; d < 3; ++d) c.out[3 * k + d][i] = (*v[k])[d];
    }
    return SF_OK;
  }

  // Positions in inputs_, as the constructor lists them.
  static constexpr int kInShoulder = 0, kInElbow = 1, kInTips = 2;
  static constexpr int kInActuators = kInTips + sf::channels::kTipChannels;
  static constexpr size_t kMaxBlock = 65536;        // the graph's block_size limit
  static constexpr size_t kStride = kMaxBlock + 8;  // not a power of two: no cache-set aliasing
  sf::est::ChainGeometry geom_;
  std::vector<double> trig_;               // cos, sin of phi1 and phi2 for a block
  std::unique_ptr<GeneralChain> general_;  // an arm not of the paper's shape
  std::vector<const double*> in_;
  std::vector<double*> out_;
  bool exact_ = false, actuators_ = false;
  sf::simd::Level simd_ = sf::simd::detect();
};

}  // namespace

STRAINFLOW_PLUGIN(
    Chain, SF_KIND_STAGE, "chain", "1.0", "kinematics",
    "rigid-body motion effects: link tip values to joint and EECP positions and rotation in P (docs/model.md 5)",
    kParams)
