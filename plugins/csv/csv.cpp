// SPDX-License-Identifier: Apache-2.0
// csv sink: the Estimate CSV of docs/model.md section 6 (format: estimate)
// or every channel its input carries (format: scan, the Scan CSV that the
// replay driver reads). Numbers are written shortest-round-trip
// (std::to_chars), so they read back to the same double.
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace {

constexpr sf_param_desc kParams[] = {
    sf_param_desc{"path", SF_PARAM_STRING, "", nullptr, 0, 0, nullptr, "file to write (created or truncated at start)",
                  SF_PARAM_REQUIRED | SF_PARAM_OUTPUT_FILE},
    sf::param_enum(
        "format", "estimate|scan", "estimate",
        "estimate: seq, t, EECP pose, link tips, flags (docs/model.md 6); scan: seq and every input channel"),
    sf::param_list("extra", "", "more channels to append after flags (estimate format), comma-separated or a list"),
};

class Csv : public sf::Node {
 public:
  static constexpr const char* kHints = "io";  // writes files or sockets: a thread of its own under threads: auto

 public:
  Csv(const sf::Params& p, const sf_robot& robot) : path_(p.str("path")) {
    scan_ = p.str("format") == "scan";
    if (path_.empty()) throw sf::ParamError("path", "must not be empty");
    if (scan_) {
      inputs_ = {"*"};
    } else {
      inputs_ = {"t"};
      for (auto& c : sf::channels::estimate_columns(robot)) inputs_.push_back(c);
      n_estimate_ = inputs_.size();
      // A column twice would give the file two columns of one name.
      for (auto& c : p.list("extra")) {
        const auto own_end = inputs_.begin() + static_cast<long>(n_estimate_);  // (inputs_ grows)
        const bool own = c == "seq" || c == "flags" || std::find(inputs_.begin(), own_end, c) != own_end;
        if (own || std::find(inputs_.begin(), inputs_.end(), c) != inputs_.end())
          throw sf::ParamError("extra", "'" + c + "' is a column of the CSV already (" +
                                            (own ? "one of the Estimate CSV's own" : "named twice in extra") + ")");
        inputs_.push_back(c);
      }
    }
  }

  void bind(const sf_binding& b) override {
    Node::bind(b);
    cols_.clear();
    header_ = "seq";
    if (scan_) {
      for (uint32_t k = 0; k < b.n_visible; ++k) {
        cols_.push_back(b.visible_cols[k]);
        header_ += std::string(",") + b.visible_names[k];
      }
    } else {
      for (size_t k = 0; k < inputs_.size(); ++k) {
        cols_.push_back(b.input_cols[k]);
        header_ += "," + inputs_[k];
        if (k + 1 == n_estimate_) header_ += ",flags";
      }
    }
    header_ += "\n";
  }

  void start() override {
    f_ = std::fopen(path_.c_str(), "w");
    if (!f_) throw std::runtime_error("cannot create '" + path_ + "': " + std::strerror(errno));
    std::setvbuf(f_, nullptr, _IOFBF, 1 << 20);
    line_.resize(64 * (cols_.size() + 4));
    std::fputs(header_.c_str(), f_);
  }

  int process(sf_block& b) override {
    char* const base = line_.data();
    for (uint32_t i = 0; i < b.n; ++i) {
      char* p = base;
      char* const end = base + line_.size();
      p = std::to_chars(p, end, b.seq[i]).ptr;
      for (size_t k = 0; k < cols_.size(); ++k) {
        *p++ = ',';
        p = std::to_chars(p, end, sf::column(b, cols_[k])[i]).ptr;
        if (!scan_ && k + 1 == n_estimate_) {
          uint32_t fl = 0;
          for (uint32_t f = 0; f < binding_.n_visible_flags; ++f)
            fl |= sf::flag_column(b, binding_.visible_flag_cols[f])[i];
          *p++ = ',';
          p = std::to_chars(p, end, fl).ptr;
        }
      }
      *p++ = '\n';
      if (std::fwrite(base, 1, static_cast<size_t>(p - base), f_) != static_cast<size_t>(p - base))
        return fail("writing '" + path_ + "': " + std::strerror(errno));
    }
    return SF_OK;
  }

  void flush() override {
    if (f_ && std::fflush(f_) != 0) throw std::runtime_error("flushing '" + path_ + "': " + std::strerror(errno));
  }
  void stop() override {
    if (f_) {
      const int rc = std::fclose(f_);
      f_ = nullptr;
      if (rc != 0) throw std::runtime_error("closing '" + path_ + "': " + std::strerror(errno));
    }
  }
  ~Csv() override {
    if (f_) std::fclose(f_);
  }

 private:
  std::string path_;
  bool scan_ = false;
  size_t n_estimate_ = 0;
  std::vector<int32_t> cols_;
  std::string header_;
  std::vector<char> line_;
  std::FILE* f_ = nullptr;
};

}  // namespace

STRAINFLOW_PLUGIN(Csv, SF_KIND_SINK, "csv", "1.0", "sink",
                  "writes the Estimate CSV (docs/model.md 6) or a Scan CSV of every input channel", kParams)
