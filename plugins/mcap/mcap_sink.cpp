// SPDX-License-Identifier: Apache-2.0
// mcap sink: the run into MCAP files (formats/mcap), for Foxglove,
// Lichtblick, PlotJuggler and any MCAP reader: /scans (every visible
// channel, a block per message, in CDR), /eecp and /tips (one message per scan, at
// most state_rate_hz), /stats (the run's per-node statistics, once a
// second); the robot, the graph, the channel map and units as metadata and
// attachments. Chunks close at chunk_kib or chunk_s, whichever first, and
// are written out at once: a run killed with SIGKILL leaves a file readable
// to its last chunk (convert rewrites it with a summary). Files rotate at
// max_file_mb or max_file_s.
#include <strainflow/channels.hpp>
#include <strainflow/json.hpp>
#include <strainflow/mcap_scans.hpp>
#include <strainflow/plugin.hpp>

#include <charconv>
#include <chrono>
#include <cmath>
#include <memory>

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
                     "/eecp and /tips messages per second at most (0: every scan)"),
    sf::param_double("max_file_mb", "MB", "0", 0, 1e7, "start the next file past this size (0: never)"),
    sf::param_double("max_file_s", "s", "0", 0, 1e9, "start the next file after this long (0: never)"),
    sf::param_string("calibration", "", "calibration notes stored with the recording (free text)"),
};

int64_t epoch_offset_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
             .count() -
         sf::mono_ns();
}

void put_number(std::string& o, double v) { sf::append_json_double(o, v); }

class McapSink : public sf::Node {
 public:
  static constexpr const char* kHints = "io";  // writes files or sockets: a thread of its own under threads: auto

 public:
  McapSink(const sf::Params& p, const sf_robot& robot)
      : robot_(robot),
        path_(p.str("path")),
        calibration_(p.str("calibration")),
        tip_names_(sf::channels::all_tips(robot)) {
    if (path_.empty()) throw sf::ParamError("path", "must not be empty");
    inputs_ = {"*"};
    opts_.compression = p.str("compression") == "none" ? "" : p.str("compression");
    opts_.chunk_bytes = static_cast<size_t>(p.integer("chunk_kib")) * 1024;
    chunk_ns_ = static_cast<int64_t>(p.num("chunk_s") * 1e9);
    const double r = p.num("state_rate_hz");
    state_period_ns_ = r > 0 ? static_cast<int64_t>(1e9 / r) : 0;
    max_bytes_ = static_cast<uint64_t>(p.num("max_file_mb") * 1e6);
    max_ns_ = static_cast<int64_t>(p.num("max_file_s") * 1e9);
  }

  void bind(const sf_binding& b) override {
    namespace ch = sf::channels;
    Node::bind(b);
    sf::rec::header_from_binding(b, calibration_, header_, cols_, &robot_);
    auto col_of = [&](const std::string& n) -> int32_t {
      for (uint32_t i = 0; i < b.n_visible; ++i)
        if (n == b.visible_names[i]) return b.visible_cols[i];
      return -1;
    };
    auto group = [&](const std::vector<std::string>& names, Group& g) {
      g = Group{};
      for (const auto& n : names)
        if (col_of(n) < 0) return;
      g.names = names;
      for (const auto& n : names) g.cols.push_back(col_of(n));
    };
    group(ch::eecp_outputs(), eecp_);
    group(tip_names_, tips_);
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
        w_->close();
        ++file_index_;
        open_file();
      }
      sf::rec::from_block(b, binding_, cols_, d_);
      w_->write(d_);
      const uint64_t pub = static_cast<uint64_t>(now + epoch_ns_);
      for (uint32_t i = 0; i < b.n; ++i) {
        if (state_period_ns_ && b.t_ns[i] < next_state_ns_) continue;
        next_state_ns_ = b.t_ns[i] + state_period_ns_;
        write_state(eecp_, b, i, d_.flags[i], pub);
        write_state(tips_, b, i, d_.flags[i], pub);
      }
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
  void stop() override {
    if (w_) w_->close();
    w_.reset();
  }

 private:
  struct Group {
    std::vector<std::string> names;
    std::vector<int32_t> cols;
    uint16_t channel = 0;
    uint32_t sequence = 0;
  };

  std::string file_name() const {
    if (!max_bytes_ && !max_ns_) return path_;
    const size_t dot = path_.rfind('.');
    const size_t slash = path_.rfind('/');
    const bool ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
    char n[16];
    std::snprintf(n, sizeof n, "_%04u", file_index_);
    return ext ? path_.substr(0, dot) + n + path_.substr(dot) : path_ + n;
  }

  static std::string state_schema(const std::string& title, const std::vector<std::string>& names) {
    std::string p =
        "\"seq\":{\"type\":\"integer\"},\"t\":{\"type\":\"number\",\"description\":\"acquisition time, s\"},"
        "\"flags\":{\"type\":\"integer\"}";
    for (const auto& n : names) {
      p += ',';
      sf::append_json_string(p, n);
      p += ":{\"type\":[\"number\",\"string\"]}";
    }
    return "{\"title\":\"" + title + "\",\"type\":\"object\",\"properties\":{" + p + "}}";
  }

  void open_file() {
    epoch_ns_ = epoch_offset_ns();
    w_ = std::make_unique<sf::mcap::ScanWriter>(file_name(), header_, opts_, epoch_ns_);
    auto& w = w_->writer();
    if (!eecp_.names.empty())
      eecp_.channel = w.add_channel(
          w.add_schema("strainflow.EecpState", "jsonschema", state_schema("strainflow.EecpState", eecp_.names)),
          "/eecp", "json");
    if (!tips_.names.empty())
      tips_.channel = w.add_channel(
          w.add_schema("strainflow.LinkTips", "jsonschema", state_schema("strainflow.LinkTips", tips_.names)), "/tips",
          "json");
    stats_channel_ = w.add_channel(
        w.add_schema("strainflow.NodeStats", "jsonschema",
                     "{\"title\":\"strainflow.NodeStats\",\"type\":\"object\",\"properties\":{\"elapsed_s\":{\"type\":"
                     "\"number\"},\"nodes\":{\"type\":\"array\"}}}"),
        "/stats", "json");
    file_start_ns_ = chunk_opened_ns_ = sf::mono_ns();
    eecp_.sequence = tips_.sequence = stats_sequence_ = 0;
  }

  void write_state(Group& g, const sf_block& b, uint32_t i, uint32_t flags, uint64_t pub) {
    if (g.names.empty()) return;
    std::string o = "{\"seq\":";
    char buf[24];
    o.append(buf, std::to_chars(buf, buf + sizeof buf, b.seq[i]).ptr);
    o += ",\"t\":";
    put_number(o, static_cast<double>(b.t_ns[i]) * 1e-9);
    o += ",\"flags\":";
    o.append(buf, std::to_chars(buf, buf + sizeof buf, flags).ptr);
    for (size_t k = 0; k < g.names.size(); ++k) {
      o += ',';
      sf::append_json_string(o, g.names[k]);
      o += ':';
      put_number(o, sf::column(b, g.cols[k])[i]);
    }
    o += '}';
    const int64_t t = b.t_ns[i] + epoch_ns_;
    w_->writer().write(g.channel, g.sequence++, t > 0 ? static_cast<uint64_t>(t) : 0, pub, o.data(), o.size());
  }

  void write_stats(int64_t now) {
    sf_run_stats run;
    std::vector<sf_node_stats> nodes;
    if (!sf::run_stats(binding_, run, nodes)) return;
    std::string o = "{\"elapsed_s\":";
    put_number(o, run.elapsed_s);
    o += ",\"nodes\":";
    sf::append_node_stats_json(o, nodes.data(), nodes.size());
    o += '}';
    const uint64_t t = static_cast<uint64_t>(now + epoch_ns_);
    w_->writer().write(stats_channel_, stats_sequence_++, t, t, o.data(), o.size());
  }

  sf_robot robot_;  // valid until destroy(): for the joints' units
  std::string path_, calibration_;
  std::vector<std::string> tip_names_;  // every flexible link's tips, the robot's order
  sf::mcap::WriterOptions opts_;
  int64_t chunk_ns_ = 1'000'000'000, state_period_ns_ = 10'000'000, max_ns_ = 0;
  uint64_t max_bytes_ = 0;
  unsigned file_index_ = 0;
  sf::rec::Header header_;
  std::vector<int32_t> cols_;
  Group eecp_, tips_;
  uint16_t stats_channel_ = 0;
  uint32_t stats_sequence_ = 0;
  int64_t epoch_ns_ = 0, file_start_ns_ = 0, chunk_opened_ns_ = 0, last_stats_ns_ = 0, next_state_ns_ = INT64_MIN;
  std::unique_ptr<sf::mcap::ScanWriter> w_;
  sf::rec::BlockData d_;
};

}  // namespace

STRAINFLOW_PLUGIN(McapSink, SF_KIND_SINK, "mcap", "1.0", "sink",
                  "records the run to MCAP (chunked, indexed, zstd/lz4): raw scans, EECP, tips, statistics", kParams)
