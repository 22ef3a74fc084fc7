// SPDX-License-Identifier: Apache-2.0
// strainflow's scans in HDF5 (.h5), for h5py, MATLAB's h5read and any
// HDF5 reader. One dataset per group of channels, each chunked (4096 scans)
// and compressed (shuffle + deflate), rows are scans:
//   /sequence             uint64 [n]      sequence numbers
//   /acquisition_time_ns  int64  [n]      CLOCK_MONOTONIC ns (0 from a Scan CSV)
//   /flags                uint32 [n]      quality flags (OR over the path)
//   /time                 float64 [n, k]  the channel t (s), when recorded
//   /strains              float64 [n, k]  every strain channel
//   /joints               float64 [n, k]  joint angles and actuator strokes
//   /estimates            float64 [n, k]  EECP, chain and link-tip estimates
//   /other                float64 [n, k]  every other channel (the sim's truth, ...)
// Each 2-D dataset carries the attributes `channels` and `units` (comma-
// separated, one per column); the file carries `channels` and `units` (all,
// in the recording's order), `calibration`, `robot`, `graph` and `format`
// ("strainflow-hdf5 1").
#pragma once

#include <strainflow/recording.hpp>

#include <memory>
#include <string>
#include <vector>

namespace sf::h5 {

class Writer {
 public:
  Writer(const std::string& path, const rec::Header& h);  // throws naming the path
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  void write(const rec::BlockData& b);  // throws
  void close();                         // throws

  struct Impl;

 private:
  void flush_rows();  // the scans held, up to a chunk, into the datasets
  std::unique_ptr<Impl> impl_;
};

// The scans of a .h5 written by Writer, as a recording reads. The HDF5
// library runs in a child process (it is not safe on crafted files): a
// child that crashes, or sends nothing for `timeout_ms`, is a refused file.
// The child dies with the thread that constructed the Reader
// (PR_SET_PDEATHSIG, so that it never outlives a killed parent): construct
// it on a thread that lives as long as the Reader does.
class Reader : public rec::BlockSource {
 public:
  static constexpr int kTimeoutMs = 20000;
  // throws: not HDF5, not strainflow's layout, refused as hostile
  explicit Reader(const std::string& path, int timeout_ms = kTimeoutMs);
  ~Reader() override;
  const rec::Header& header() const override;
  rec::ReadStatus next(rec::BlockData& out) override;
  std::string truncation() const override { return ""; }
  const std::vector<std::string>& damage() const override { return none_; }
  uint64_t lost_scans() const override { return 0; }
  uint64_t offset() const override;
  uint64_t size() const override;

  static bool is_hdf5(const std::string& path);
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  std::vector<std::string> none_;
};

// The group a channel's dataset is (strains, joints, time, estimates, other).
std::string group_of(const std::string& channel, const std::string& unit);

}  // namespace sf::h5
