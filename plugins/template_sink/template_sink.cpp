// SPDX-License-Identifier: Apache-2.0
// A working sink to copy: an excursion log. It watches the EECP's
// deflection and writes a line each time its magnitude goes over `limit_m`
// and each time it comes back under, with the scan's sequence number and
// time, for any arm the graph names. Replace the file with your own
// destination (a socket, a controller's shared memory, a database); keep
// the rest.
//
// What the engine expects of a sink (docs/writing-a-stage-or-sink.md):
//  - The constructor gets the validated parameters and the robot. It
//    declares the channels it reads in inputs_, by name: the estimate's
//    names are the same for every arm (strainflow/channels.hpp:
//    eecp_outputs(), x .. rz), so a sink never asks which arm it is.
//    It may throw; the message reaches the user, naming this node.
//  - bind() tells it where each input sits in the block (in_col(k)).
//  - start() opens the destination; stop() closes it (and says if that
//    failed); start() again must work.
//  - process() sees every scan once, in order, on the node's own thread.
//    It never allocates or throws: return fail("why") on an error.
//  - Nothing acquired is lost silently: a gap in the sequence numbers is
//    scans lost upstream; count it (add_counter) so the summary shows it.
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

namespace {

// The parameter schema: the host checks every value against it before
// the constructor runs, and `strainflow plugins template_sink` prints it.
// SF_PARAM_OUTPUT_FILE: the host refuses a path that is one of the run's
// inputs (the graph, the robot, a recording being replayed).
constexpr sf_param_desc kParams[] = {
    sf_param_desc{"path", SF_PARAM_STRING, "", nullptr, 0, 0, nullptr, "the log to write (created or truncated)",
                  SF_PARAM_REQUIRED | SF_PARAM_OUTPUT_FILE},
    sf::param_double("limit_m", "m", "0.001", 0, 10, "an excursion: the EECP's deflection |d| over this"),
};

class TemplateSink : public sf::Node {
 public:
  // A sink that writes files or sockets gets a thread of its own under
  // the graph's `threads: auto`, so a slow disk never holds up a stage.
  static constexpr const char* kHints = "io";

  TemplateSink(const sf::Params& p, const sf_robot& /*robot*/) : path_(p.str("path")), limit_(p.num("limit_m")) {
    if (path_.empty()) throw sf::ParamError("path", "must not be empty");
    // The EECP's deflection: dx, dy, dz, the 4th to 6th of the estimate's
    // channels, whichever node of the graph makes them.
    const std::vector<std::string> eecp = sf::channels::eecp_outputs();
    inputs_ = {"t", eecp[3], eecp[4], eecp[5]};
    // Counters, reported under the node in the run's summary and in
    // --stats-json; declared here, counted in process().
    c_scans_ = add_counter("scans");
    c_excursions_ = add_counter("excursions");
    c_lost_ = add_counter("scans_lost");
    c_max_ = add_counter("max_deflection_m");
  }

  void start() override {
    f_ = std::fopen(path_.c_str(), "w");
    if (!f_) throw std::runtime_error("cannot create '" + path_ + "': " + std::strerror(errno));
    std::fputs("seq,t,deflection_m,event\n", f_);
    over_ = false;
    have_seq_ = false;
  }

  int process(sf_block& b) override {
    const double* t = sf::column(b, in_col(0));
    const double* dx = sf::column(b, in_col(1));
    const double* dy = sf::column(b, in_col(2));
    const double* dz = sf::column(b, in_col(3));
    for (uint32_t i = 0; i < b.n; ++i) {
      if (have_seq_ && b.seq[i] > last_seq_ + 1) count(c_lost_, static_cast<double>(b.seq[i] - last_seq_ - 1));
      last_seq_ = b.seq[i];
      have_seq_ = true;
      const double d = std::sqrt(dx[i] * dx[i] + dy[i] * dy[i] + dz[i] * dz[i]);
      if (d > counter(c_max_)) set_counter(c_max_, d);
      // A NaN (a stage that could not estimate this scan) is no excursion.
      const bool over = d > limit_;
      if (over != over_) {
        over_ = over;
        if (over) count(c_excursions_);
        if (!write_line(b.seq[i], t[i], d, over ? "over" : "under"))
          return fail("writing '" + path_ + "': " + std::strerror(errno));
      }
    }
    count(c_scans_, b.n);
    return SF_OK;
  }

  // The engine flushes sinks at the end of a run and on request.
  void flush() override {
    if (f_ && std::fflush(f_) != 0) throw std::runtime_error("flushing '" + path_ + "': " + std::strerror(errno));
  }
  void stop() override {
    if (!f_) return;
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (rc != 0) throw std::runtime_error("closing '" + path_ + "': " + std::strerror(errno));
  }
  ~TemplateSink() override {
    if (f_) std::fclose(f_);
  }

 private:
  // One line, formatted into a fixed buffer (no allocation on the hot
  // path); numbers shortest-round-trip, so they read back to the bit.
  bool write_line(uint64_t seq, double t, double d, const char* event) {
    char line[128];
    char* p = line;
    char* const end = line + sizeof line;
    p = std::to_chars(p, end, seq).ptr;
    *p++ = ',';
    p = std::to_chars(p, end, t).ptr;
    *p++ = ',';
    p = std::to_chars(p, end, d).ptr;
    *p++ = ',';
    const size_t n = std::strlen(event);
    std::memcpy(p, event, n);
    p += n;
    *p++ = '\n';
    const auto len = static_cast<size_t>(p - line);
    return std::fwrite(line, 1, len, f_) == len;
  }

  std::string path_;
  double limit_;
  std::FILE* f_ = nullptr;
  bool over_ = false, have_seq_ = false;
  uint64_t last_seq_ = 0;
  size_t c_scans_ = 0, c_excursions_ = 0, c_lost_ = 0, c_max_ = 0;
};

}  // namespace

// The descriptor: the class, its kind, name, version, category, one line
// of doc and the schema. The plugin's only exported symbol.
STRAINFLOW_PLUGIN(TemplateSink, SF_KIND_SINK, "template_sink", "1.0", "sink",
                  "an excursion log to copy: a line each time the EECP's deflection crosses limit_m", kParams)
