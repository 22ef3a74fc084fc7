// SPDX-License-Identifier: Apache-2.0
// strainflow convert: between a recording (.sfrec), an MCAP file, an HDF5
// file and a Scan CSV, any way round. Every reader is a rec::BlockSource and every writer a
// BlockSink below, so each conversion is the same loop.
#include "convert.hpp"

#include <strainflow/hdf5_scans.hpp>
#include <strainflow/mcap_scans.hpp>
#include <strainflow/open_scans.hpp>
#include <strainflow/recording.hpp>
#include <strainflow/scan_csv.hpp>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "core/src/files.hpp"
#include "formats/ros2/ros2_bag.hpp"
#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"

namespace sf {

namespace {

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

class BlockSink {
 public:
  virtual ~BlockSink() = default;
  virtual void write(const rec::BlockData& b) = 0;
  virtual void close() = 0;
};

class CsvSink : public BlockSink {
 public:
  CsvSink(const std::string& out, const rec::Header& h) : out_(out) {
    f_ = std::fopen(out.c_str(), "w");
    if (!f_) throw std::runtime_error("cannot create '" + out + "': " + std::strerror(errno));
    std::string line = "seq";
    for (const auto& c : h.channels) line += "," + c;
    std::fprintf(f_, "%s\n", line.c_str());
  }
  ~CsvSink() override {
    if (f_) std::fclose(f_);
  }
  void write(const rec::BlockData& b) override {
    char buf[64];
    for (uint32_t i = 0; i < b.n; ++i) {
      line_.assign(buf, std::to_chars(buf, buf + sizeof buf, b.seq[i]).ptr);
      for (uint32_t c = 0; c < b.channels; ++c) {
        line_ += ',';
        line_.append(buf, std::to_chars(buf, buf + sizeof buf, b.samples[static_cast<size_t>(i) * b.channels + c]).ptr);
      }
      line_ += '\n';
      std::fputs(line_.c_str(), f_);
    }
  }
  void close() override {
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (rc != 0) throw std::runtime_error("writing '" + out_ + "' failed: " + std::strerror(errno));
  }

 private:
  std::string out_, line_;
  std::FILE* f_ = nullptr;
};

class RecSink : public BlockSink {
 public:
  RecSink(const std::string& out, const rec::Header& h) : w_(out, h, 1.0) {}
  void write(const rec::BlockData& b) override {
    const std::string e = w_.write(b);
    if (!e.empty()) throw std::runtime_error(e);
  }
  void close() override {
    const std::string e = w_.sync();
    if (!e.empty()) throw std::runtime_error(e);
  }

 private:
  rec::Writer w_;
};

// The arm a recording's estimate belongs to, for its ROS 2 topics.
struct ArmSource {
  std::shared_ptr<const RobotAbi> robot;   // owns what `arm` reads of the robot
  std::unique_ptr<ros2::ArmMessages> arm;  // null: no topics
  double rate_hz = 100;
};

class McapSink : public BlockSink {
 public:
  McapSink(const std::string& tmp, const std::string& out, const rec::Header& h, const std::string& compression,
           ArmSource arm)
      : h_(h), w_(tmp, h, options(compression), bag_options(out)), arm_(std::move(arm)) {
    if (arm_.arm) rows_ = std::make_unique<ros2::ArmRows>(*arm_.arm, h.channels, arm_.rate_hz);
    bag_ = std::make_unique<ros2::ArmBag>(w_, arm_.arm.get(), "strainflow", false);
  }
  void write(const rec::BlockData& b) override {
    w_.write(b);
    if (rows_) rows_->write(*bag_, b, h_.mono_to_epoch_ns, rec::epoch_now_ns());
  }
  void close() override {
    bag_.reset();
    w_.close();
  }

 private:
  static mcap::WriterOptions options(const std::string& c) {
    mcap::WriterOptions o;
    o.compression = c;
    return o;
  }
  static mcap::BagOptions bag_options(const std::string& out) {
    mcap::BagOptions o;
    o.file_name = out.substr(out.rfind('/') + 1);
    return o;
  }
  rec::Header h_;
  mcap::ScanWriter w_;
  ArmSource arm_;
  std::unique_ptr<ros2::ArmRows> rows_;
  std::unique_ptr<ros2::ArmBag> bag_;
};

class H5Sink : public BlockSink {
 public:
  H5Sink(const std::string& out, const rec::Header& h) : w_(out, h) {}
  void write(const rec::BlockData& b) override { w_.write(b); }
  void close() override { w_.close(); }

 private:
  h5::Writer w_;
};

// Every block of `src` into `dst`; the scans written.
uint64_t copy(rec::BlockSource& src, BlockSink& dst) {
  rec::BlockData b;
  uint64_t scans = 0;
  rec::ReadStatus st;
  while ((st = src.next(b)) == rec::ReadStatus::kBlock) {
    dst.write(b);
    scans += b.n;
  }
  dst.close();
  for (const auto& d : src.damage()) std::fprintf(stderr, "strainflow convert: %s\n", d.c_str());
  if (!src.damage().empty())
    std::fprintf(stderr, "strainflow convert: salvaged: %llu scans lost in %zu damaged stretches\n",
                 static_cast<unsigned long long>(src.lost_scans()), src.damage().size());
  if (st == rec::ReadStatus::kTruncated) std::fprintf(stderr, "strainflow convert: %s\n", src.truncation().c_str());
  return scans;
}

// A refusal before anything is written (exit 2).
struct Refusal : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The arm of a recording that holds the estimate (its EECP channels), for
// its topics: `robot_file`'s robot, which must be the one recorded with,
// or the recording's own robot file read back. No arm: no estimate.
ArmSource recorded_arm(const std::string& in, const rec::Header& h, const std::string& robot_file) {
  const std::string x = channels::eecp_outputs().front();
  if (std::find(h.channels.begin(), h.channels.end(), x) == h.channels.end()) return {};
  const std::string what = "'" + in + "' holds the estimate (channel '" + x + "')";
  std::shared_ptr<const RobotAbi> r;
  std::string text;
  if (!robot_file.empty()) {
    try {
      r = std::make_shared<const RobotAbi>(load_robot_model(robot_file, &text), robot_file);
    } catch (const std::exception& e) {
      throw Refusal(std::string("--robot: ") + e.what());
    }
    if (!h.robot.empty() && text != h.robot)
      throw Refusal("--robot '" + robot_file + "' is not the robot " + what +
                    " was recorded with (its text, or its URDF's sha256, differ)");
  } else if (h.robot.empty()) {
    throw Refusal(what + " but no robot file: give --robot FILE for the arm's ROS 2 topics, or --scans-only");
  } else {
    // The recording's own robot file, read back from a folder of its own.
    char dir[] = "/tmp/strainflow-convert-XXXXXX";
    if (!::mkdtemp(dir)) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
    const std::string file = std::string(dir) + "/robot.yaml";
    { std::ofstream(file, std::ios::binary) << h.robot; }
    try {
      // A sidecar names its URDF: an absolute or ../ path reaches a file
      // of this machine, which is the recorded one only if its digest is
      // (the recorded text carries it: "# urdf sha256: ...").
      r = std::make_shared<const RobotAbi>(load_robot_model(file), "the robot file of '" + in + "'");
      const std::string tag = "\n# urdf sha256: ";
      const size_t at = h.robot.rfind(tag);
      if (!r->model().urdf_file.empty() &&
          (at == std::string::npos ||
           h.robot.compare(at + tag.size(), std::string::npos, r->model().urdf_sha256 + "\n") != 0))
        throw std::runtime_error("the URDF its sidecar names (" + r->model().urdf_file +
                                 ") is not the one it was recorded with: their sha256 differ");
    } catch (const std::exception& e) {
      std::remove(file.c_str());
      ::rmdir(dir);
      throw Refusal(what + "; its robot file does not read on its own (" + e.what() +
                    "): give --robot FILE, the robot file it was recorded with, or --scans-only");
    }
    std::remove(file.c_str());
    ::rmdir(dir);
  }
  // The arm's topics need every channel they are made of.
  ArmSource a;
  a.robot = r;
  try {
    a.arm = std::make_unique<ros2::ArmMessages>(r->robot(), "strainflow");
  } catch (const std::invalid_argument& e) {
    throw Refusal(what + ", but its arm's ROS 2 topics cannot be written: " + e.what() + " (--scans-only)");
  }
  if (const std::string n = ros2::ArmRows::missing(*a.arm, h.channels); !n.empty())
    throw Refusal(what + " but not its channel '" + n +
                  "', which the arm's topics need: --scans-only writes the scans");
  return a;
}

}  // namespace

int cmd_convert(int argc, char** argv) {
  bool salvage = false, scans_only = false;
  std::string compression = "zstd", robot_file;
  double rate_hz = 100;
  std::vector<std::string> files;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--salvage") {
      salvage = true;
    } else if (a == "--compression") {
      if (i + 1 >= argc) return cli::usage_error("convert", "--compression needs a value");
      compression = argv[++i];
      if (compression != "zstd" && compression != "lz4" && compression != "none")
        return cli::usage_error("convert", "--compression: expected zstd, lz4 or none, found '" + compression + "'");
    } else if (a == "--robot") {
      if (i + 1 >= argc) return cli::usage_error("convert", "--robot needs a robot file");
      robot_file = argv[++i];
    } else if (a == "--state-rate") {
      if (i + 1 >= argc) return cli::usage_error("convert", "--state-rate needs scans per second");
      const std::string v = argv[++i];
      const char* end = v.data() + v.size();
      const auto r = std::from_chars(v.data(), end, rate_hz);
      if (v.empty() || r.ec != std::errc() || r.ptr != end || !(rate_hz >= 0 && rate_hz <= 1e9))
        return cli::usage_error("convert", "--state-rate: expected scans per second from 0 to 1e9, found '" + v + "'");
    } else if (a == "--scans-only") {
      scans_only = true;
    } else if (a.size() > 1 && a[0] == '-') {
      return cli::usage_error("convert", cli::unknown_option("convert", a));
    } else {
      files.push_back(a);
    }
  }
  if (files.size() != 2)
    return cli::usage_error("convert",
                            files.size() < 2 ? "expected IN and OUT" : "unexpected argument '" + files[2] + "'");
  const std::string in = files[0], out = files[1];
  std::vector<FileUse> checked = {{"IN", in, false}, {"OUT", out, true}};
  if (!robot_file.empty()) checked.push_back({"--robot", robot_file, false});
  if (const std::string why = file_refusal(checked); !why.empty()) return cli::usage_error("convert", why);
  const bool from_h5 = h5::Reader::is_hdf5(in);
  const bool from_recording = from_h5 || mcap::is_recording(in);
  if (!from_recording && !ends_with(in, ".csv")) {
    std::fprintf(stderr, "strainflow convert: '%s' is neither a recording (.sfrec, .mcap, .h5) nor a Scan CSV (.csv)\n",
                 in.c_str());
    return cli::kExitUsage;
  }
  const bool to_csv = ends_with(out, ".csv"), to_rec = ends_with(out, ".sfrec"), to_mcap = ends_with(out, ".mcap"),
             to_h5 = ends_with(out, ".h5");
  if (!to_csv && !to_rec && !to_mcap && !to_h5) {
    std::fprintf(stderr, "strainflow convert: OUT '%s': expected a name ending .csv, .sfrec, .mcap or .h5\n",
                 out.c_str());
    return cli::kExitUsage;
  }
  // Written beside OUT and renamed at the end: OUT is whole or untouched.
  const std::string tmp = out + ".partial-" + std::to_string(::getpid());
  try {
    uint64_t n = 0;
    {
      std::unique_ptr<rec::BlockSource> src;
      src = open_scans(in, salvage);
      ArmSource arm;
      if (to_mcap && !scans_only) arm = recorded_arm(in, src->header(), robot_file);
      arm.rate_hz = rate_hz;
      if (to_mcap && src->header().mono_to_epoch_ns == 0)
        std::fprintf(stderr,
                     "strainflow convert: '%s' keeps no clock offset (written before strainflow kept one): log times "
                     "are the acquisition clock's, not the Unix epoch\n",
                     in.c_str());
      std::unique_ptr<BlockSink> dst;
      if (to_csv) dst = std::make_unique<CsvSink>(tmp, src->header());
      if (to_rec) dst = std::make_unique<RecSink>(tmp, src->header());
      if (to_mcap)
        dst = std::make_unique<McapSink>(tmp, out, src->header(), compression == "none" ? "" : compression,
                                         std::move(arm));
      if (to_h5) dst = std::make_unique<H5Sink>(tmp, src->header());
      n = copy(*src, *dst);
    }
    if (std::rename(tmp.c_str(), out.c_str()) != 0)
      throw std::runtime_error("renaming '" + tmp + "' to '" + out + "': " + std::strerror(errno));
    std::fprintf(stderr, "strainflow convert: %s -> %s: %llu scans\n", in.c_str(), out.c_str(),
                 static_cast<unsigned long long>(n));
    return cli::kExitCompleted;
  } catch (const Refusal& e) {
    std::remove(tmp.c_str());
    return cli::usage_error("convert", e.what());
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    std::fprintf(stderr, "strainflow convert: %s\n", e.what());
    return cli::kExitFailed;
  }
}

}  // namespace sf
