// SPDX-License-Identifier: Apache-2.0
// Recordings that lie, read by the one reader every tool shares
// (open_scans: convert, replay, calibrate, strainflow.read) and by
// convert: a bag whose scans topic carries another type, or ScanBlock in
// another encoding, is damage named with its type (before: "0 scans",
// exit 0); a recording whose embedded sidecar names its URDF by an
// absolute path is used only while that URDF is the one recorded (before:
// any file at that path was read and used). (An .h5 of 200,000 channels:
// h5_wide_test.py.)
#include <gtest/gtest.h>
#include <strainflow/mcap.hpp>
#include <strainflow/mcap_scans.hpp>
#include <strainflow/open_scans.hpp>

#include <fstream>
#include <sstream>

#include "tests/support/test_support.hpp"

namespace fs = std::filesystem;

namespace {

using ReadersTest = sf::test::TempDirTest;

// An MCAP with strainflow's header and one message on `topic` of schema
// `schema` in `encoding`.
std::string bag(const fs::path& dir, const std::string& topic, const std::string& schema, const std::string& encoding) {
  const std::string path = (dir / "lie.mcap").string();
  sf::mcap::Writer w(path, sf::mcap::WriterOptions{});
  w.add_metadata(sf::mcap::kHeaderMetadata, {{"channels", "t,x"}, {"units", "s,m"}});
  const uint16_t s = w.add_schema(schema, "ros2msg", "string[] name\nfloat64[] position\n");
  const uint16_t c = w.add_channel(s, topic, encoding);
  const std::string msg(64, '\0');
  w.write(c, 0, 1, 1, msg.data(), msg.size());
  w.close();
  return path;
}

TEST_F(ReadersTest, AScansTopicOfAnotherTypeOrEncodingIsDamageNamedWithIt) {
  for (const auto& [topic, schema, encoding, want] :
       std::vector<std::tuple<std::string, std::string, std::string, std::string>>{
           {"/strainflow/scans", "sensor_msgs/msg/JointState", "cdr",
            "of type 'sensor_msgs/msg/JointState' in encoding 'cdr'"},
           {"/strainflow/scans", "strainflow_msgs/msg/ScanBlock", "ros1",
            "of type 'strainflow_msgs/msg/ScanBlock' in encoding 'ros1'"},
           {"/other", "strainflow_msgs/msg/ScanBlock", "json", "in encoding 'json'"},
           {"/scans", "sensor_msgs/msg/JointState", "cdr",
            "channel '/scans' is of type 'sensor_msgs/msg/JointState'"}}) {
    const std::string path = bag(dir_, topic, schema, encoding);
    try {
      auto src = sf::open_scans(path);
      sf::rec::BlockData b;
      while (src->next(b) == sf::rec::ReadStatus::kBlock) {
      }
      ADD_FAILURE() << topic << " " << schema << " " << encoding << ": read as a recording of no scans";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    // The CLI says the same, exit 2 or 1, never 0 with no data.
    std::string log;
    const int rc = cli({"convert", path, (dir_ / "out.csv").string()}, &log);
    EXPECT_NE(rc, 0) << log;
    EXPECT_NE(log.find(want), std::string::npos) << log;
  }
}

TEST_F(ReadersTest, AnEmbeddedSidecarIsUsedOnlyWithTheUrdfItWasRecordedWith) {
  // The planar arm with its URDF named by an absolute path, estimated and recorded.
  const fs::path robots = fs::path(STRAINFLOW_SOURCE_DIR) / "pipeline_configs" / "robots";
  const std::string urdf = (dir_ / "arm.urdf").string(), robot = (dir_ / "arm.yaml").string();
  fs::copy_file(robots / "planar_two_link.urdf", urdf);
  std::string side = sf::test::read_file(robots / "planar_two_link.yaml");
  side.replace(side.find("urdf: planar_two_link.urdf"), 26, "urdf: " + urdf);
  std::ofstream(robot) << side;
  const std::string rec = (dir_ / "est.sfrec").string(), g = (dir_ / "g.yaml").string();
  std::ofstream(g) << "robot: " << robot << "\nnodes:\n  acquire: {plugin: sim_arm, rate_hz: max}\n"
                   << "  s: {plugin: lagrange, input: acquire}\n  c: {plugin: chain, input: s}\n"
                   << "  rec: {plugin: record, input: c, path: " << rec << "}\n";
  std::string log;
  ASSERT_EQ(cli({"run", g, "--scans", "200", "--quiet"}, &log), 0) << log;
  // As recorded: the bag's arm topics come from the embedded sidecar.
  ASSERT_EQ(cli({"convert", rec, (dir_ / "ok.mcap").string()}, &log), 0) << log;
  // The URDF at that path changed (the elbow 0.6 -> 0.9 m): refused, not used.
  std::string u = sf::test::read_file(urdf);
  u.replace(u.find("xyz=\"0.60 0 0\""), 14, "xyz=\"0.90 0 0\"");
  std::ofstream(urdf) << u;
  EXPECT_EQ(cli({"convert", rec, (dir_ / "bad.mcap").string()}, &log), 2) << log;
  EXPECT_NE(log.find("the URDF its sidecar names (" + urdf + ") is not the one it was recorded with"),
            std::string::npos)
      << log;
  EXPECT_FALSE(fs::exists(dir_ / "bad.mcap"));
}

}  // namespace
