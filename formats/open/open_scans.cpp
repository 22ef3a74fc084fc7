// SPDX-License-Identifier: Apache-2.0
#include <strainflow/hdf5_scans.hpp>
#include <strainflow/mcap_scans.hpp>
#include <strainflow/open_scans.hpp>

#include <strainflow/channel_roles.hpp>
#include <strainflow/scan_csv.hpp>

#include <sys/stat.h>
#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace sf {

namespace {

// A seq cell, or throws naming the row.
uint64_t parse_seq(const char*& p, const char* end, const std::string& where) {
  uint64_t v = 0;
  const char* next = scan_csv::parse_seq(p, end, v);
  if (!next)
    throw std::runtime_error(where + ": seq: expected a whole number >= 0, found '" +
                             std::string(p, static_cast<size_t>(std::find(p, end, ',') - p)) + "'");
  p = next;
  return v;
}

// A Scan CSV, read in blocks of 1024 scans (it has no acquisition times or flags).
class ScanCsvReader : public rec::BlockSource {
 public:
  explicit ScanCsvReader(const std::string& in) : in_(in), f_(in) {
    if (!f_) throw std::runtime_error("cannot open '" + in + "'");
    std::string line;
    if (!std::getline(f_, line)) throw std::runtime_error(in + ": empty (expected a header row)");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    scan_csv::strip_bom(line);
    std::stringstream hs(line);
    for (std::string name; std::getline(hs, name, ','); ++cols_) {
      if (name == "seq") {
        seq_col_ = cols_;
        continue;
      }
      h_.channels.push_back(name);
      h_.units.push_back(channels::unit_of(name));  // a Scan CSV names no robot: no joint units
    }
    h_.calibration = "converted from " + in;
  }
  const rec::Header& header() const override { return h_; }
  std::string truncation() const override { return ""; }
  const std::vector<std::string>& damage() const override { return none_; }
  uint64_t lost_scans() const override { return 0; }
  uint64_t offset() const override { return 0; }
  uint64_t size() const override { return 0; }

  rec::ReadStatus next(rec::BlockData& b) override {
    b = rec::BlockData{};
    b.channels = static_cast<uint32_t>(h_.channels.size());
    std::string line;
    while (b.n < 1024 && std::getline(f_, line)) {
      ++line_no_;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      const std::string where = in_ + ":" + std::to_string(line_no_);
      const char* p = line.c_str();
      const char* end = p + line.size();
      uint64_t seq = scans_;
      for (int c = 0; c < cols_; ++c) {
        if (c == seq_col_) {
          seq = parse_seq(p, end, where);
        } else {
          double v = 0;
          const auto r = std::from_chars(p, end, v);
          if (r.ec != std::errc())
            throw std::runtime_error(where + ": column " + std::to_string(c + 1) + ": not a number");
          b.samples.push_back(v);
          p = r.ptr;
        }
        if (c + 1 < cols_) {
          if (p == end || *p != ',')
            throw std::runtime_error(where + ": expected " + std::to_string(cols_) + " columns");
          ++p;
        } else if (p != end) {
          // A value beyond the header's columns would be dropped unseen.
          throw std::runtime_error(where + ": more values than the header's " + std::to_string(cols_) + " columns");
        }
      }
      b.seq.push_back(seq);
      b.t_ns.push_back(0);  // a Scan CSV has no acquisition times
      b.flags.push_back(0);
      ++b.n;
      ++scans_;
    }
    return b.n ? rec::ReadStatus::kBlock : rec::ReadStatus::kEnd;
  }

 private:
  std::string in_;
  std::ifstream f_;
  rec::Header h_;
  int seq_col_ = -1, cols_ = 0;
  uint64_t scans_ = 0, line_no_ = 1;
  std::vector<std::string> none_;
};

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

}  // namespace

std::unique_ptr<rec::BlockSource> open_scan_csv(const std::string& path) {
  return std::make_unique<ScanCsvReader>(path);
}

std::unique_ptr<rec::BlockSource> open_scans(const std::string& path, bool salvage) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw std::runtime_error("cannot open '" + path + "': no such file");
  if (!S_ISREG(st.st_mode)) throw std::runtime_error("'" + path + "' is not a regular file");
  if (h5::Reader::is_hdf5(path)) return std::make_unique<h5::Reader>(path);
  if (mcap::is_recording(path)) return mcap::open_recording(path, salvage);
  if (ends_with(path, ".csv")) return open_scan_csv(path);
  throw std::runtime_error("'" + path + "' is neither a recording (.sfrec, .mcap, .h5) nor a Scan CSV (.csv)");
}

}  // namespace sf
