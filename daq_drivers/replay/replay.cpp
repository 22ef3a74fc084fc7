// replay: reads a Scan CSV (shared/MODEL.md section 6: a header of channel
// names, one scan a row) and feeds it to the pipeline at the recorded pace,
// N times faster, or as fast as possible. The header is read at create, so
// validation knows which channels the file carries; a stage needing one it
// lacks is an error naming the channel. Rows stream from the file.
#include <strainflow/plugin.hpp>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

namespace {

constexpr sf_param_desc kParams[] = {
    sf_param_desc{"path", SF_PARAM_STRING, "", nullptr, 0, 0, nullptr,
                  "Scan CSV to read (relative: to the graph's folder)", SF_PARAM_REQUIRED | SF_PARAM_INPUT_FILE},
    sf::param_double("speed", "", "0", 0, 1e6,
                     "pace: 1 = as recorded (from column t), N = N times faster, 0 = as fast as possible"),
    sf::param_bool("loop", "false", "start again at the end of the file (stress runs)"),
    sf::param_bool("progress", "true", "show a progress bar on a terminal"),
};

int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

class Replay : public sf::Node {
 public:
  Replay(const sf::Params& p, const sf_robot&) : path_(p.str("path")) {
    speed_ = p.num("speed");
    loop_ = p.flag("loop");
    progress_ = p.flag("progress") && isatty(2);
    std::ifstream f(path_);
    if (!f) throw std::invalid_argument("path: cannot open '" + path_ + "': " + std::strerror(errno));
    std::string header;
    if (!std::getline(f, header)) throw std::invalid_argument("path: '" + path_ + "' is empty (expected a header row)");
    if (!header.empty() && header.back() == '\r') header.pop_back();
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
      if (name == "t") t_field_ = idx;
      field_to_output_.push_back({idx, static_cast<int>(outputs_.size())});
      outputs_.push_back(name);
    }
    n_fields_ = idx;
    if (speed_ > 0 && t_field_ < 0)
      throw std::invalid_argument("speed: pacing needs a 't' column, which '" + path_ + "' lacks (use speed: 0)");
  }

  void start() override {
    file_ = std::fopen(path_.c_str(), "r");
    if (!file_) throw std::runtime_error("cannot open '" + path_ + "': " + std::strerror(errno));
    std::fseek(file_, 0, SEEK_END);
    size_ = std::ftell(file_);
    std::fseek(file_, 0, SEEK_SET);
    line_no_ = 0;
    next_line();  // header
    row_ = 0;
    t_first_ = NAN;
    t0_ns_ = 0;
    fields_.assign(n_fields_, 0.0);
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const int64_t deadline = mono_ns() + timeout_ns;
    for (uint32_t k = 0; k < max; ++k) {
      if (!pending_) {
        const int rc = parse_row();
        if (rc == SF_END) {
          if (loop_ && row_ > 0) {
            std::fseek(file_, 0, SEEK_SET);
            line_no_ = 0;
            next_line();
            t_first_ = NAN;
            t0_ns_ = 0;
            continue;
          }
          done_progress();
          return SF_END;
        }
        if (rc < 0) return rc;
        pending_ = true;
      }
      // Pace by the recorded time column.
      if (speed_ > 0) {
        const double t = fields_[t_field_];
        if (std::isnan(t_first_)) {
          t_first_ = t;
          t0_ns_ = mono_ns();
        }
        const int64_t due = t0_ns_ + static_cast<int64_t>((t - t_first_) / speed_ * 1e9);
        const int64_t now = mono_ns();
        if (due > now) {
          if (b.n > 0 || due > deadline) {
            if (b.n == 0) sleep_until(deadline);
            return SF_OK;  // hand over what we have; the row stays pending
          }
          sleep_until(due);
        }
      }
      const uint32_t i = b.n++;
      for (const auto& fo : field_to_output_) sf::column(b, out_col(fo.second))[i] = fields_[fo.first];
      b.seq[i] = seq_field_ >= 0 ? static_cast<uint64_t>(fields_[seq_field_]) : seq_next_;
      seq_next_ = b.seq[i] + 1;
      b.t_ns[i] = mono_ns();
      pending_ = false;
      ++row_;
      if (progress_ && (row_ & 0xffff) == 0) show_progress();
    }
    return SF_OK;
  }

  void stop() override {
    if (file_) std::fclose(file_);
    file_ = nullptr;
  }
  ~Replay() override {
    if (file_) std::fclose(file_);
    std::free(buf_);
  }

 private:
  static void sleep_until(int64_t t) {
    timespec ts{static_cast<time_t>(t / 1'000'000'000), static_cast<long>(t % 1'000'000'000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }

  bool next_line() {
    ssize_t n = getline(&buf_, &cap_, file_);
    if (n < 0) return false;
    ++line_no_;
    while (n > 0 && (buf_[n - 1] == '\n' || buf_[n - 1] == '\r')) buf_[--n] = '\0';
    return true;
  }

  int parse_row() {
    do {
      if (!next_line()) return SF_END;
    } while (buf_[0] == '\0');  // blank lines are skipped
    char* p = buf_;
    for (int f = 0; f < n_fields_; ++f) {
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p && *p != ',' && *p != '\0') {
        const char* stop = std::strchr(p, ',');
        return fail(path_ + ":" + std::to_string(line_no_) + ": column " + std::to_string(f + 1) + " ('" +
                    name_of(f) + "'): not a number: '" + std::string(p, stop ? stop - p : std::strlen(p)) + "'");
      }
      fields_[f] = end == p ? NAN : v;  // an empty cell is a missing value
      p = end;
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
    return SF_OK;
  }

  std::string name_of(int field) const {
    if (field == seq_field_) return "seq";
    for (const auto& fo : field_to_output_)
      if (fo.first == field) return outputs_[fo.second];
    return "?";
  }

  void show_progress() {
    const long pos = std::ftell(file_);
    const double frac = size_ > 0 ? static_cast<double>(pos) / static_cast<double>(size_) : 0;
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
  bool loop_ = false, progress_ = false, pending_ = false;
  int seq_field_ = -1, t_field_ = -1, n_fields_ = 0;
  std::vector<std::pair<int, int>> field_to_output_;  // (CSV field, output index)
  std::vector<double> fields_;
  std::FILE* file_ = nullptr;
  char* buf_ = nullptr;
  size_t cap_ = 0;
  long size_ = 0;
  uint64_t line_no_ = 0, row_ = 0, seq_next_ = 0;
  double t_first_ = NAN;
  int64_t t0_ns_ = 0;
};

}  // namespace

// Role "recorded": the graph refuses `drop` edges behind it (recorded data
// is never thrown away; the replay just waits).
STRAINFLOW_PLUGIN(Replay, SF_KIND_DRIVER, "replay", "1.0", "recorded",
                  "replays a Scan CSV at the recorded pace, N times faster, or as fast as possible", kParams)
