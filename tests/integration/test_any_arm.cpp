// SPDX-License-Identifier: Apache-2.0
// Every plugin on arms unlike the paper's, written here as URDF and
// sidecar: a rigid one-joint arm, a one-joint arm with one flexible link,
// an arm whose joints are all fixed, and a twelve-joint arm with two
// flexible links. Each stage and sink runs behind the template driver
// (through the stages it needs) through the real binary: it either runs,
// writing what it should, or refuses the arm naming its node (exit 2);
// never a signal, never memory it does not own (the suite runs under
// AddressSanitizer too). Before, ros2_joints wrote an 8-joint arm's angles
// into arrays sized for the paper's three, the template driver wrote a
// rigid arm's channels at the paper's positions, and calibrate's fit of
// gains on a rigid arm (encoders on a fixed one) crashed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

struct Arm {
  std::string name;
  int joints;
  bool fixed;                 // every joint fixed
  std::vector<int> flexible;  // which links (l0 .. l<joints-1>) bend
};

const std::vector<Arm> kArms = {
    {"rigid1", 1, false, {}},
    {"one1", 1, false, {0}},
    {"fixed3", 3, true, {1}},
    {"arm12", 12, false, {3, 7}},
};

class AnyArmTest : public sf::test::TempDirTest {
 protected:
  // The arm's URDF and sidecar in the test's folder; the sidecar's path.
  std::string write_arm(const Arm& a) {
    std::ostringstream u;
    u << "<?xml version=\"1.0\"?>\n<robot name=\"" << a.name << "\">\n  <link name=\"base\"/>\n";
    for (int i = 0; i < a.joints; ++i) u << "  <link name=\"l" << i << "\"/>\n";
    u << "  <link name=\"tool\"/>\n";
    const char* axes[] = {"0 0 1", "0 1 0", "1 0 0"};
    for (int i = 0; i < a.joints; ++i) {
      u << "  <joint name=\"j" << i << "\" type=\"" << (a.fixed ? "fixed" : "revolute") << "\">\n    <parent link=\""
        << (i ? "l" + std::to_string(i - 1) : std::string("base")) << "\"/>\n    <child link=\"l" << i
        << "\"/>\n    <origin xyz=\"" << (i ? 0.2 : 0.0) << " 0 0\" rpy=\"0 0 0\"/>\n";
      if (!a.fixed)
        u << "    <axis xyz=\"" << axes[i % 3]
          << "\"/>\n    <limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"1\"/>\n";
      u << "  </joint>\n";
    }
    u << "  <joint name=\"tool_mount\" type=\"fixed\">\n    <parent link=\"l" << a.joints - 1
      << "\"/>\n    <child link=\"tool\"/>\n    <origin xyz=\"0.2 0 0\" rpy=\"0 0 0\"/>\n  </joint>\n</robot>\n";
    std::ofstream(dir_ / (a.name + ".urdf")) << u.str();
    std::ostringstream s;
    s << "name: " << a.name << "\nurdf: " << a.name << ".urdf\neecp: {link: tool, offset: [0.05, 0, 0]}\n";
    if (!a.flexible.empty()) s << "flexible:\n";
    for (int l : a.flexible)
      s << "  l" << l << ":\n    gage_sets: [0.02, 0.08, 0.14]\n    rosette_x: 0.1\n    section: {h: 0.03, b: 0.012}\n";
    s << "material: {E: 69.0e9, G: 26.0e9, poisson: 0.33, density: 2700}\n";
    const std::string path = (dir_ / (a.name + ".yaml")).string();
    std::ofstream(path) << s.str();
    return path;
  }
};

// The nodes a plugin needs in front of it (a shape stage's conditioned
// strains, the chain's tip values), and the plugin's own parameters.
struct Case {
  std::string plugin, after, params;
};

TEST_F(AnyArmTest, EveryPluginRunsOrRefusesTheArmByName) {
  const std::string dom = std::to_string(200 + ::getpid() % 30);
  const std::vector<Case> cases = {
      {"condition", "acquire", ""},
      {"lagrange", "f", ""},
      {"ko", "f", ""},
      {"poly", "f", ""},
      {"modal", "f", ""},
      {"chain", "s", ""},
      {"global", "c", ""},
      {"ros2_joints", "acquire", ", domain: " + dom + ", wait_ms: 0"},
      {"csv", "acquire", ", format: scan, path: " + (dir_ / "scan.csv").string()},
      {"csv", "c", ", path: " + (dir_ / "estimate.csv").string()},
      {"record", "acquire", ", path: " + (dir_ / "run.sfrec").string()},
      {"mcap", "c", ", path: " + (dir_ / "run.mcap").string()},
      {"null", "acquire", ""},
      {"dds", "c", ", domain: " + dom + ", wait_ms: 0"},
      {"ros2", "c", ", domain: " + dom + ", wait_ms: 0"},
      {"view", "c", ", port: 0"},
  };
  for (const Arm& arm : kArms) {
    const std::string robot = write_arm(arm);
    int ran = 0;
    for (const Case& c : cases) {
      // The front of the pipeline, up to what this plugin reads.
      std::string nodes = "  acquire: {plugin: template, rate_hz: 100000}\n";
      if (c.after != "acquire") nodes += "  f: {plugin: condition, input: acquire}\n";
      if (c.after == "s" || c.after == "c") nodes += "  s: {plugin: lagrange, input: f}\n";
      if (c.after == "c") nodes += "  c: {plugin: chain, input: s}\n";
      const bool stage = c.plugin != "csv" && c.plugin != "record" && c.plugin != "mcap" && c.plugin != "null" &&
                         c.plugin != "dds" && c.plugin != "ros2" && c.plugin != "view";
      nodes += "  x: {plugin: " + c.plugin + ", input: " + c.after + c.params + "}\n";
      if (stage) nodes += "  out: {plugin: null, input: x}\n";
      const std::string g = (dir_ / "g.yaml").string();
      std::ofstream(g) << "robot: " << robot << "\nnodes:\n" << nodes;
      std::string log;
      const int rc = cli({"run", g, "--scans", "300", "--quiet"}, &log);
      const std::string what = arm.name + " / " + c.plugin + " after " + c.after;
      EXPECT_TRUE(rc == 0 || rc == 2) << what << ": exit " << rc << "\n" << log;
      if (rc == 2) {
        // Refused before anything ran, at a node, saying why.
        EXPECT_NE(log.find(": nodes."), std::string::npos) << what << "\n" << log;
        EXPECT_NE(log.find("failed to create: "), std::string::npos) << what << "\n" << log;
      }
      ran += rc == 0;
      if (rc == 0 && c.plugin == "csv" && c.after == "acquire") {
        // The template's scan: every robot channel, 300 rows, t from the driver.
        const sf::test::Table t = sf::test::read_table(dir_ / "scan.csv");
        EXPECT_EQ(t.rows.size(), 300u) << what;
        EXPECT_EQ(t.head.size(), 1 + 1 + (arm.fixed ? 0 : arm.joints) + 18 * arm.flexible.size()) << what;
        EXPECT_EQ(t.at(299, "t"), 299 / 100000.0) << what;
      }
    }
    EXPECT_GE(ran, 4) << arm.name << ": the sinks of the raw scan at least run";
  }
}

TEST_F(AnyArmTest, CalibrateRefusesAGroupTheArmHasNothingOf) {
  for (const auto& [arm, fit, want] : std::vector<std::tuple<Arm, std::string, std::string>>{
           {kArms[0], "gains", "--fit gains: robot 'rigid1'"},
           {kArms[0], "stations", "--fit stations: robot 'rigid1'"},
           {kArms[2], "encoders", "--fit encoders: robot 'fixed3'"}}) {
    const std::string robot = write_arm(arm), rec = (dir_ / "rec.sfrec").string(), g = (dir_ / "rec.yaml").string();
    std::ofstream(g) << "robot: " << robot
                     << "\nnodes:\n  acquire: {plugin: sim_arm, rate_hz: max}\n  rec: {plugin: record, "
                     << "input: acquire, path: " << rec << "}\n";
    std::string log;
    ASSERT_EQ(cli({"run", g, "--scans", "2000", "--quiet"}, &log), 0) << log;
    const std::string refs = (dir_ / "refs.csv").string();
    std::ofstream(refs) << "pose,t_start,t_end,x,y,z,sigma_m\np1,0,0.0005,0.3,0,0,1e-4\np2,0.0005,0.001,0.3,0,0,1e-4\n"
                        << "p3,0.001,0.0015,0.3,0,0,1e-4\n";
    EXPECT_EQ(cli({"calibrate", "--robot", robot, "--recording", rec, "--references", refs, "--fit", fit, "--out",
                   (dir_ / "cal.yaml").string(), "--quiet"},
                  &log),
              2)
        << arm.name << " " << fit << "\n"
        << log;
    EXPECT_NE(log.find(want), std::string::npos) << log;
  }
}

// Numbers no arm has: before, an axis of 1e200 1e200 0 overflowed to zero
// length and was taken as [0, 0, 0] (where "0 0 0" is refused), an origin
// of 1e308 m ran into estimates near 1e307 m with exit 0, and E = 1e-300
// made every estimate NaN, flags 0, exit 0.
TEST_F(AnyArmTest, NumbersNoArmHasAreRefusedAtTheirLine) {
  const std::string robot = write_arm(kArms[1]), urdf = (dir_ / "one1.urdf").string();
  const std::string good = sf::test::read_file(urdf), sidecar = sf::test::read_file(robot);
  const std::string g = (dir_ / "v.yaml").string();
  std::ofstream(g) << "robot: " << robot
                   << "\nnodes:\n  acquire: {plugin: template}\n  out: {plugin: null, input: acquire}\n";
  auto with = [&](const std::string& file, const std::string& text, const std::string& from, const std::string& to) {
    std::string t = text;
    const size_t at = t.find(from);
    if (at == std::string::npos) throw std::logic_error("no '" + from + "' in " + file);
    std::ofstream(file) << t.replace(at, from.size(), to);
  };
  std::string log;
  // A huge axis is a direction: normalised, not zero.
  with(urdf, good, "<axis xyz=\"0 0 1\"/>", "<axis xyz=\"1e200 1e200 0\"/>");
  ASSERT_EQ(cli({"validate", g}, &log), 0) << log;
  EXPECT_NE(log.find("axis [0.707107, 0.707107, 0]"), std::string::npos) << log;
  for (const auto& [from, to, want] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"<origin xyz=\"0 0 0\"", "<origin xyz=\"1e308 0 0\"",
            "one1.urdf:9:5: joint 'j0'.origin: xyz=\"1e308 0 0\": each within +-100 m"},
           {"rpy=\"0 0 0\"", "rpy=\"0 1e9 0\"", "rpy=\"0 1e9 0\": each within +-1000 rad"},
           {"<axis xyz=\"0 0 1\"/>", "<axis xyz=\"1e-12 0 0\"/>", "joint 'j0'.axis: an axis of zero length"}}) {
    with(urdf, good, from, to);
    EXPECT_EQ(cli({"validate", g}, &log), 2) << to << "\n" << log;
    EXPECT_NE(log.find(want), std::string::npos) << want << "\n" << log;
  }
  std::ofstream(urdf) << good;
  for (const auto& [from, to, want] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"E: 69.0e9", "E: 1e-300", "material.E: expected between 100000 and 1.5e+12 Pa, found 1e-300"},
           {"G: 26.0e9", "G: 26.0e12", "material.G: expected between 30000 and 1e+12 Pa, found 26.0e12"},
           {"density: 2700", "density: 2700e9", "material.density: expected between 1 and 30000 kg/m^3"}}) {
    with(robot, sidecar, from, to);
    EXPECT_EQ(cli({"validate", g}, &log), 2) << to << "\n" << log;
    EXPECT_NE(log.find(want), std::string::npos) << want << "\n" << log;
  }
}

// Names that collide: a URDF joint named x became a channel the chain's
// EECP x silently replaced downstream; one named seq wrote a Scan CSV with
// two seq columns that convert could not read back; a link named world (or
// frames: {world: <a link>}) made the tf tree a cycle. Each is refused at
// its line, naming both things the name would be.
TEST_F(AnyArmTest, NamesThatCollideAreRefusedNamingBoth) {
  const std::string robot = write_arm(kArms[1]), urdf = (dir_ / "one1.urdf").string();
  const std::string good = sf::test::read_file(urdf), sidecar = sf::test::read_file(robot);
  const std::string g = (dir_ / "n.yaml").string();
  std::ofstream(g) << "robot: " << robot
                   << "\nnodes:\n  acquire: {plugin: template}\n  out: {plugin: null, input: acquire}\n";
  auto replace_all = [](std::string t, const std::string& from, const std::string& to) {
    for (size_t at = t.find(from); at != std::string::npos; at = t.find(from, at + to.size()))
      t.replace(at, from.size(), to);
    return t;
  };
  std::string log;
  for (const auto& [name, want] : std::vector<std::pair<std::string, std::string>>{
           {"x", "one1.urdf:6:0: 'x' would be both joint 'x''s channel and the EECP's vectors"},
           {"seq", "'seq' would be both the CSVs' sequence column and joint 'seq''s channel"},
           {"t", "'t' would be both the scan's time and joint 't''s channel"},
           {"l0_u", "'l0_u' would be both joint 'l0_u''s channel and flexible link 'l0''s tip"}}) {
    std::ofstream(urdf) << replace_all(good, "\"j0\"", "\"" + name + "\"");
    EXPECT_EQ(cli({"validate", g}, &log), 2) << name << "\n" << log;
    EXPECT_NE(log.find(want), std::string::npos) << want << "\n" << log;
  }
  // A chain link named world, and a world frame named after a link.
  std::ofstream(urdf) << replace_all(good, "\"l0\"", "\"world\"");
  std::ofstream(robot) << replace_all(sidecar, "  l0:", "  world:");
  EXPECT_EQ(cli({"validate", g}, &log), 2) << log;
  EXPECT_NE(log.find("frames.world: 'world' is also the URDF link 'world''s name: a tf tree names each frame once"),
            std::string::npos)
      << log;
  std::ofstream(urdf) << good;
  std::ofstream(robot) << sidecar << "frames: {world: l0}\n";
  EXPECT_EQ(cli({"validate", g}, &log), 2) << log;
  EXPECT_NE(log.find("frames.world: 'l0' is also the URDF link 'l0''s name"), std::string::npos) << log;
  std::ofstream(robot) << sidecar << "frames: {world: w, eecp: w}\n";
  EXPECT_EQ(cli({"validate", g}, &log), 2) << log;
  EXPECT_NE(log.find("frames.eecp: 'w' is also frames.world's name"), std::string::npos) << log;
  // The paper form's older keys name what replaced them.
  std::ofstream(robot) << sidecar << "frames: {global: g}\n";
  EXPECT_EQ(cli({"validate", g}, &log), 2) << log;
  EXPECT_NE(log.find("frames.global: the tf tree names every frame after its URDF link now"), std::string::npos) << log;
  std::ofstream(robot) << sidecar;
  EXPECT_EQ(cli({"validate", g}, &log), 0) << log;
}

}  // namespace
