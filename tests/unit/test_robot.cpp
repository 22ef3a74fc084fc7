// SPDX-License-Identifier: Apache-2.0
// Robots as data: a URDF and its sidecar (docs/robots.md). The paper's arm
// from its URDF is the robot of its own YAML form to the bit; any serial
// chain gives the channel layout written out here by hand; a bad robot is
// refused at the file, line and element at fault.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"
#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << "message: " << (msg)

namespace {

const fs::path kRobots = fs::path(STRAINFLOW_SOURCE_DIR) / "pipeline_configs" / "robots";

// A planar arm of two flexible links, shoulder and elbow about +Z: the
// URDF's line numbers are those the comments give.
const char* const kPlanarUrdf = R"(<?xml version="1.0"?>
<robot name="planar">
  <link name="base"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="camera"/>
  <joint name="shoulder" type="continuous">
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 0 2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.8 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <parent link="base"/><child link="camera"/>
  </joint>
</robot>
)";

const char* const kPlanarSidecar = R"(urdf: planar.urdf
eecp: {link: fore, offset: [0.6, 0, 0]}
flexible:
  upper:
    gage_sets: [0.1, 0.3, 0.5]
    rosette_x: 0.4
    section: {h: 0.04, b: 0.03}
  fore:
    gage_sets: [0.1, 0.2, 0.3, 0.4]
    rosette_x: 0.25
    section: {h: 0.03, b: 0.03}
    material: {E: 70.0e9}
material: {E: 200.0e9, G: 77.0e9}
)";

class RobotTest : public sf::test::TempDirTest {
 protected:
  // Writes planar.urdf and robot.yaml (each with `from` replaced by `to`
  // where given) and loads the robot.
  std::string write(const std::string& urdf, const std::string& sidecar) {
    std::ofstream(dir_ / "planar.urdf") << urdf;
    std::ofstream(dir_ / "robot.yaml") << sidecar;
    return (dir_ / "robot.yaml").string();
  }
  static std::string edit(std::string text, const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    if (at == std::string::npos) throw std::logic_error("no '" + from + "'");
    return text.replace(at, from.size(), to);
  }
  std::string error_of(const std::string& urdf, const std::string& sidecar) {
    try {
      sf::load_robot_model(write(urdf, sidecar));
    } catch (const std::exception& e) {
      return e.what();
    }
    ADD_FAILURE() << "robot loaded but should not have";
    return "";
  }
};

TEST_F(RobotTest, PaperArmFromItsUrdfIsTheRobotOfItsYamlToTheBit) {
  std::string yaml_text, urdf_text;
  const sf_paper_arm a = sf::load_paper_arm((kRobots / "unlv_three_link.yaml").string(), &yaml_text);
  const sf_paper_arm b = sf::load_paper_arm((kRobots / "unlv_three_link_urdf.yaml").string(), &urdf_text);
  EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0);
  // Hand-checked fields, so that equal garbage would not pass.
  EXPECT_EQ(b.link2.length, 1.0);
  EXPECT_EQ(b.link3.length, 0.9);
  EXPECT_EQ(b.base[1], 0.6);
  EXPECT_EQ(b.ee_length, 0.15);
  EXPECT_EQ(b.link3.n_sets, 3u);
  EXPECT_EQ(b.link3.gage_x[2], 0.63);
  EXPECT_EQ(b.joint2_rigid, 0);
  EXPECT_EQ(b.act_de.psi0, 1.40);
  // The identity a calibration is tied to covers the URDF too.
  EXPECT_HAS(urdf_text, "# urdf sha256: ");
}

TEST_F(RobotTest, AnyChainGivesItsLayout) {
  const sf::RobotModel m = sf::load_robot_model(write(kPlanarUrdf, kPlanarSidecar));
  ASSERT_EQ(m.chain.size(), 2u);
  EXPECT_EQ(m.chain[0].axis[2], 1.0);             // "0 0 2", made a unit vector
  EXPECT_EQ(m.flexible[0].geometry.length, 0.8);  // the distance to the elbow
  EXPECT_EQ(m.flexible[1].geometry.length, 0.6);  // to the EECP
  EXPECT_FALSE(m.flexible[0].pinned);             // rigid unless the sidecar says pinned
  EXPECT_EQ(m.flexible[1].material.youngs_modulus, 70e9);
  EXPECT_EQ(m.flexible[1].material.shear_modulus, 77e9);  // the robot's, where the link says nothing
  std::vector<std::string> want = {"t", "shoulder", "elbow"};
  for (const char* l : {"upper", "fore"}) {
    const int sets = std::string(l) == "upper" ? 3 : 4;
    for (int s = 1; s <= sets; ++s)
      for (int g = 1; g <= 4; ++g) want.push_back(std::string(l) + "_s" + std::to_string(s) + "_g" + std::to_string(g));
    for (const char* r : {"rp", "rn"})
      for (const char* e : {"e0", "e45", "e90"}) want.push_back(std::string(l) + "_" + r + "_" + e);
  }
  EXPECT_EQ(sf::scan_layout(m), want);
  EXPECT_EQ(m.ignored, std::vector<std::string>{"camera"});
  EXPECT_HAS(sf::describe_robot(m), "left out (not on the chain to the EECP): camera");
  const sf::RobotAbi abi(m);
  EXPECT_EQ(abi.paper(), nullptr);
  EXPECT_HAS(abi.why_not_paper(), "2 joints, not 4");
  // What plugins of 2.0 receive: the same, as abi.h's sf_robot.
  const sf_robot& r = abi.robot();
  ASSERT_EQ(r.n_joints, 2u);
  EXPECT_STREQ(sf_robot_joint(&r, 1)->channel, "elbow");
  EXPECT_EQ(sf_robot_joint(&r, 1)->on_flexible, 0);  // carried by the upper arm's tip
  EXPECT_EQ(sf_robot_joint(&r, 1)->pinned, 0);
  EXPECT_EQ(r.eecp_on_flexible, 1);
  ASSERT_EQ(r.n_flexible, 2u);
  EXPECT_STREQ(sf_robot_flexible(&r, 1)->prefix, "fore");
  EXPECT_EQ(sf_robot_flexible(&r, 1)->geometry.n_sets, 4u);
  EXPECT_EQ(r.n_channels, want.size());
  EXPECT_STREQ(r.channels[r.n_channels - 1], "fore_rn_e90");
}

TEST_F(RobotTest, ARigidArmIsARobot) {
  const sf::RobotModel m = sf::load_robot_model(write(kPlanarUrdf, "urdf: planar.urdf\neecp: {link: fore}\n"));
  EXPECT_TRUE(m.flexible.empty());
  EXPECT_EQ(sf::scan_layout(m), (std::vector<std::string>{"t", "shoulder", "elbow"}));
}

TEST_F(RobotTest, BadRobotsAreRefusedWhereTheyAreWrong) {
  const std::string side = (dir_ / "robot.yaml").string(), urdf = (dir_ / "planar.urdf").string();
  // The sidecar, at line:column and key path.
  EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "  fore:\n", "  camera:\n")),
             side + ":8:3: flexible.camera: link 'camera' is not on the chain base -> upper -> fore");
  EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "[0.1, 0.3, 0.5]", "[0.1, 0.3, 0.9]")),
             side + ":5:27: flexible.upper.gage_sets[2]: gage set lies beyond the link's length 0.8 m");
  EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "link: fore", "link: forearm")),
             side + ":2:14: eecp.link: no link 'forearm' in " + urdf + "; valid: base, camera, fore, upper");
  EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "material: {E: 70.0e9}", "nextjoint: rigid")),
             side + ":12:5: flexible.fore.nextjoint: unknown key 'nextjoint' (did you mean 'next_joint'?)");
  EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "material: {E: 70.0e9}", "next_joint: pinned")),
             "flexible.fore.next_joint: pinned needs a revolute joint at the link's tip");
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "name=\"elbow\"", "name=\"elbow-2\""), kPlanarSidecar),
             "joints.elbow-2: the channel of joint 'elbow-2', 'elbow-2', is not a channel name");
  EXPECT_HAS(error_of(kPlanarUrdf, kPlanarSidecar + std::string("joints: {elbow: {channel: shoulder}}\n")),
             "'shoulder' would be both joint 'shoulder''s channel and joint 'elbow''s channel");
  // The URDF, at the element's line.
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>"), kPlanarSidecar),
             urdf + ":14:");
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>"), kPlanarSidecar),
             "joint 'elbow'.axis: an axis of zero length");
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "type=\"continuous\"", "type=\"floating\""), kPlanarSidecar),
             urdf + ":7:3: joint 'shoulder': a floating or planar joint");
  // A link with two parents, a cycle, a joint from a link to itself: at
  // the joint.
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<child link=\"camera\"/>", "<child link=\"upper\"/>"), kPlanarSidecar),
             urdf + ":17:3: joint 'camera_mount': link 'upper' is already the child of joint 'shoulder' (line 7)");
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<parent link=\"base\"/><child link=\"upper\"/>",
                           "<parent link=\"fore\"/><child link=\"upper\"/>"),
                      kPlanarSidecar),
             "the joints form a cycle: ");
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<parent link=\"upper\"/><child link=\"fore\"/>",
                           "<parent link=\"fore\"/><child link=\"fore\"/>"),
                      kPlanarSidecar),
             urdf + ":11:3: joint 'elbow': joins link 'fore' to itself");
  // What urdfdom refuses, in its words: a joint to a link that does not
  // exist, a joint without limits; and what is not XML at all.
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<child link=\"fore\"/>", "<child link=\"wrist\"/>"), kPlanarSidecar),
             urdf + ": urdfdom refuses it: ");
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "    <limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/>\n", ""),
                      kPlanarSidecar),
             urdf + ":11:3: joint 'elbow': urdfdom refuses it: ");
  // urdfdom names no element: the one it refuses alone is found and named.
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "effort=", "effor="), kPlanarSidecar),
             urdf + ":11:3: joint 'elbow': urdfdom refuses it: joint limit: no effort");
  // A mass urdfdom would take as 0.
  EXPECT_HAS(
      error_of(edit(kPlanarUrdf, "<link name=\"fore\"/>",
                    "<link name=\"fore\"><inertial><mass value=\"x\"/></inertial></link>"),
               kPlanarSidecar),
      urdf + ":5:31: link 'fore'.inertial.mass: expected <mass value=\"...\"/>, a mass from 0 to 1e6 kg, found \"x\"");
  EXPECT_HAS(error_of("<robot", kPlanarSidecar), urdf + ":1:2: not XML: ");
  // What TinyXML would read past the end of: cut or false UTF-8, a NUL.
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<link name=\"fore\"/>", "<link name=\"f\xde\"/>"), kPlanarSidecar),
             urdf + ":5:16: bytes that are not UTF-8: not a URDF");
  EXPECT_HAS(error_of(std::string(kPlanarUrdf) + std::string(1, '\0'), kPlanarSidecar), "a NUL byte");
  EXPECT_NO_THROW(sf::load_robot_model(
      write(edit(kPlanarUrdf, "<robot name=\"planar\">", "<robot name=\"planar\"><!-- \u00e9 -->"), kPlanarSidecar)));
  // Deep enough to exhaust a recursive parser's stack.
  std::string deep = "<robot name=\"x\">";
  for (int i = 0; i < 200000; ++i) deep += "<a>";
  EXPECT_HAS(error_of(deep, kPlanarSidecar), urdf + ": elements nested more than 64 deep");
  EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "planar.urdf", "missing.urdf")), "robot.yaml:1:7: urdf: ");
}

// A flexible link's beam (docs/robots.md, "The beam"): along the axis of
// its frame its next joint lies mostly along, as long as that component;
// its faces the link's +y and +z turned by the smallest rotation taking +x
// onto the axis (180 degrees about z for -x). Written out by hand.
TEST_F(RobotTest, ABeamRunsAlongTheAxisItsNextJointLiesAlong) {
  struct Case {
    const char* elbow;
    double axis[3], y[3], z[3], length, lever[3];
  };
  const Case cases[] = {
      {"0.8 0 0", {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0.8, {0, 0, 0}},
      {"-0.8 0 0", {-1, 0, 0}, {0, -1, 0}, {0, 0, 1}, 0.8, {0, 0, 0}},
      {"0 0.8 0", {0, 1, 0}, {-1, 0, 0}, {0, 0, 1}, 0.8, {0, 0, 0}},
      {"0 -0.8 0", {0, -1, 0}, {1, 0, 0}, {0, 0, 1}, 0.8, {0, 0, 0}},
      {"0 0.1 0.8", {0, 0, 1}, {0, 1, 0}, {-1, 0, 0}, 0.8, {0, 0.1, 0}},  // UR-style: a lateral offset
      {"0 0 -0.8", {0, 0, -1}, {0, 1, 0}, {1, 0, 0}, 0.8, {0, 0, 0}},
  };
  for (const Case& c : cases) {
    const sf::RobotModel m = sf::load_robot_model(
        write(edit(kPlanarUrdf, "<origin xyz=\"0.8 0 0\"/>", std::string("<origin xyz=\"") + c.elbow + "\"/>"),
              kPlanarSidecar));
    const sf::FlexibleLink& f = m.flexible[0];
    for (int r = 0; r < 3; ++r) {
      EXPECT_EQ(f.beam[3 * r], c.axis[r]) << c.elbow;
      EXPECT_EQ(f.beam[3 * r + 1], c.y[r]) << c.elbow;
      EXPECT_EQ(f.beam[3 * r + 2], c.z[r]) << c.elbow;
      EXPECT_NEAR(f.lever[r], c.lever[r], 1e-15) << c.elbow;
    }
    EXPECT_EQ(f.geometry.length, c.length) << c.elbow;
    EXPECT_FALSE(f.pinned) << "rigid unless the sidecar says pinned";
    EXPECT_HAS(sf::describe_robot(m), "flexible upper: a beam along [" + std::to_string(static_cast<int>(c.axis[0])) +
                                          ", " + std::to_string(static_cast<int>(c.axis[1])) + ", " +
                                          std::to_string(static_cast<int>(c.axis[2])) + "] of its frame");
    // Plugins of ABI 2.0-2.2 take every beam along +x: refused another.
    const sf::RobotAbi abi(m, "robot.yaml");
    std::string why;
    EXPECT_EQ(abi.for_abi(2, 2, why) == nullptr, c.axis[0] != 1) << c.elbow;
    if (c.axis[0] != 1) {
      EXPECT_HAS(why, "flexible link 'upper' is a beam along another axis");
    }
    EXPECT_NE(abi.for_abi(2, 3, why), nullptr);
  }
  // The sidecar's axis and +y face, over the rule's: the face made square
  // to the axis; z = x cross y.
  const std::string slanted = edit(kPlanarUrdf, "<origin xyz=\"0.8 0 0\"/>", "<origin xyz=\"0.05 0 0.8\"/>");
  const sf::RobotModel m =
      sf::load_robot_model(write(slanted, edit(kPlanarSidecar, "    rosette_x: 0.4\n",
                                               "    rosette_x: 0.4\n    axis: [0, 0, 2]\n    face_y: [1, 0, 0.3]\n")));
  const double want[9] = {0, 1, 0, 0, 0, 1, 1, 0, 0};
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(m.flexible[0].beam[k], want[k], 1e-15) << k;
  EXPECT_TRUE(m.flexible[0].axis_given);
  // Refused where no beam has that shape, naming the fix.
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<origin xyz=\"0.8 0 0\"/>", "<origin xyz=\"0 0 0\"/>"), kPlanarSidecar),
             "flexible.upper: the next joint 'elbow' at [0, 0, 0] is at the link's origin along the beam's axis");
  EXPECT_HAS(
      error_of(kPlanarUrdf, edit(kPlanarSidecar, "    rosette_x: 0.4\n", "    rosette_x: 0.4\n    axis: [-1, 0, 0]\n")),
      "lies behind the link along the beam's axis [-1, 0, 0]: the beam has no span; give the link's `axis`");
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "<origin xyz=\"0.8 0 0\"/>", "<origin xyz=\"0.5 0.55 0.5\"/>"), kPlanarSidecar),
             "the next joint 'elbow' is 0.707107 m from the beam's tip, more than the beam's 0.55 m along [0, 1, 0]");
  for (const auto& [value, why] :
       {std::pair{"[0, 0, 0]", "flexible.upper.axis: a direction of zero length"},
        std::pair{"x", "flexible.upper.axis: expected a direction [x, y, z] in the link's frame"},
        std::pair{"[1, 0]", "flexible.upper.axis: expected a direction [x, y, z] in the link's frame"},
        std::pair{"[1, nan, 0]", "flexible.upper.axis[1]"}, std::pair{"[1e9, 0, 0]", "a component of more than 1e6"}})
    EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "    rosette_x: 0.4\n",
                                          std::string("    rosette_x: 0.4\n    axis: ") + value + "\n")),
               why);
  EXPECT_HAS(error_of(kPlanarUrdf,
                      edit(kPlanarSidecar, "    rosette_x: 0.4\n", "    rosette_x: 0.4\n    face_y: [2, 0, 0]\n")),
             "flexible.upper.face_y: the +y face's direction lies along the beam's axis [1, 0, 0]");
}

// The section's sides by the beam's axes (or h and b, their older names);
// the twist's lever from the section unless torsion_depth overrides it;
// the URDF's masses and limits.
TEST_F(RobotTest, TheSectionAndTheUrdfDecideWhatNoSidecarSays) {
  const std::string with_mass = edit(kPlanarUrdf, "<link name=\"upper\"/>",
                                     "<link name=\"upper\"><inertial><mass value=\"1.6\"/></inertial></link>");
  const sf::RobotModel old_names = sf::load_robot_model(write(with_mass, kPlanarSidecar));
  const sf::RobotModel m =
      sf::load_robot_model(write(with_mass, edit(edit(kPlanarSidecar, "{h: 0.04, b: 0.03}", "{y: 0.04, z: 0.03}"),
                                                 "{h: 0.03, b: 0.03}", "{y: 0.03, z: 0.03, torsion_depth: 0.02}")));
  for (const sf::RobotModel* r : {&old_names, &m}) {
    EXPECT_EQ(r->flexible[0].geometry.h, 0.04);
    EXPECT_EQ(r->flexible[0].geometry.b, 0.03);
  }
  // Saint-Venant's lever for a solid 40 x 30 mm rectangle, whose +-y faces
  // are its short sides: by the series, 2 x 0.03 x (8 / pi^2) x sum over
  // odd n of (-1)^((n-1)/2) tanh(n pi 0.04 / 0.06) / n^2.
  double sum = 0;
  for (int n = 1; n < 2000001; n += 2)
    sum += (((n - 1) / 2) % 2 ? -1.0 : 1.0) * std::tanh(n * M_PI * 0.04 / 0.06) / (1.0 * n * n);
  EXPECT_NEAR(m.flexible[0].geometry.torsion_depth, 2 * 0.03 * 8 / (M_PI * M_PI) * sum, 1e-12);
  EXPECT_FALSE(m.flexible[0].torsion_given);
  EXPECT_EQ(m.flexible[1].geometry.torsion_depth, 0.02);
  EXPECT_TRUE(m.flexible[1].torsion_given);
  // upper's URDF mass along it; fore has none: steel's density x area.
  EXPECT_TRUE(m.flexible[0].urdf_mass);
  EXPECT_DOUBLE_EQ(m.flexible[0].kg_per_m, 1.6 / 0.8);
  EXPECT_FALSE(m.flexible[1].urdf_mass);
  EXPECT_DOUBLE_EQ(m.flexible[1].kg_per_m, 7850 * 0.03 * 0.03);
  EXPECT_EQ(m.chain[0].child_mass, 0);  // upper's mass is the beam's, not a point
  EXPECT_HAS(sf::describe_robot(m), "2 kg/m (its URDF mass, 1.6 kg, along it)");
  // The elbow's limits; the continuous shoulder has none.
  EXPECT_TRUE(m.chain[1].limited);
  EXPECT_EQ(m.chain[1].lower, -2);
  EXPECT_EQ(m.chain[1].upper, 2);
  EXPECT_FALSE(m.chain[0].limited);
  // One name per side.
  EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "{h: 0.04, b: 0.03}", "{y: 0.04, h: 0.04, b: 0.03}")),
             "flexible.upper.section.h: 'h' is the older name of 'y' (the side along the beam's y): give one of them");
  EXPECT_HAS(error_of(kPlanarUrdf, edit(kPlanarSidecar, "{h: 0.04, b: 0.03}", "{b: 0.03}")),
             "flexible.upper.section: missing required key 'y' (the section's side along the beam's y, m)");
  EXPECT_HAS(error_of(edit(kPlanarUrdf, "upper=\"2\"", "upper=\"-3\""), kPlanarSidecar),
             "joint 'elbow'.limit: lower -2 is above upper -3: swap them");
}

// A URDF <mimic> joint takes its value from its master: no channel; a
// master off the chain, or fixed, is refused at the mimic's line.
TEST_F(RobotTest, AMimicJointHasNoChannel) {
  const std::string urdf =
      edit(kPlanarUrdf, "<axis xyz=\"0 0 1\"/>",
           "<axis xyz=\"0 0 1\"/>\n    <mimic joint=\"shoulder\" multiplier=\"-2\" offset=\"0.1\"/>");
  const sf::RobotModel m = sf::load_robot_model(write(urdf, kPlanarSidecar));
  EXPECT_EQ(m.chain[1].mimic, "shoulder");
  EXPECT_EQ(m.chain[1].mimic_multiplier, -2);
  EXPECT_EQ(m.chain[1].mimic_offset, 0.1);
  const std::vector<std::string> layout = sf::scan_layout(m);
  EXPECT_EQ(layout[1], "shoulder");
  EXPECT_EQ(std::count(layout.begin(), layout.end(), "elbow"), 0);
  EXPECT_HAS(sf::describe_robot(m), "mimics shoulder (x -2 + 0.1): no channel");
  const sf::RobotAbi abi(m, "robot.yaml");
  EXPECT_EQ(sf_robot_joint(&abi.robot(), 1)->mimic, 0);
  EXPECT_STREQ(sf_robot_joint(&abi.robot(), 1)->channel, "");
  std::string why;
  EXPECT_EQ(abi.for_abi(2, 2, why), nullptr);
  EXPECT_HAS(why, "joint 'elbow' takes its value from another (a URDF mimic) and has no channel");
  EXPECT_HAS(error_of(edit(urdf, "joint=\"shoulder\"", "joint=\"camera_mount\""), kPlanarSidecar),
             "planar.urdf:11:0: joint 'elbow'.mimic: it takes its value from joint 'camera_mount', which is not on the "
             "chain base -> upper -> fore: no channel gives it");
  EXPECT_HAS(error_of(edit(urdf, "multiplier=\"-2\"", "multiplier=\"abc\""), kPlanarSidecar),
             "joint 'elbow': urdfdom refuses it: multiplier value (abc) is not a valid float");
  EXPECT_HAS(error_of(edit(urdf, "offset=\"0.1\"", "offset=\"5000\""), kPlanarSidecar),
             "joint 'elbow'.mimic: offset=\"5000\": expected a finite number within +-1000");
  EXPECT_HAS(error_of(edit(urdf, "joint=\"shoulder\" ", "joint=\"\" "), kPlanarSidecar),
             "joint 'elbow'.mimic: names no joint");
  EXPECT_HAS(error_of(urdf, kPlanarSidecar + std::string("joints: {elbow: {channel: e}}\n")),
             "joints.elbow: not a moving joint on the chain");
}

TEST_F(RobotTest, EveryShippedRobotLoads) {
  int robots = 0;
  for (const auto& e : fs::directory_iterator(kRobots)) {
    if (e.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(sf::load_robot_model(e.path().string())) << e.path();
    ++robots;
  }
  EXPECT_GE(robots, 3);
}

}  // namespace
