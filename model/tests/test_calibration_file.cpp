// SPDX-License-Identifier: Apache-2.0
// The calibration file's one reader and one writer (model/src/calibration):
// what calibrate writes reads back to the same numbers; the reader refuses
// at the line and key what the writer would not write; the loader applies
// a file's geometry to the robot it was fitted to and to no other.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/src/files.hpp"
#include "core/src/value.hpp"
#include "model/src/calibration.hpp"
#include "model/src/robot.hpp"
#include "tests/support/test_support.hpp"

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << "message: " << (msg)

namespace {

sf::CalibrationFile sample() {
  sf::CalibrationFile c;
  c.created = "2026-12-18T07:00:00Z";
  c.tool = "strainflow test";
  c.robot_file = "/rig/arm.yaml";
  c.robot_sha256 = std::string(64, 'a');
  c.recording = {"/rig/poses.sfrec", std::string(64, 'b')};
  c.references = {"/rig/refs.csv", std::string(64, 'c')};
  c.fit = {"gains", "stations"};
  c.estimator = "lagrange";
  c.chain = "exact";
  c.residuals = {{"poses", 40}, {"eecp_rms_mm_after", 0.125}};
  c.at_prior = {{"l2 station 1", 0.0025}};
  sf::CalibrationFile::Link l;
  l.link = "l2";
  l.gage_sets = {0.1, 0.45, 0.8};
  l.gage_sets_se = {0.001, 0.002, 0.003};
  l.torsion_depth = 0.0205;
  c.geometry.push_back(l);
  c.channels.push_back({"l2_s1_g1", "", 1.01, -1e-5, 0.002, 3e-6});
  c.channels.push_back({"l3_rn_e45", "", std::nullopt, 2e-5, std::nullopt, std::nullopt});
  c.joints.push_back({"elbow", "", 0.004, 0.0005});
  return c;
}

std::string refusal(const std::string& text) {
  try {
    sf::parse_calibration(text, "cal.yaml");
  } catch (const sf::ConfigError& e) {
    return e.what();
  }
  return "";
}

// sample()'s text with one line replaced.
std::string with(const std::string& from, const std::string& to) {
  std::string t = sf::write_calibration(sample());
  const size_t at = t.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return t.replace(at, from.size(), to);
}

TEST(CalibrationFile, WhatIsWrittenReadsBackToTheSameNumbers) {
  const std::string text = sf::write_calibration(sample());
  EXPECT_HAS(text, "strainflow_calibration: 1\ncreated: \"2026-12-18T07:00:00Z\"\n");
  EXPECT_HAS(text, "  l2_s1_g1: {gain: 1.01, gain_se: 0.002, offset: -1e-05, offset_se: 3e-06}\n");
  EXPECT_HAS(text, "  l2: {gage_sets: [0.1, 0.45, 0.8], gage_sets_se: [0.001, 0.002, 0.003], torsion_depth: 0.0205}\n");
  EXPECT_HAS(text, "  elbow: {offset: 0.004, se: 5e-04}\n");
  const sf::CalibrationFile c = sf::parse_calibration(text, "cal.yaml");
  EXPECT_EQ(c.created, "2026-12-18T07:00:00Z");
  EXPECT_EQ(c.robot_sha256, std::string(64, 'a'));
  EXPECT_EQ(c.recording.file, "/rig/poses.sfrec");
  EXPECT_EQ(c.fit, (std::vector<std::string>{"gains", "stations"}));
  ASSERT_EQ(c.residuals.size(), 2u);
  EXPECT_EQ(c.residuals[1].second, 0.125);
  ASSERT_EQ(c.at_prior.size(), 1u);
  EXPECT_EQ(c.at_prior[0].standard_error, 0.0025);
  ASSERT_EQ(c.geometry.size(), 1u);
  EXPECT_EQ(c.geometry[0].gage_sets, (std::vector<double>{0.1, 0.45, 0.8}));
  EXPECT_EQ(*c.geometry[0].torsion_depth, 0.0205);
  EXPECT_FALSE(c.geometry[0].torsion_depth_se);
  ASSERT_EQ(c.channels.size(), 2u);
  EXPECT_EQ(*c.channels[0].gain, 1.01);
  EXPECT_EQ(*c.channels[0].offset, -1e-5);
  EXPECT_FALSE(c.channels[1].gain);
  EXPECT_EQ(*c.channels[1].offset, 2e-5);
  EXPECT_EQ(c.channels[1].where, "cal.yaml:19:3");  // the key's line in the text above
  EXPECT_EQ(*c.joints[0].offset, 0.004);
}

// Numbers to the bit, and names that are not identifiers quoted.
TEST(CalibrationFile, AnyNameAndNumberReadsBackAsWritten) {
  sf::CalibrationFile c = sample();
  c.channels[1].name = "a: b # c";
  c.channels[1].gain = std::nextafter(1.0, 2.0);  // 1.0000000000000002
  c.joints[0].name = "true";
  c.tool = "tab\there \"quoted\" back\\slash";
  const sf::CalibrationFile r = sf::parse_calibration(sf::write_calibration(c), "cal.yaml");
  EXPECT_EQ(r.channels[1].name, "a: b # c");
  EXPECT_EQ(*r.channels[1].gain, std::nextafter(1.0, 2.0));
  EXPECT_EQ(r.joints[0].name, "true");
  EXPECT_EQ(r.tool, c.tool);
}

TEST(CalibrationFile, TheWriterRefusesWhatNoReaderWouldTake) {
  for (auto [change, key] : std::vector<std::pair<void (*)(sf::CalibrationFile&), const char*>>{
           {[](sf::CalibrationFile& c) { c.channels[0].gain = 2.5; }, "channels.l2_s1_g1.gain"},
           {[](sf::CalibrationFile& c) { c.channels[1].offset = -0.06; }, "channels.l3_rn_e45.offset"},
           {[](sf::CalibrationFile& c) { c.joints[0].offset = 0.7; }, "joints.elbow.offset"},
           {[](sf::CalibrationFile& c) { c.geometry[0].torsion_depth = 0.0; }, "geometry.l2.torsion_depth"},
           {[](sf::CalibrationFile& c) { c.channels[0].gain_se = std::nan(""); }, "channels.l2_s1_g1.gain_se"}}) {
    sf::CalibrationFile c = sample();
    change(c);
    try {
      sf::write_calibration(c);
      ADD_FAILURE() << key << ": written";
    } catch (const std::invalid_argument& e) {
      EXPECT_HAS(std::string(e.what()), key);
    }
  }
  // A residual not computed is left out, not written as a word no reader takes.
  sf::CalibrationFile c = sample();
  c.residuals.emplace_back("eecp_rms_mm_held_out", std::nan(""));
  EXPECT_EQ(sf::parse_calibration(sf::write_calibration(c), "cal.yaml").residuals.size(), 2u);
}

TEST(CalibrationFile, TheReaderRefusesAtTheLineAndKey) {
  EXPECT_EQ(refusal(sf::write_calibration(sample())), "");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {with("gain: 1.01", "gain: 3"), "cal.yaml:18:20: channels.l2_s1_g1.gain: expected a gain in [0.5, 2], found 3"},
      {with("offset: 2e-05", "offset: 0.2"), "channels.l3_rn_e45.offset: expected an offset (m/m) in [-0.05, 0.05]"},
      {with("offset: 0.004", "offset: -1"), "joints.elbow.offset: expected an encoder offset (rad)"},
      {with("gain_se: 0.002", "gain_se: -1"), "channels.l2_s1_g1.gain_se: expected a standard error"},
      {with("gage_sets: [0.1, 0.45", "gage_sets: [0.5, 0.45"), "geometry.l2.gage_sets[1]: gage sets must be strictly"},
      {with("strainflow_calibration: 1", "strainflow_calibration: 2"), "reads version 1, found 2"},
      {with("sha256: " + std::string(64, 'a'), "sha256: abc"), "robot.sha256: expected a SHA-256"},
      {with("chain: \"exact\"", "chian: \"exact\""), "chian"},
      {with("  elbow: {offset", "  elbow: {ofset"), "cal.yaml:21:11: joints.elbow.ofset: unknown key 'ofset'"},
      {"just: words\n", "not a calibration written by strainflow calibrate"},
  };
  for (const auto& [text, want] : bad) EXPECT_HAS(refusal(text), want);
}

TEST(CalibrationFile, NamesAreCheckedAgainstTheRobotAtTheirLine) {
  const sf::CalibrationFile c = sf::parse_calibration(with("l3_rn_e45", "l3_rn_e46"), "cal.yaml");
  try {
    sf::check_calibration_names(c, {"l2_s1_g1", "l3_rn_e45"}, {"elbow"});
    ADD_FAILURE() << "an unknown channel was taken";
  } catch (const sf::ConfigError& e) {
    EXPECT_HAS(std::string(e.what()), "cal.yaml:19:3: channels.l3_rn_e46: 'l3_rn_e46' is not a strain channel");
    EXPECT_HAS(std::string(e.what()), "did you mean 'l3_rn_e45'");
  }
}

// On the paper's arm (pipeline_configs/robots/unlv_three_link.yaml): the
// geometry lands on link l2, and a file fitted to another robot file is refused.
TEST(CalibrationFile, TheLoaderAppliesGeometryToTheRobotItWasFittedTo) {
  std::string robot_text;
  sf::RobotModel m = sf::load_robot_model(sf::test::kRobot, &robot_text);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("sf_calfile_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "cal.yaml").string();
  sf::CalibrationFile c = sample();
  c.robot_sha256 = sf::sha256_hex(robot_text);
  c.joints.clear();
  std::ofstream(path) << sf::write_calibration(c);
  const sf::CalibrationInForce in = sf::apply_calibration(path, robot_text, m);
  EXPECT_EQ(in.corrects, "2 channels, 0 encoders, 1 links' geometry");
  EXPECT_EQ(m.flexible[0].geometry.gage_x[1], 0.45);
  EXPECT_EQ(m.flexible[0].geometry.torsion_depth, 0.0205);
  try {
    sf::apply_calibration(path, robot_text + "\n# edited\n", m);
    ADD_FAILURE() << "a calibration of another robot file was applied";
  } catch (const sf::ConfigError& e) {
    EXPECT_HAS(std::string(e.what()), "cal.yaml:5:");
    EXPECT_HAS(std::string(e.what()), "robot.sha256: fitted to a robot file with SHA-256");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
