// SPDX-License-Identifier: Apache-2.0
// mcap sink: the run into MCAP files (formats/mcap) that are ROS 2 bags
// (profile ros2, CDR, ros2msg schemas, the metadata rosbag2), for ros2 bag,
// Foxglove, Lichtblick, PlotJuggler and any MCAP reader: /<ns>/scans
// (every visible channel, a block per message), the arm's topics when the
// run has its estimate (/<ns>/ee_pose, ee_deflection, joint_states, /tf,
// /<ns>/arm_markers: the ros2 sink's messages, formats/ros2/ros2_arm.hpp,
// at most state_rate_hz), /diagnostics (the per-node statistics, once a
// second); the robot, the graph, the channel map and units as metadata and
// attachments. Chunks close at chunk_kib or chunk_s, whichever first, and
// are written out at once: a run killed with SIGKILL leaves a file readable
// to its last chunk (convert rewrites it with a summary). Files rotate at
// max_file_mb or max_file_s.
#include <strainflow/channels.hpp>
#include <strainflow/mcap_scans.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "formats/ros2/ros2_bag.hpp"

namespace {

constexpr sf_param_desc kParams[] = {
    sf_param_desc{
        "path", SF_PARAM_STRING, "", nullptr, 0, 0, nullptr,
        "MCAP file to write (created or truncated at start); with rotation, NAME_0000.mcap, NAME_0001.mcap, ...",
        SF_PARAM_REQUIRED | SF_PARAM_OUTPUT_FILE},
    sf_param_desc{"compression", SF_PARAM_ENUM, "", "zstd", 0, 0, "zstd|lz4|none", "chunk compression", 0},
    sf::param_int("chunk_kib", "KiB", "1024", 1, 262144, "a chunk closes when its records reach this size"),
    sf::param_double("chunk_s", "s", "1", 0.01, 3600, "... or when it is this old: what a SIGKILL can lose at most"),
    sf::param_double("state_rate_hz", "Hz", "100", 0, 1e7,
                     "the arm's topics (ee_pose, ee_deflection, joint_states, tf, arm_markers): scans per second at "
                     "most (0: every scan)"),
    sf::param_string("namespace", "strainflow",
                     "ROS 2 namespace of the topics (/<namespace>/scans, ...), as the ros2 "
                     "sink's"),
    sf::param_double("max_file_mb", "MB", "0", 0, 1e7, "start the next file past this size (0: never)"),
    sf::param_double("max_file_s", "s", "0", 0, 1e9, "start the next file after this long (0: never)"),
    sf::param_string("calibration", "", "calibration notes stored with the recording (free text)"),
};

class McapSink : public sf::Node {
 public:
  static constexpr const char* kHints = "io";  // writes files or sockets: a thread of its own under threads: auto

 public:
  McapSink(const sf::Params& p, const sf_robot& robot)
      : robot_(robot), path_(p.str("path")), calibration_(p.str("calibration")), ns_(p.str("namespace")) {
    if (path_.empty()) throw sf::ParamError("path", "must not be empty");
    if (const std::string why = sf::ros2::namespace_error(ns_); !why.empty()) throw sf::ParamError("namespace", why);
    inputs_ = {"*"};
    opts_.compression = p.str("compression") == "none" ? "" : p.str("compression");
    opts_.chunk_bytes = static_cast<size_t>(p.integer("chunk_kib")) * 1024;
    chunk_ns_ = static_cast<int64_t>(p.num("chunk_s") * 1e9);
    rate_hz_ = p.num("state_rate_hz");
    max_bytes_ = static_cast<uint64_t>(p.num("max_file_mb") * 1e6);
    max_ns_ = static_cast<int64_t>(p.num("max_file_s") * 1e9);
  }

  void bind(const sf_binding& b) override {
    Node::bind(b);
    sf::rec::header_from_binding(b, calibration_, header_, cols_, &robot_);
    // The arm's topics, when the run has every channel they are made of.
    arm_.reset();
    rows_.reset();
    const auto& names = header_.channels;
    if (std::find(names.begin(), names.end(), sf::channels::eecp_outputs().front()) == names.end())
      return;  // no estimate: the scans alone
    std::unique_ptr<sf::ros2::ArmMessages> arm;
    try {
      arm = std::make_unique<sf::ros2::ArmMessages>(robot_, ns_);
    } catch (const std::invalid_argument& e) {  // links that make no tf tree: the scans are still recorded
      std::fprintf(stderr, "mcap sink: no ee_pose, tf or markers in '%s': %s\n", path_.c_str(), e.what());
      return;
    }
    if (const std::string n = sf::ros2::ArmRows::missing(*arm, names); !n.empty()) {
      std::fprintf(stderr, "mcap sink: no ee_pose, tf or markers in '%s': its input has no channel '%s'\n",
                   path_.c_str(), n.c_str());
      return;
    }
    rows_ = std::make_unique<sf::ros2::ArmRows>(*arm, names, rate_hz_);
    arm_ = std::move(arm);
  }

  void start() override {
    file_index_ = 0;
    open_file();
    d_.channels = static_cast<uint32_t>(cols_.size());
  }

  int process(sf_block& b) override {
    try {
      const int64_t now = sf::mono_ns();
      if ((max_bytes_ && w_->writer().bytes() >= max_bytes_) || (max_ns_ && now - file_start_ns_ >= max_ns_)) {
        close_file();
        ++file_index_;
        open_file();
      }
      sf::rec::from_block(b, binding_, cols_, d_);
      w_->write(d_);
      if (rows_)
        rows_->write(*bag_, d_, header_.mono_to_epoch_ns, static_cast<uint64_t>(now + header_.mono_to_epoch_ns));
      if (now - last_stats_ns_ >= 1'000'000'000) {
        write_stats(now);
        last_stats_ns_ = now;
      }
      if (now - chunk_opened_ns_ >= chunk_ns_) {
        w_->writer().flush_chunk();
        chunk_opened_ns_ = now;
      }
    } catch (const std::exception& e) {
      return fail(e.what());
    }
    return SF_OK;
  }

  void flush() override {
    if (w_) {
      write_stats(sf::mono_ns());
      w_->writer().flush_chunk();
    }
  }
  void stop() override { close_file(); }

 private:
  std::string file_name() const {
    if (!max_bytes_ && !max_ns_) return path_;
    const size_t dot = path_.rfind('.');
    const size_t slash = path_.rfind('/');
    const bool ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
    char n[16];
    std::snprintf(n, sizeof n, "_%04u", file_index_);
    return ext ? path_.substr(0, dot) + n + path_.substr(dot) : path_ + n;
  }

  void open_file() {
    header_.mono_to_epoch_ns = sf::rec::measure_epoch_offset_ns();
    const std::string name = file_name();
    sf::mcap::BagOptions bag;
    bag.ns = ns_;
    w_ = std::make_unique<sf::mcap::ScanWriter>(name, header_, opts_, bag);
    bag_ = std::make_unique<sf::ros2::ArmBag>(*w_, arm_.get(), ns_, true);
    file_start_ns_ = chunk_opened_ns_ = sf::mono_ns();
  }

  void close_file() {
    bag_.reset();
    if (w_) w_->close();
    w_.reset();
  }

  void write_stats(int64_t now) {
    sf_run_stats run;
    if (!sf::run_stats(binding_, run, nodes_)) return;
    bag_->diagnostics(nodes_, now + header_.mono_to_epoch_ns);
  }

  sf_robot robot_;  // valid until destroy(): for the joints' units and the arm's topics
  std::string path_, calibration_, ns_;
  sf::mcap::WriterOptions opts_;
  int64_t chunk_ns_ = 1'000'000'000, max_ns_ = 0;
  double rate_hz_ = 100;
  uint64_t max_bytes_ = 0;
  unsigned file_index_ = 0;
  sf::rec::Header header_;
  std::vector<int32_t> cols_;
  std::unique_ptr<sf::ros2::ArmMessages> arm_;  // null: the run has no estimate
  std::unique_ptr<sf::ros2::ArmRows> rows_;     // its inputs among the recorded channels, and its rate
  std::vector<sf_node_stats> nodes_;
  int64_t file_start_ns_ = 0, chunk_opened_ns_ = 0, last_stats_ns_ = 0;
  std::unique_ptr<sf::mcap::ScanWriter> w_;
  std::unique_ptr<sf::ros2::ArmBag> bag_;
  sf::rec::BlockData d_;
};

}  // namespace

STRAINFLOW_PLUGIN(
    McapSink, SF_KIND_SINK, "mcap", "1.0", "sink",
    "records the run to MCAP, a ROS 2 bag (chunked, indexed, zstd/lz4): raw scans, the arm's ROS 2 topics, diagnostics",
    kParams)
