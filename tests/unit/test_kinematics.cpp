// SPDX-License-Identifier: Apache-2.0
// The chain for any arm (kinematics.hpp) against the paper's arm's own
// chain, a planar two-link frame's closed-form tip deflection under a tip
// load, the simulator's independent composition of Eigen isometries from
// the URDF's definitions (sim_arm_chain.hpp), hand-worked rigid motions, and
// the EECP's rotation vector against turns built by Eigen's AngleAxis.
#include <gtest/gtest.h>
#include <strainflow/estimation/chain.hpp>
#include <strainflow/estimation/kinematics.hpp>

#include <array>
#include <cmath>
#include <map>
#include <random>

#include "daq_drivers/sim/sim_arm_chain.hpp"
#include "formats/ros2/ros2_frames.hpp"
#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"
#include "tests/support/test_support.hpp"

using namespace sf::est;

namespace {

const std::string kRobots = std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/";

// The general chain of a robot, from its description as plugins get it.
KinChain chain_of(const sf::RobotModel& m) { return KinChain::of(sf::RobotAbi(m).robot()); }

void expect_vec(const Vec3& got, const Vec3& want, double tol, const std::string& what) {
  EXPECT_LE((got - want).norm(), tol) << what << ": got " << got.transpose() << ", want " << want.transpose();
}

TEST(Kinematics, PaperArmFromItsUrdfIsThePapersChain) {
  const sf::RobotModel m = sf::load_robot_model(kRobots + "unlv_three_link_urdf.yaml");
  const sf_paper_arm robot = sf::load_paper_arm(kRobots + "unlv_three_link_urdf.yaml");
  const sf::RobotAbi abi(m);
  const ChainGeometry g = ChainGeometry::from(robot);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-1.5, 1.5), small(-0.02, 0.02), stroke(-0.002, 0.002);
  for (int trial = 0; trial < 400; ++trial) {
    // Half the trials with the cylinders' strokes (eq. 5.2: ab turns the
    // shoulder, de the elbow).
    const bool actuators = trial % 2 == 1;
    const KinChain c = KinChain::of(abi.robot(), actuators);
    const double yaw = ang(rng);
    ChainInput in;
    in.shoulder = ang(rng);
    in.elbow = ang(rng);
    in.d2 = {small(rng), small(rng), small(rng)}, in.r2 = {small(rng), small(rng), small(rng)};
    in.d3 = {small(rng), small(rng), small(rng)}, in.r3 = {small(rng), small(rng), small(rng)};
    const double strokes[2] = {stroke(rng), stroke(rng)};
    if (actuators) {
      in.dphi_ab = actuator_dphi(robot.act_ab, in.shoulder, strokes[0]);
      in.dphi_de = actuator_dphi(robot.act_de, in.elbow, strokes[1]);
    }
    const double q[3] = {yaw, in.shoulder, in.elbow};
    const Vec3 d[2] = {in.d2, in.d3}, r[2] = {in.r2, in.r3};
    const Mat3 ry = rot_y(yaw);  // the paper's chain is in P; this one in G
    KinChain::Output o;
    c.exact({q, d, r, strokes}, o);
    const ChainOutput e = chain_exact(g, in);
    expect_vec(o.eecp, ry * e.p4, 1e-12, "exact EECP");
    expect_vec(o.deflection, ry * e.dp4, 1e-12, "exact deflection");
    expect_vec(o.rotation, ry * e.omega, 1e-12, "exact rotation");
    expect_vec(o.joint[2], ry * e.p2, 1e-12, "exact elbow");
    expect_vec(o.joint[3], ry * e.p3, 1e-12, "exact wrist");
    c.superposition({q, d, r, strokes}, o);
    const ChainOutput s = chain_superposition(g, in);
    expect_vec(o.eecp, ry * s.p4, 1e-12, "superposition EECP");
    expect_vec(o.deflection, ry * s.dp4, 1e-12, "superposition deflection");
    expect_vec(o.rotation, ry * s.omega, 1e-12, "superposition rotation");
    expect_vec(o.joint[3], ry * s.p3, 1e-12, "superposition wrist");
  }
}

// A planar frame of two cantilevers, straight out along +x, a tip load F
// toward -y at the second's end. Beam theory: link 2 is a cantilever,
// v2 = -F L2^3 / 3EI2, th2 = -F L2^2 / 2EI2; link 1 carries the shear F
// and the moment F L2 at its tip, v1 = -F L1^3 / 3EI1 - F L2 L1^2 / 2EI1,
// th1 = -F L1^2 / 2EI1 - F L2 L1 / EI1. The tip moves by v1 + th1 L2 + v2
// when the elbow passes link 1's tip rotation on (rigid), by v1 + v2 when
// it is a pin about z (which is what `pinned` models: its encoder then
// reads link 2 against the base's frame, not against link 1's tip).
TEST(Kinematics, PlanarTwoLinkTipLoadIsTheFramesClosedForm) {
  const double L1 = 0.6, L2 = 0.45, EI1 = 1.2e3, EI2 = 0.8e3, F = 20;
  const double v2 = -F * L2 * L2 * L2 / (3 * EI2), th2 = -F * L2 * L2 / (2 * EI2);
  const double v1 = -F * L1 * L1 * L1 / (3 * EI1) - F * L2 * L1 * L1 / (2 * EI1);
  const double th1 = -F * L1 * L1 / (2 * EI1) - F * L2 * L1 / EI1;
  for (const bool pinned : {false, true}) {
    KinChain c;
    const double zero[3] = {0, 0, 0}, z[3] = {0, 0, 1}, elbow[3] = {L1, 0, 0}, tip[3] = {L2, 0, 0};
    const int f1 = c.add_flexible(L1), f2 = c.add_flexible(L2);
    c.add_joint(KinJoint::kRevolute, zero, zero, z, -1, false);
    c.add_joint(KinJoint::kRevolute, elbow, zero, z, f1, pinned);
    c.set_eecp(tip, f2);
    const double q[2] = {0, 0};
    const Vec3 d[2] = {Vec3(0, v1, 0), Vec3(0, v2, 0)}, r[2] = {Vec3(0, 0, th1), Vec3(0, 0, th2)};
    KinChain::Output s, e;
    c.superposition({q, d, r}, s);
    const double want = v1 + (pinned ? 0 : th1 * L2) + v2;
    EXPECT_NEAR(s.deflection.y(), want, 1e-15) << (pinned ? "pinned" : "rigid");
    EXPECT_NEAR(s.deflection.x(), 0, 1e-15);
    EXPECT_NEAR(s.rotation.z(), (pinned ? 0 : th1) + th2, 1e-15);
    // Exact: the same to first order; the rest is second order (|th| ~
    // 0.06 here, so within th^2 L).
    c.exact({q, d, r}, e);
    EXPECT_NEAR(e.deflection.y(), want, 0.5 * th1 * th1 * (L1 + L2));
    EXPECT_LT(std::abs(e.deflection.x()), 2 * th1 * th1 * (L1 + L2));
  }
}

TEST(Kinematics, AnyArmIsTheCompositionOfItsUrdfTransforms) {
  for (const char* name : {"excavator_boom.yaml", "planar_two_link.yaml", "unlv_three_link_urdf.yaml", "offset",
                           "ur_style_arm.yaml", "bench_solid_arm.yaml", "pinned beam"}) {
    const bool offset = std::string(name) == "offset", pinned = std::string(name) == "pinned beam";
    sf::RobotModel m = sf::load_robot_model(kRobots + (offset   ? "excavator_boom.yaml"
                                                       : pinned ? "bench_solid_arm.yaml"
                                                                : name));
    // Beams along +z and -y of their links (the UR-style arm's, the bench
    // arm's), and one of them pinned at its tip: the chain composes them
    // in their beams' frames, the simulator turns their tips into the
    // links' frames.
    if (pinned) m.flexible[0].pinned = true;
    if (offset) {
      // The stick's pin off the boom's axis, and the EECP on the flexible
      // stick itself, 0.2 m beside its tip: the rigid offsets turn with
      // the tips.
      m.chain[2].xyz[1] = 0.05, m.chain[2].xyz[2] = 0.10;
      m.chain.resize(3);
      m.eecp_link = m.chain[2].child;
      m.eecp_offset[0] = 1.3, m.eecp_offset[1] = 0.2, m.eecp_offset[2] = 0;
    }
    const KinChain c = chain_of(m);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> ang(-1.2, 1.2), small(-0.03, 0.03);
    for (int trial = 0; trial < 100; ++trial) {
      std::vector<double> q(c.moving());
      for (double& v : q) v = ang(rng);
      std::vector<Vec3> d(c.flexible()), r(c.flexible());
      for (size_t f = 0; f < c.flexible(); ++f) {
        d[f] = {small(rng), small(rng), small(rng)};
        r[f] = {small(rng), small(rng), small(rng)};
      }
      // The simulator's own composition of the URDF's transforms
      // (sim_arm_chain.hpp), deflected and nominal.
      const sf::RobotAbi abi(m);
      const Eigen::Isometry3d t = sf::sim::compose_arm(abi.robot(), q, d.data(), r.data()).eecp;
      const Eigen::Isometry3d nominal = sf::sim::compose_arm(abi.robot(), q, nullptr, nullptr).eecp;
      KinChain::Output o;
      c.exact({q.data(), d.data(), r.data()}, o);
      expect_vec(o.eecp, t.translation(), 1e-12, std::string(name) + " EECP");
      expect_vec(o.deflection, t.translation() - nominal.translation(), 1e-12, std::string(name) + " deflection");
      const Eigen::AngleAxisd turn(t.linear() * nominal.linear().transpose());
      expect_vec(o.rotation, turn.angle() * turn.axis(), 1e-12, std::string(name) + " rotation");
      // First order agrees with exact to second order in the tip values:
      // halving them quarters the difference.
      KinChain::Output s, e2, s2;
      c.superposition({q.data(), d.data(), r.data()}, s);
      std::vector<Vec3> dh(d), rh(r);
      for (size_t f = 0; f < c.flexible(); ++f) dh[f] /= 2, rh[f] /= 2;
      c.exact({q.data(), dh.data(), rh.data()}, e2);
      c.superposition({q.data(), dh.data(), rh.data()}, s2);
      const double err = (s.deflection - o.deflection).norm(), err2 = (s2.deflection - e2.deflection).norm();
      if (err > 1e-9) {
        EXPECT_GT(err / err2, 3.5) << name;
        EXPECT_LT(err / err2, 4.5) << name;
      }
    }
  }
}

// The ros2 sink's tf tree composes, edge by edge from the world, to every
// URDF link's frame as the simulator composes it (the links' own frames,
// not their beams', where a beam runs along +z or -y of its link) and to
// the EECP.
TEST(Kinematics, TheTfTreeGivesEveryLinksFrameWhereverItsBeamRuns) {
  for (const char* name : {"ur_style_arm.yaml", "bench_solid_arm.yaml", "unlv_three_link_urdf.yaml"}) {
    const sf::RobotAbi abi(sf::load_robot_model(kRobots + name));
    const sf_robot& r = abi.robot();
    const sf::ros2::AnyArmTf tf(r, "world", "eecp");
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> ang(-1.2, 1.2), small(-0.02, 0.02);
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> q;
      for (uint32_t k = 0; k < r.n_joints; ++k)
        if (sf_robot_joint(&r, k)->type != SF_JOINT_FIXED) q.push_back(ang(rng));
      std::vector<std::array<double, sf::channels::kTipQuantities>> tips(r.n_flexible);
      std::vector<Vec3> d(r.n_flexible), w(r.n_flexible);
      for (uint32_t f = 0; f < r.n_flexible; ++f) {
        for (double& v : tips[f]) v = small(rng);
        d[f] = {tips[f][0], tips[f][1], tips[f][2]};
        w[f] = {tips[f][3], tips[f][4], tips[f][5]};
      }
      std::vector<sf::ros2::Transform> out;
      tf.transforms(q.data(), tips.data(), out);
      ASSERT_EQ(out.size(), tf.edges().size());
      std::map<std::string, Eigen::Isometry3d> frame;
      frame["world"] = Eigen::Isometry3d::Identity();
      for (size_t e = 0; e < out.size(); ++e) {
        Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
        t.translate(out[e].t);
        t.rotate(out[e].q);
        frame[tf.edges()[e].child] = frame.at(tf.edges()[e].parent) * t;
      }
      const Eigen::Isometry3d base = frame.at(r.base_link);
      const sf::sim::ArmPose pose = sf::sim::compose_arm(r, q, d.data(), w.data());
      for (uint32_t k = 0; k < r.n_joints; ++k) {
        const Eigen::Isometry3d got = base.inverse() * frame.at(sf_robot_joint(&r, k)->child);
        expect_vec(got.translation(), pose.link[k].translation(), 1e-12, std::string(name) + " link origin");
        EXPECT_LT((got.linear() - pose.link[k].linear()).norm(), 1e-12) << name << " link " << k;
      }
      expect_vec((base.inverse() * frame.at("eecp")).translation(), pose.eecp.translation(), 1e-12,
                 std::string(name) + " EECP");
    }
  }
}

// An actuator's stroke by hand: a link of 1 m about +Z at the origin, the
// EECP at its end, a cylinder with A = B = 0.5 m at psi0 = 90 degrees. At
// joint angle q, psi = pi/2 + q, C = sqrt(A^2 + B^2 - 2AB cos psi) and a
// stroke change dC turns the link by dphi = C dC / (A B sin psi): the
// EECP goes to angle q + dphi on the unit circle (exact), or moves by
// dphi z x p (first order); both turn it by dphi about +Z.
TEST(Kinematics, AnActuatorsStrokeTurnsItsJointByTheLawOfCosines) {
  KinChain c;
  const double zero[3] = {0, 0, 0}, up[3] = {0, 0, 1}, off[3] = {1, 0, 0};
  c.add_joint(KinJoint::kRevolute, zero, zero, up, -1, false);
  c.set_eecp(off, -1);
  c.add_actuator(0, sf_actuator_geometry{0.5, 0.5, M_PI / 2, 1});
  const double q = 0.3, dC = 1e-3;
  const double psi = M_PI / 2 + q, C = std::sqrt(0.5 - 0.5 * std::cos(psi));
  const double dphi = C * dC / (0.25 * std::sin(psi));
  KinChain::Output o;
  c.exact({&q, nullptr, nullptr, &dC}, o);
  expect_vec(o.eecp, Vec3(std::cos(q + dphi), std::sin(q + dphi), 0), 1e-15, "exact EECP");
  expect_vec(o.deflection, Vec3(std::cos(q + dphi) - std::cos(q), std::sin(q + dphi) - std::sin(q), 0), 1e-15,
             "exact deflection");
  expect_vec(o.rotation, Vec3(0, 0, dphi), 1e-16, "exact rotation");  // from matrix entries
  c.superposition({&q, nullptr, nullptr, &dC}, o);
  expect_vec(o.deflection, dphi * Vec3(-std::sin(q), std::cos(q), 0), 1e-17, "first-order deflection");
  expect_vec(o.rotation, Vec3(0, 0, dphi), 0, "first-order rotation");
  EXPECT_THROW(c.add_actuator(1, sf_actuator_geometry{0.5, 0.5, 1, 1}), std::invalid_argument);  // no joint 1
}

// Rigid motions by hand: a prismatic joint moves the EECP along its axis;
// a revolute one about +Z by 90 degrees turns (1, 0, 0) into (0, 1, 0).
TEST(Kinematics, RigidArmsMoveAsTheirJointsSay) {
  KinChain c;
  const double zero[3] = {0, 0, 0}, up[3] = {0, 0, 1}, at[3] = {0, 0, 0.5}, off[3] = {1, 0, 0};
  c.add_joint(KinJoint::kPrismatic, zero, zero, up, -1, false);
  c.add_joint(KinJoint::kRevolute, at, zero, up, -1, false);
  c.set_eecp(off, -1);
  const double q[2] = {0.25, M_PI / 2};
  KinChain::Output o;
  c.exact({q, nullptr, nullptr}, o);
  expect_vec(o.eecp, Vec3(0, 1, 0.75), 1e-15, "EECP");
  expect_vec(o.deflection, Vec3::Zero(), 0, "deflection");
  expect_vec(o.joint[1], Vec3(0, 0, 0.75), 1e-15, "revolute joint");
}

// The EECP's rotation vector from its two frames: A = Exp(w) B, built by
// Eigen's AngleAxis from a known w, gives w back, by the series where the
// turn is small (every real arm) and by the closed form past it (to pi).
TEST(Kinematics, RotationBetweenTwoFramesIsTheTurnThatMakesOneTheOther) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mat3 b = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (const double angle : {0.0, 1e-9, 1e-4, 3e-3, 0.02, 0.0316, 0.04, 0.5, 2.0, 3.1}) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
      const Vec3 w = angle * axis;
      const Mat3 a = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * b;
      // Matrix entries round at 1e-16: so does the vector, about any angle.
      expect_vec(rotation_between(a, b), w, 1e-15, "turn of " + std::to_string(angle) + " rad");
      const bool series = rel_small(rel_turn(a.data(), b.data()));
      EXPECT_EQ(series, angle < std::asin(std::sqrt(1e-3))) << angle;  // sin^2 below 1e-3: 31.6 mrad
    }
  }
}

}  // namespace
