// SPDX-License-Identifier: Apache-2.0
// replay: reads a Scan CSV (docs/model.md section 6: a header of channel
// names, one scan a row) or a strainflow recording (.sfrec, written by the
// record sink, an .mcap or an .h5; told apart by content) and feeds it to the pipeline at the
// recorded pace, N times faster, or as fast as possible. The channels are
// read at create, so validation knows what the file carries; a stage
// needing a channel it lacks is an error naming the channel. Scans stream
// from the file. A recording keeps its sequence numbers and quality flags;
// a truncated recording is replayed up to its last whole block and the cut
// reported.
#include <unistd.h>
#include <strainflow/hdf5_scans.hpp>
#include <strainflow/mcap_scans.hpp>
#include <strainflow/open_scans.hpp>
#include <strainflow/plugin.hpp>
#include <strainflow/recording.hpp>
#include <strainflow/scan_csv.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>

namespace {

constexpr sf_param_desc kParams[] = {
    sf_param_desc{"path", SF_PARAM_STRING, "", nullptr, 0, 0, nullptr,
                  "Scan CSV, .sfrec, .mcap or .h5 recording to read (relative: to the graph's folder)",
                  SF_PARAM_REQUIRED | SF_PARAM_INPUT_FILE},
    sf::param_double("speed", "", "0", 0, 1e6,
                     "pace: 1 = as recorded (from channel t), N = N times faster, 0 = as fast as possible"),
    sf::param_bool("loop", "false", "start again at the end of the file (stress runs)"),
    sf::param_bool("progress", "true", "show a progress bar on a terminal"),
    sf::param_bool(
        "salvage", "false",
        "a recording's damaged blocks are skipped and the sequence numbers lost reported (default: an error)"),
};

class Replay : public sf::Node {
 public:
  Replay(const sf::Params& p, const sf_robot&) : path_(p.str("path")) {
    speed_ = p.num("speed");
    loop_ = p.flag("loop");
    salvage_ = p.flag("salvage");
    progress_ = p.flag("progress") && isatty(2);
    if (sf::mcap::is_recording(path_) || sf::h5::Reader::is_hdf5(path_)) {
      recording_ = true;
      outputs_ = sf::open_scans(path_, false)->header().channels;
    } else {
      read_csv_header();
    }
    for (size_t k = 0; k < outputs_.size(); ++k)
      if (outputs_[k] == "t") t_out_ = static_cast<int>(k);
    if (speed_ > 0 && t_out_ < 0)
      throw sf::ParamError("speed", "pacing needs a channel 't', which '" + path_ + "' lacks (use speed: 0)");
  }

  void start() override {
    values_.assign(outputs_.size(), 0.0);
    rewind();
    row_ = 0;
    seq_next_ = 0;
    pending_ = false;
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const int64_t deadline = sf::mono_ns() + timeout_ns;
    for (uint32_t k = 0; k < max; ++k) {
      if (!pending_) {
        const int rc = next_scan();
        if (rc == SF_END) {
          if (loop_ && row_ > 0 && !truncated_) {
            rewind();
            continue;
          }
          done_progress();
          return SF_END;
        }
        if (rc < 0) return rc;
        pending_ = true;
      }
      if (speed_ > 0) {  // pace by the recorded time channel
        const double t = values_[t_out_];
        if (std::isnan(t_first_)) {
          t_first_ = t;
          t0_ns_ = sf::mono_ns();
        }
        const int64_t due = t0_ns_ + static_cast<int64_t>((t - t_first_) / speed_ * 1e9);
        const int64_t now = sf::mono_ns();
        if (due > now) {
          if (b.n > 0 || due > deadline) {
            if (b.n == 0) sf::sleep_until_ns(deadline);
            return SF_OK;  // hand over what we have; the scan stays pending
          }
          sf::sleep_until_ns(due);
        }
      }
      const uint32_t i = b.n++;
      for (size_t c = 0; c < values_.size(); ++c) sf::column(b, out_col(c))[i] = values_[c];
      b.seq[i] = has_seq_ ? seq_ : seq_next_;
      seq_next_ = b.seq[i] + 1;
      b.t_ns[i] = sf::mono_ns();  // acquired into this pipeline now
      sf::flag_column(b, binding_.flag_col)[i] |= flags_;
      pending_ = false;
      ++row_;
      if (progress_ && (row_ & 0xffff) == 0) show_progress();
    }
    return SF_OK;
  }

  void stop() override { close(); }
  ~Replay() override {
    close();
    std::free(buf_);
  }

 private:
  // --- sources -------------------------------------------------------------

  void read_csv_header() {
    std::ifstream f(path_);
    if (!f) throw sf::ParamError("path", "cannot open '" + path_ + "': " + std::strerror(errno));
    std::string header;
    if (!std::getline(f, header)) throw sf::ParamError("path", "'" + path_ + "' is empty (expected a header row)");
    if (!header.empty() && header.back() == '\r') header.pop_back();
    sf::scan_csv::strip_bom(header);
    std::stringstream ss(header);
    int idx = 0;
    for (std::string name; std::getline(ss, name, ','); ++idx) {
      if (name.empty()) throw std::invalid_argument(path_ + ":1: column " + std::to_string(idx + 1) + " has no name");
      if (name == "seq") {
        seq_field_ = idx;
        continue;
      }
      for (const auto& o : outputs_)
        if (o == name) throw std::invalid_argument(path_ + ":1: column '" + name + "' appears twice");
      field_to_output_.push_back({idx, static_cast<int>(outputs_.size())});
      outputs_.push_back(name);
    }
    n_fields_ = idx;
  }

  void rewind() {
    close();
    t_first_ = NAN;
    t0_ns_ = 0;
    if (recording_) {
      reader_ = sf::open_scans(path_, salvage_);
      damage_reported_ = 0;
      blk_ = sf::rec::BlockData{};
      blk_i_ = 0;
      return;
    }
    file_ = std::fopen(path_.c_str(), "r");
    if (!file_) throw std::runtime_error("cannot open '" + path_ + "': " + std::strerror(errno));
    std::fseek(file_, 0, SEEK_END);
    size_ = std::ftell(file_);
    std::fseek(file_, 0, SEEK_SET);
    line_no_ = 0;
    next_line();  // the header
    fields_.assign(n_fields_, 0.0);
  }

  void close() {
    if (file_) std::fclose(file_);
    file_ = nullptr;
    reader_.reset();
  }

  // The next scan into values_, seq_ / has_seq_ and flags_.
  int next_scan() { return recording_ ? next_recorded() : next_csv_row(); }

  int next_recorded() {
    while (blk_i_ >= blk_.n) {
      sf::rec::ReadStatus st;
      try {
        st = reader_->next(blk_);
      } catch (const std::exception& e) {
        return fail(e.what());
      }
      report_damage();
      if (st == sf::rec::ReadStatus::kEnd) return SF_END;
      if (st == sf::rec::ReadStatus::kTruncated) {
        std::fprintf(stderr, "replay: %s\n", reader_->truncation().c_str());
        truncated_ = true;
        return SF_END;
      }
      blk_i_ = 0;
    }
    const size_t c = blk_.channels;
    for (size_t k = 0; k < c; ++k) values_[k] = blk_.samples[blk_i_ * c + k];
    seq_ = blk_.seq[blk_i_];
    has_seq_ = true;
    flags_ = blk_.flags[blk_i_];
    ++blk_i_;
    return SF_OK;
  }

  // Salvage: each damaged stretch skipped, once, on stderr (the sinks count
  // the lost scans as the board's gaps).
  void report_damage() {
    const auto& d = reader_->damage();
    for (; damage_reported_ < d.size(); ++damage_reported_)
      std::fprintf(stderr, "replay: %s\n", d[damage_reported_].c_str());
  }

  bool next_line() {
    ssize_t n = getline(&buf_, &cap_, file_);
    if (n < 0) return false;
    ++line_no_;
    while (n > 0 && (buf_[n - 1] == '\n' || buf_[n - 1] == '\r')) buf_[--n] = '\0';
    line_end_ = buf_ + n;
    return true;
  }

  int next_csv_row() {
    do {
      if (!next_line()) return SF_END;
    } while (buf_[0] == '\0');  // blank lines are skipped
    char* p = buf_;
    for (int f = 0; f < n_fields_; ++f) {
      const int rc = f == seq_field_ ? read_seq(f, p) : read_value(f, p);
      if (rc < 0) return rc;
      // After field f: a comma before the next one, the line's end after the last.
      if (f + 1 < n_fields_) {
        if (*p != ',')
          return fail(path_ + ":" + std::to_string(line_no_) + ": expected " + std::to_string(n_fields_) +
                      " columns, found " + std::to_string(f + 1));
        ++p;
      } else if (*p != '\0') {
        return fail(path_ + ":" + std::to_string(line_no_) + ": more than the header's " + std::to_string(n_fields_) +
                    " columns");
      }
    }
    for (const auto& fo : field_to_output_) values_[fo.second] = fields_[fo.first];
    has_seq_ = seq_field_ >= 0;
    flags_ = 0;
    return SF_OK;
  }

  std::string cell(const char* p) const {
    const char* stop = std::strchr(p, ',');
    return std::string(p, stop ? static_cast<size_t>(stop - p) : std::strlen(p));
  }

  // A value; an empty cell is a missing value (NaN, flagged downstream).
  int read_value(int f, char*& p) {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p && *p != ',' && *p != '\0')
      return fail(path_ + ":" + std::to_string(line_no_) + ": column " + std::to_string(f + 1) + " ('" + name_of(f) +
                  "'): not a number: '" + cell(p) + "'");
    fields_[f] = end == p ? NAN : v;
    p = end;
    return SF_OK;
  }

  int read_seq(int f, char*& p) {
    const char* next = sf::scan_csv::parse_seq(p, line_end_, seq_);
    if (!next)
      return fail(path_ + ":" + std::to_string(line_no_) + ": column " + std::to_string(f + 1) +
                  " ('seq'): expected a whole number >= 0, found '" + cell(p) + "'");
    p = buf_ + (next - buf_);
    return SF_OK;
  }

  std::string name_of(int field) const {
    if (field == seq_field_) return "seq";
    for (const auto& fo : field_to_output_)
      if (fo.first == field) return outputs_[fo.second];
    return "?";
  }

  // --- progress --------------------------------------------------------------

  void show_progress() {
    double frac = 0;
    if (recording_ && reader_) {
      frac = reader_->size() ? static_cast<double>(reader_->offset()) / static_cast<double>(reader_->size()) : 0;
    } else if (file_ && size_ > 0) {
      frac = static_cast<double>(std::ftell(file_)) / static_cast<double>(size_);
    }
    const int w = 30, fill = static_cast<int>(frac * w);
    std::fprintf(stderr, "\r\033[Kreplay [%.*s%*s] %3.0f%% %llu scans", fill, "##############################",
                 w - fill, "", 100 * frac, static_cast<unsigned long long>(row_));
    std::fflush(stderr);
  }
  void done_progress() {
    if (progress_) std::fprintf(stderr, "\r\033[K");
  }

  std::string path_;
  double speed_ = 0;
  bool loop_ = false, progress_ = false, pending_ = false, recording_ = false, truncated_ = false, salvage_ = false;
  size_t damage_reported_ = 0;
  int t_out_ = -1;
  std::vector<double> values_;  // the current scan, per output channel
  uint64_t seq_ = 0, seq_next_ = 0, row_ = 0;
  bool has_seq_ = false;
  uint32_t flags_ = 0;
  double t_first_ = NAN;
  int64_t t0_ns_ = 0;
  // CSV
  int seq_field_ = -1, n_fields_ = 0;
  std::vector<std::pair<int, int>> field_to_output_;  // (CSV field, output index)
  std::vector<double> fields_;
  std::FILE* file_ = nullptr;
  char* buf_ = nullptr;
  size_t cap_ = 0;
  long size_ = 0;
  uint64_t line_no_ = 0;
  const char* line_end_ = nullptr;  // of the line in buf_
  // recording
  std::unique_ptr<sf::rec::BlockSource> reader_;
  sf::rec::BlockData blk_;
  uint32_t blk_i_ = 0;
};

}  // namespace

// Role "recorded": the graph refuses `drop` edges behind it (recorded data
// is never thrown away; the replay just waits).
STRAINFLOW_PLUGIN(
    Replay, SF_KIND_DRIVER, "replay", "1.1", "recorded",
    "replays a Scan CSV or a .sfrec or .mcap recording at the recorded pace, N times faster, or as fast as possible",
    kParams)
