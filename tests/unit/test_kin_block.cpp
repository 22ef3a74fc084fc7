// SPDX-License-Identifier: Apache-2.0
// The chain for any arm over a block of scans (kin_block.hpp) against
// KinChain scan by scan: the same bits, for both variants, in every kernel
// copy this CPU runs, on the repository's arms and on random ones (turned,
// pinned, prismatic and fixed joints, an EECP on a flexible tip or not,
// actuators or not).
// Built as the chain plugin is, without Eigen's own SIMD packets: KinChain
// is the reference the plugin's results are, compared as the plugin has it.
#include <gtest/gtest.h>
#include <strainflow/estimation/kin_block.hpp>
#include <strainflow/simd.hpp>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"

using namespace sf::est;
namespace ch = sf::channels;

namespace {

constexpr uint32_t kScans = 200;

// A random serial arm: `flex` flexible links, each a joint's child.
KinChain random_arm(std::mt19937& rng, int flex) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::bernoulli_distribution coin(0.5);
  KinChain c;
  int f = -1;
  for (int k = 0; k < 2 * flex + 1; ++k) {
    const double xyz[3] = {0.3 * u(rng), 0.1 * u(rng), 0.1 * u(rng)};
    const double zero[3] = {0, 0, 0};
    const double rpy[3] = {0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng)};
    Vec3 a(u(rng), u(rng), u(rng));
    a.normalize();
    const double axis[3] = {a.x(), a.y(), a.z()};
    const KinJoint::Type type = k % 4 == 3 ? KinJoint::kPrismatic : k % 5 == 4 ? KinJoint::kFixed : KinJoint::kRevolute;
    c.add_joint(type, xyz, coin(rng) ? rpy : zero, axis, f, type == KinJoint::kRevolute && f >= 0 && coin(rng));
    f = k % 2 == 0 && static_cast<int>(c.flexible()) < flex ? c.add_flexible(1.0 + 0.5 * u(rng)) : -1;
  }
  const double off[3] = {0.1, 0.05 * u(rng), 0};
  c.set_eecp(off, f);
  // Actuators on some revolute joints, two on one of them now and then.
  const std::vector<KinJoint>& js = c.joint_list();
  for (size_t k = 0; k < js.size(); ++k)
    if (js[k].type == KinJoint::kRevolute && coin(rng)) {
      const sf_actuator_geometry g{0.4 + 0.1 * u(rng), 0.3 + 0.1 * u(rng), 1.6 + 0.3 * u(rng), coin(rng) ? 1.0 : -1.0};
      c.add_actuator(k, g);
      if (coin(rng) && coin(rng)) c.add_actuator(k, g);
    }
  return c;
}

struct Columns {
  std::vector<std::vector<double>> q, tips, strokes, out;
  std::vector<const double*> in_ptr, stroke_ptr;
  std::vector<double*> out_ptr;
  Columns(const KinChain& c, std::mt19937& rng, double tip_scale) {
    std::uniform_real_distribution<double> ang(-3, 3), small(-tip_scale, tip_scale), stroke(-0.003, 0.003);
    q.assign(c.moving(), std::vector<double>(kScans));
    tips.assign(ch::kTipQuantities * c.flexible(), std::vector<double>(kScans));
    strokes.assign(c.actuated(), std::vector<double>(kScans));
    out.assign(9 + 3 * c.joints(), std::vector<double>(kScans, -1));
    for (auto& col : q)
      for (double& v : col) v = ang(rng);
    for (auto& col : tips)
      for (double& v : col) v = small(rng);
    for (auto& col : strokes)
      for (double& v : col) v = stroke(rng);
    for (auto& col : q) in_ptr.push_back(col.data());
    for (auto& col : tips) in_ptr.push_back(col.data());
    for (auto& col : strokes) stroke_ptr.push_back(col.data());
    for (auto& col : out) out_ptr.push_back(col.data());
  }
  const double* const* tip_ptr() const { return in_ptr.data() + q.size(); }
};

// KinChain's values for scan i, in the block's column order.
std::vector<double> scalar(const KinChain& c, const Columns& k, uint32_t i, bool exact) {
  std::vector<double> qv;
  for (auto& col : k.q) qv.push_back(col[i]);
  std::vector<Vec3> d, r;
  for (size_t f = 0; f < c.flexible(); ++f) {
    const auto& t = k.tips;
    const size_t b = ch::kTipQuantities * f;
    d.emplace_back(t[b + ch::kTipU][i], t[b + ch::kTipV][i], t[b + ch::kTipW][i]);
    r.emplace_back(t[b + ch::kTipTx][i], t[b + ch::kTipTy][i], t[b + ch::kTipTz][i]);
  }
  std::vector<double> st;
  for (auto& col : k.strokes) st.push_back(col[i]);
  KinChain::Output o;
  const KinChain::Input in{qv.data(), d.data(), r.data(), st.data()};
  exact ? c.exact(in, o) : c.superposition(in, o);
  std::vector<double> v;
  for (const Vec3* x : {&o.eecp, &o.deflection, &o.rotation})
    for (int j = 0; j < 3; ++j) v.push_back((*x)[j]);
  for (const Vec3& j : o.joint)
    for (int a = 0; a < 3; ++a) v.push_back(j[a]);
  return v;
}

std::vector<sf::simd::Level> levels() {
  std::vector<sf::simd::Level> l = {sf::simd::Level::kBaseline};
#ifdef SF_SIMD_X86
  if (__builtin_cpu_supports("avx2")) l.push_back(sf::simd::Level::kAvx2);
  if (__builtin_cpu_supports("avx512f")) l.push_back(sf::simd::Level::kAvx512);
#endif
  return l;
}

// Every output of every scan, bit for bit (memcmp: a NaN or -0 counts):
// exact with tips within Exp's series (small) and with tips to 0.3 rad,
// where each scan chooses its form; the superposition.
void expect_same_bits(const KinChain& c, const std::string& what, std::mt19937& rng) {
  for (const int variant : {0, 1, 2})
    for (const sf::simd::Level level : levels()) {
      const bool exact = variant < 2, small = variant == 0;
      Columns k(c, rng, variant == 1 ? 0.3 : 0.015);
      KinBlock b(c, kScans);
      ASSERT_EQ(b.small(kScans, k.tip_ptr()), variant != 1) << what;
      b.block(level, exact, kScans, k.in_ptr.data(), k.tip_ptr(), k.out_ptr.data(), k.stroke_ptr.data());
      int differ = 0;
      for (uint32_t i = 0; i < kScans; ++i) {
        const std::vector<double> want = scalar(c, k, i, exact);
        ASSERT_EQ(want.size(), k.out.size());
        for (size_t col = 0; col < want.size(); ++col)
          if (std::memcmp(&want[col], &k.out[col][i], sizeof(double)) != 0 && differ++ < 3)
            ADD_FAILURE() << what << (exact ? small ? " exact, small tips" : " exact, large tips" : " superposition")
                          << " (" << sf::simd::name(level) << "): scan " << i << ", column " << col << ": "
                          << k.out[col][i] << " against KinChain's " << want[col];
      }
      EXPECT_EQ(differ, 0) << what;
    }
}

TEST(KinBlock, TheRepositorysArmsGiveKinChainsBits) {
  std::mt19937 rng(5);
  const std::string dir = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/";
  for (const char* name : {"excavator_boom.yaml", "planar_two_link.yaml", "unlv_three_link_urdf.yaml",
                           "ur_style_arm.yaml", "bench_solid_arm.yaml"}) {
    const sf::RobotAbi abi(sf::load_robot_model(dir + name));
    expect_same_bits(KinChain::of(abi.robot()), name, rng);
    if (abi.robot().n_actuators > 0)
      expect_same_bits(KinChain::of(abi.robot(), true), std::string(name) + " with its actuators", rng);
  }
}

// A joint that mimics another (URDF <mimic>) takes no input: the bench
// arm with pitch_2 = -1.5 pitch_1 + 0.2 is that arm with pitch_2's value
// given, to the bit, and KinBlock gives KinChain's bits on it.
TEST(KinBlock, AMimicJointTakesItsMastersValue) {
  std::mt19937 rng(13);
  sf::RobotModel m =
      sf::load_robot_model(std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/bench_solid_arm.yaml");
  const sf::RobotAbi plain(m);
  m.chain[2].mimic = "pitch_1", m.chain[2].mimic_multiplier = -1.5, m.chain[2].mimic_offset = 0.2;
  m.chain[2].channel.clear();
  const sf::RobotAbi mimic(m);
  const KinChain c = KinChain::of(mimic.robot()), p = KinChain::of(plain.robot());
  ASSERT_EQ(c.moving(), 2u);
  ASSERT_EQ(p.moving(), 3u);
  expect_same_bits(c, "the bench arm with a mimic", rng);
  std::uniform_real_distribution<double> ang(-1, 1), small(-0.01, 0.01);
  for (int trial = 0; trial < 50; ++trial) {
    const double q[2] = {ang(rng), ang(rng)}, full[3] = {q[0], q[1], -1.5 * q[1] + 0.2};
    std::vector<Vec3> d(2), r(2);
    for (size_t f = 0; f < 2; ++f)
      d[f] = {small(rng), small(rng), small(rng)}, r[f] = {small(rng), small(rng), small(rng)};
    for (const bool exact : {true, false}) {
      KinChain::Output a, b;
      exact ? c.exact({q, d.data(), r.data()}, a) : c.superposition({q, d.data(), r.data()}, a);
      exact ? p.exact({full, d.data(), r.data()}, b) : p.superposition({full, d.data(), r.data()}, b);
      EXPECT_EQ(std::memcmp(a.eecp.data(), b.eecp.data(), sizeof(double) * 3), 0);
      EXPECT_EQ(std::memcmp(a.rotation.data(), b.rotation.data(), sizeof(double) * 3), 0);
    }
  }
}

TEST(KinBlock, RandomArmsGiveKinChainsBits) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 12; ++trial) {
    const KinChain c = random_arm(rng, 1 + trial % 6);
    expect_same_bits(c, "random arm " + std::to_string(trial) + " (" + std::to_string(c.joints()) + " joints)", rng);
  }
}

// A tip turned past the series' range (or a NaN) takes the block off the
// series-only kernel: small() says so for the block.
TEST(KinBlock, ATipTurnedFarOrNotANumberIsNotSmall) {
  std::mt19937 rng(9);
  const sf::RobotAbi abi(
      sf::load_robot_model(std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/planar_two_link.yaml"));
  const KinChain c = KinChain::of(abi.robot());
  Columns k(c, rng, 0.015);
  KinBlock b(c, kScans);
  EXPECT_TRUE(b.small(kScans, k.tip_ptr()));
  k.tips[ch::kTipTy][77] = 0.04;  // |r|^2 = 1.6e-3 > 1e-3
  EXPECT_FALSE(b.small(kScans, k.tip_ptr()));
  k.tips[ch::kTipTy][77] = std::nan("");
  EXPECT_FALSE(b.small(kScans, k.tip_ptr()));
  k.tips[ch::kTipTy][77] = 0.001;
  EXPECT_TRUE(b.small(kScans, k.tip_ptr()));
}

}  // namespace
