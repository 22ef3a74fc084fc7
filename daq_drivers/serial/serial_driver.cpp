// SPDX-License-Identifier: Apache-2.0
// serial: scans from a microcontroller with bridge ADCs streaming over a
// serial port (USB CDC-ACM /dev/ttyACM*, an FTDI /dev/ttyUSB*, a UART), in
// one of the two wire formats of serial_wire.hpp (docs/serial-boards.md):
// text lines as Serial.println prints them, or COBS frames with a counter,
// the board's clock and a CRC-32C. Garbage is counted, never fatal: a line
// that does not parse, a frame with a bad CRC, a counter that jumps (the
// scans lost, by number, which every sink also counts as the board's
// gaps), a port that goes away (reopened with back-off; the time it was
// gone counted). The counts are the node's own counters in the run's
// summary and --stats-json (ABI 2.1), and are printed when it stops.
#include <poll.h>
#include <unistd.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>

#include "formats/serial/serial_clock.hpp"
#include "formats/serial/serial_port.hpp"
#include "formats/serial/serial_wire.hpp"

namespace {

using sf::serial::LineKind;

constexpr sf_param_desc kParams[] = {
    sf::param_string("device", nullptr, "the port: /dev/ttyACM0, /dev/ttyUSB0, /dev/serial/by-id/..."),
    sf::param_int("baud", "bit/s", "115200", 50, 4000000,
                  "the UART's rate (one termios knows: 9600 .. 4000000); USB CDC-ACM ignores it"),
    sf::param_enum("framing", "8N1|8N2|8E1|8O1|7E1|7O1|7N1|7N2", "8N1", "data bits, parity, stop bits"),
    sf::param_enum("flow_control", "none|hardware|software", "none", "RTS/CTS, XON/XOFF or none"),
    sf::param_enum("format", "text|binary", "text",
                   "text: a line a scan, numbers separated by commas or spaces; binary: COBS frames with a "
                   "counter, the board's clock and a CRC-32C"),
    sf::param_list("channels", "",
                   "the channel each column holds, in column order ('-': a column to skip; default: the "
                   "robot's scan channels after t)"),
    sf::param_list("extra", "", "channels in the columns after those"),
    sf::param_double("scale", "", "1", -1e12, 1e12, "value = raw * scale + offset, for every column"),
    sf::param_double("offset", "", "0", -1e12, 1e12, "added after scaling"),
    sf::param_map("column_scale", "a channel's own scale, replacing `scale` (ADC counts to strain)"),
    sf::param_map("column_offset", "a channel's own offset, replacing `offset` (its bridge's zero)"),
    sf::param_enum("header", "auto|none", "auto",
                   "text: a line of names (as a firmware prints at boot) maps columns by name; none: such a "
                   "line is a bad line"),
    sf::param_string("counter_column", "",
                     "text: the column (a name in `channels`) holding a scan counter, so lost lines are counted"),
    sf::param_enum("timestamp", "device|host", "device",
                   "binary: stamp scans by the board's clock (placed on the host's, its drift measured) or by "
                   "the time they arrived"),
    sf::param_bool("reopen", "true", "a port that goes away is reopened (back-off to 2 s); false: the run fails"),
};

constexpr int64_t kFirstBackoffNs = 50'000'000, kMaxBackoffNs = 2'000'000'000;

class Serial : public sf::Node {
 public:
  Serial(const sf::Params& p, const sf_robot& robot) {
    port_.device = p.str("device");
    if (port_.device.empty()) throw sf::ParamError("device", "is empty: name the port (/dev/ttyACM0)");
    const long baud = p.integer("baud");
    if (!sf::serial::standard_baud(baud))
      throw sf::ParamError("baud", std::to_string(baud) +
                                       " is no rate termios has (9600, 19200, 38400, 57600, 115200, 230400, "
                                       "460800, 921600, 1000000, 2000000, ... 4000000)");
    port_.baud = static_cast<unsigned>(baud);
    if (const std::string why = sf::serial::parse_framing(p.str("framing"), port_); !why.empty())
      throw sf::ParamError("framing", why);
    port_.flow = p.str("flow_control");
    binary_ = p.str("format") == "binary";
    use_header_ = p.str("header") == "auto";
    device_clock_ = p.str("timestamp") == "device";
    reopen_ = p.flag("reopen");
    columns_ = p.list("channels");
    if (columns_.empty()) {
      columns_ = sf::channels::board_channels(robot, {}, {}, "t");
      columns_.erase(columns_.begin());  // t: the driver's own
    }
    for (auto& c : p.list("extra")) columns_.push_back(c);
    counter_name_ = p.str("counter_column");
    if (binary_ && !counter_name_.empty())
      throw sf::ParamError("counter_column", "is for text: a binary frame carries its own counter");
    outputs_.push_back("t");
    for (const auto& c : columns_) {
      if (c == "-" || c == counter_name_) continue;
      if (c == "t") throw sf::ParamError("channels", "'t' is the driver's own (the scan's time): name the column else");
      outputs_.push_back(c);
    }
    if (!counter_name_.empty() && std::find(columns_.begin(), columns_.end(), counter_name_) == columns_.end())
      throw sf::ParamError("counter_column", "'" + counter_name_ + "' is not in `channels`");
    sf::channels::board_channels(robot, std::vector<std::string>(outputs_.begin() + 1, outputs_.end()), {}, "t");
    if (columns_.size() > sf::serial::kMaxFrameChannels)
      throw sf::ParamError("channels", std::to_string(columns_.size()) + " columns; a board sends at most " +
                                           std::to_string(sf::serial::kMaxFrameChannels));
    read_scales(p);
    declare_counters();
  }

  void start() override {
    rx_.resize(1 << 16);
    rx_begin_ = rx_end_ = 0;
    skipping_ = false;
    raw_.assign(sf::serial::kMaxFrameChannels, 0.0);
    frame_.resize(sf::serial::kMaxFrameBytes);
    positional_map();
    clock_ = sf::serial::BoardClock();
    have_counter_ = false;
    seq_ = 0;
    t_first_ns_ = -1;
    last_scan_ns_ = 0;
    period_ns_ = 0;
    reopened_ = false;
    if (const std::string why = port_io_.open(port_); !why.empty()) throw std::runtime_error(why);
  }

  void stop() override {
    port_io_.close();
    std::fprintf(stderr, "serial %s:", port_.device.c_str());
    const char* names[64];
    double values[64];
    const uint32_t n = counters(names, values, 64);
    for (uint32_t k = 0; k < n; ++k) std::fprintf(stderr, "%s %s %.9g", k ? "," : "", names[k], values[k]);
    std::fprintf(stderr, "\n");
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const int64_t deadline = sf::mono_ns() + timeout_ns;
    const uint32_t end = b.n + max;  // up to `max` scans after those the block has
    for (bool polled = false;; polled = true) {
      if (const int rc = parse(b, end); rc != SF_OK) return rc;
      if (b.n >= end) break;
      const int64_t now = sf::mono_ns();
      if (polled && now >= deadline) break;  // (a partial record waits in the buffer for the next call)
      if (port_io_.fd() < 0) {
        if (!reopen_) return fail(port_.device + ": the port went away (reopen: false)");
        try_reopen(now, deadline);
        if (port_io_.fd() < 0) break;
        continue;
      }
      if (const int rc = receive(deadline - now); rc != SF_OK) return rc;
    }
    return SF_OK;
  }

 private:
  enum Counter {
    kBytes,
    kScans,
    kLines,
    kLinesBad,
    kHeaders,
    kFrames,
    kFramesBadCrc,
    kFramesMalformed,
    kDuplicates,
    kCounterJumps,
    kScansLost,
    kCounterResets,
    kDisconnects,
    kReopens,
    kDisconnectedS,
    kClockDriftPpm,
    kCounters
  };

  void declare_counters() {
    static constexpr const char* kNames[kCounters] = {
        "bytes",       "scans",         "lines",          "lines_bad",
        "headers",     "frames",        "frames_bad_crc", "frames_malformed",
        "duplicates",  "counter_jumps", "scans_lost",     "counter_resets",
        "disconnects", "reopens",       "disconnected_s", "clock_drift_ppm"};
    for (int k = 0; k < kCounters; ++k) {
      const bool text_only = k == kLines || k == kLinesBad || k == kHeaders;
      const bool binary_only = k == kFrames || k == kFramesBadCrc || k == kFramesMalformed || k == kClockDriftPpm;
      const bool counted = binary_ || !counter_name_.empty() ||
                           (k != kDuplicates && k != kCounterJumps && k != kScansLost && k != kCounterResets);
      slot_[k] = (binary_ ? !text_only : !binary_only) && counted ? static_cast<int>(add_counter(kNames[k])) : -1;
    }
  }
  void bump(Counter c, double by = 1) {
    if (slot_[c] >= 0) count(static_cast<size_t>(slot_[c]), by);
  }

  double entry_number(const sf::MapEntry& e, const std::string& key) const {
    const std::string* v = e.find("");
    double x = 0;
    const char* b = v ? v->c_str() : "";
    const auto r = std::from_chars(b, b + (v ? v->size() : 0), x);
    if (!v || r.ec != std::errc() || r.ptr != b + v->size() || !std::isfinite(x) || std::fabs(x) > 1e12)
      throw sf::ParamError(key + "." + e.name, "expected a number within +-1e12, found '" + (v ? *v : "") + "'");
    if (std::find(outputs_.begin() + 1, outputs_.end(), e.name) == outputs_.end())
      throw sf::ParamError(key + "." + e.name, "'" + e.name + "' is no channel this driver outputs");
    return x;
  }
  void read_scales(const sf::Params& p) {
    scale_.assign(outputs_.size(), p.num("scale"));
    offset_.assign(outputs_.size(), p.num("offset"));
    for (auto [key, into] : {std::pair{"column_scale", &scale_}, std::pair{"column_offset", &offset_}})
      for (const auto& e : p.map(key)) {
        const double v = entry_number(e, key);  // (refuses a name that is no output)
        (*into)[static_cast<size_t>(std::find(outputs_.begin(), outputs_.end(), e.name) - outputs_.begin())] = v;
      }
  }

  // Column of each output (outputs_[k + 1]) and of the counter, by position.
  void positional_map() {
    source_.clear();
    counter_col_ = -1;
    for (size_t c = 0; c < columns_.size(); ++c) {
      if (columns_[c] == counter_name_ && !counter_name_.empty()) counter_col_ = static_cast<int>(c);
      if (columns_[c] != "-" && columns_[c] != counter_name_) source_.push_back(static_cast<uint32_t>(c));
    }
    n_fields_ = columns_.size();
  }
  // A header line: every output by name among its fields.
  int header_map() {
    source_.assign(outputs_.size() - 1, 0);
    counter_col_ = -1;
    for (size_t k = 1; k < outputs_.size(); ++k) {
      const auto it = std::find(names_.begin(), names_.end(), outputs_[k]);
      if (it == names_.end()) {
        std::string h;
        for (const auto& n : names_) h += (h.empty() ? "" : ",") + n;
        return fail(port_.device + ": the board's header line names no column '" + outputs_[k] + "' (header: " + h +
                    "; the graph's channels come from `channels`)");
      }
      source_[k - 1] = static_cast<uint32_t>(it - names_.begin());
    }
    if (!counter_name_.empty()) {
      const auto it = std::find(names_.begin(), names_.end(), counter_name_);
      if (it == names_.end())
        return fail(port_.device + ": the board's header names no counter '" + counter_name_ + "'");
      counter_col_ = static_cast<int>(it - names_.begin());
    }
    n_fields_ = names_.size();
    return SF_OK;
  }

  // Reads what the port has, waiting at most `wait_ns` for the first byte.
  int receive(int64_t wait_ns) {
    if (rx_begin_ == rx_end_) rx_begin_ = rx_end_ = 0;
    if (rx_end_ == rx_.size()) {  // a partial record fills the buffer: move it to the front
      std::memmove(rx_.data(), rx_.data() + rx_begin_, rx_end_ - rx_begin_);
      rx_end_ -= rx_begin_;
      rx_begin_ = 0;
    }
    pollfd pfd{port_io_.fd(), POLLIN, 0};
    const int ms = wait_ns > 0 ? static_cast<int>((wait_ns + 999'999) / 1'000'000) : 0;
    const int r = ::poll(&pfd, 1, ms);
    if (r < 0 && errno != EINTR) return fail(port_.device + ": poll: " + std::strerror(errno));
    if (r <= 0) return SF_OK;
    const ssize_t n = ::read(pfd.fd, rx_.data() + rx_end_, rx_.size() - rx_end_);
    if (n > 0) {
      rx_end_ += static_cast<size_t>(n);
      rx_ns_ = sf::mono_ns();
      bump(kBytes, static_cast<double>(n));
      return SF_OK;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return SF_OK;
    // (0 with no hang-up in the revents: a tty in another mode than raw's
    // VMIN 1 may say "nothing now" so; only a hang-up makes it an end.)
    if (n == 0 && !(pfd.revents & (POLLHUP | POLLERR | POLLNVAL))) return SF_OK;
    // 0 with POLLHUP, EIO, ENXIO, ENODEV: the device went away (unplugged,
    // the board reset its USB, the pty's other end closed).
    lost_port(n < 0 ? std::strerror(errno) : "hang-up");
    return SF_OK;
  }

  void lost_port(const char* why) {
    port_io_.close();
    bump(kDisconnects);
    gone_since_ns_ = sf::mono_ns();
    next_try_ns_ = gone_since_ns_ + kFirstBackoffNs;
    backoff_ns_ = kFirstBackoffNs;
    // A record cut by the hang-up is dropped, and counted as bad.
    if (rx_end_ > rx_begin_ || skipping_) bump(binary_ ? kFramesMalformed : kLinesBad);
    rx_begin_ = rx_end_ = 0;
    skipping_ = false;
    std::fprintf(stderr, "serial %s: lost the port (%s)%s\n", port_.device.c_str(), why,
                 reopen_ ? "; reopening it" : "");
  }

  void try_reopen(int64_t now, int64_t deadline) {
    if (now < next_try_ns_) {
      sf::sleep_until_ns(std::min(next_try_ns_, deadline));
      if (sf::mono_ns() < next_try_ns_) return;
    }
    if (!port_io_.open(port_).empty()) {
      backoff_ns_ = std::min(2 * backoff_ns_, kMaxBackoffNs);
      next_try_ns_ = sf::mono_ns() + backoff_ns_;
      return;
    }
    const int64_t gap = sf::mono_ns() - gone_since_ns_;
    bump(kReopens);
    bump(kDisconnectedS, gap / 1e9);
    reopened_ = true;
    std::fprintf(stderr, "serial %s: reopened after %.3f s\n", port_.device.c_str(), gap / 1e9);
  }

  // Every whole record in the buffer, into scans while the block has fewer than `until`.
  int parse(sf_block& b, uint32_t until) {
    const char delim = binary_ ? '\0' : '\n';
    while (rx_begin_ < rx_end_ && b.n < until) {
      auto* start = reinterpret_cast<const char*>(rx_.data() + rx_begin_);
      const auto* end = static_cast<const char*>(std::memchr(start, delim, rx_end_ - rx_begin_));
      if (!end) {
        const size_t limit =
            binary_ ? sf::serial::cobs_max_encoded(sf::serial::kMaxFrameBytes) : sf::serial::kMaxLineBytes;
        if (rx_end_ - rx_begin_ > limit) {  // no delimiter in a record's room: garbage (a wrong baud rate?)
          if (!skipping_) bump(binary_ ? kFramesMalformed : kLinesBad);
          skipping_ = true;
          rx_begin_ = rx_end_;
        }
        return SF_OK;
      }
      rx_begin_ += static_cast<size_t>(end - start) + 1;
      if (skipping_) {  // the rest of a record already counted
        skipping_ = false;
        continue;
      }
      const int rc = binary_ ? frame(b, reinterpret_cast<const uint8_t*>(start), static_cast<size_t>(end - start))
                             : line(b, start, end);
      if (rc != SF_OK) return rc;
    }
    return SF_OK;
  }

  int line(sf_block& b, const char* s, const char* e) {
    size_t n = 0;
    const LineKind k = sf::serial::parse_line(s, e, raw_.data(), raw_.size(), n, use_header_ ? &names_ : nullptr);
    if (k == LineKind::kHeader && use_header_) {
      bump(kHeaders);
      return header_map();
    }
    bump(kLines);
    if (k != LineKind::kNumbers || n != n_fields_) {
      bump(kLinesBad);
      return SF_OK;
    }
    if (counter_col_ >= 0) {
      const double c = raw_[static_cast<size_t>(counter_col_)];
      if (!(c >= 0 && c < 4294967296.0) || c != std::floor(c)) {
        bump(kLinesBad);
        return SF_OK;
      }
      if (!advance_counter(static_cast<uint32_t>(c))) return SF_OK;
    } else {
      advance_by_time();
    }
    emit(b, rx_ns_);
    return SF_OK;
  }

  int frame(sf_block& b, const uint8_t* s, size_t n) {
    if (n == 0) return SF_OK;  // two delimiters in a row: a board's idle filler, or a stream's first byte
    bump(kFrames);
    const long len = sf::serial::cobs_decode(s, n, frame_.data(), frame_.size());
    sf::serial::Frame f;
    const auto st = len < 0 ? sf::serial::FrameStatus::kMalformed
                            : sf::serial::parse_frame(frame_.data(), static_cast<size_t>(len), f, raw_.data());
    if (st == sf::serial::FrameStatus::kBadCrc) {
      bump(kFramesBadCrc);
      return SF_OK;
    }
    if (st != sf::serial::FrameStatus::kOk || f.channels != n_fields_) {
      if (st == sf::serial::FrameStatus::kOk && !told_layout_) {
        told_layout_ = true;
        std::fprintf(stderr, "serial %s: frames carry %u channels, the graph's columns are %zu: counted malformed\n",
                     port_.device.c_str(), f.channels, n_fields_);
      }
      bump(kFramesMalformed);
      return SF_OK;
    }
    if (!advance_counter(f.counter)) return SF_OK;
    const int64_t t = clock_.stamp(f.device_us, rx_ns_);
    set_counter(static_cast<size_t>(slot_[kClockDriftPpm]), clock_.drift_ppm());
    emit(b, device_clock_ ? t : rx_ns_);
    return SF_OK;
  }

  // The counter's step since the last scan: the scans lost between, a
  // duplicate (dropped), or a board that started again (a new count).
  bool advance_counter(uint32_t c) {
    if (!have_counter_) {
      have_counter_ = true;
      last_counter_ = c;
      seq_ = c;
      return true;
    }
    const uint32_t step = c - last_counter_;  // modulo 2^32: a counter that wraps steps by 1
    if (step == 0) {
      bump(kDuplicates);
      return false;
    }
    last_counter_ = c;
    if (step < 0x80000000u) {
      if (step > 1) {
        bump(kCounterJumps);
        bump(kScansLost, step - 1);
      }
      seq_ += step;
    } else {
      bump(kCounterResets);  // backwards: the board restarted (or the stream is not its own)
      seq_ += 1;
    }
    return true;
  }
  // Text without a counter: consecutive, but across a reopen the scans the
  // board sent meanwhile, as its measured period gives them.
  void advance_by_time() {
    if (t_first_ns_ < 0) return;  // the first scan: seq 0
    uint64_t step = 1;
    if (reopened_ && period_ns_ > 0)
      step = std::max<uint64_t>(1, static_cast<uint64_t>(std::llround((rx_ns_ - last_scan_ns_) / period_ns_)));
    seq_ += step;
  }

  void emit(sf_block& b, int64_t t_ns) {
    reopened_ = false;
    if (t_first_ns_ < 0) t_first_ns_ = t_ns;
    if (last_scan_ns_ > 0 && rx_ns_ > last_scan_ns_) {
      const double dt = static_cast<double>(rx_ns_ - last_scan_ns_);
      period_ns_ = period_ns_ > 0 ? 0.99 * period_ns_ + 0.01 * dt : dt;
    }
    last_scan_ns_ = rx_ns_;
    const uint32_t i = b.n++;
    sf::column(b, out_col(0))[i] = static_cast<double>(t_ns - t_first_ns_) / 1e9;
    for (size_t k = 1; k < outputs_.size(); ++k)
      sf::column(b, out_col(k))[i] = raw_[source_[k - 1]] * scale_[k] + offset_[k];
    b.seq[i] = seq_;
    b.t_ns[i] = t_ns;
    bump(kScans);
  }

  sf::serial::PortSettings port_;
  sf::serial::Port port_io_;
  bool binary_ = false, use_header_ = true, device_clock_ = true, reopen_ = true, told_layout_ = false;
  std::vector<std::string> columns_, names_;
  std::string counter_name_;
  std::vector<double> scale_, offset_, raw_;  // scale_, offset_ by output (0: t, unused)
  std::vector<uint32_t> source_;              // the field each output after t comes from
  int counter_col_ = -1;
  size_t n_fields_ = 0;
  int slot_[kCounters] = {};
  std::vector<uint8_t> rx_, frame_;
  size_t rx_begin_ = 0, rx_end_ = 0;
  bool skipping_ = false;  // inside a record too long to keep, already counted
  int64_t rx_ns_ = 0;      // when the bytes being parsed arrived
  sf::serial::BoardClock clock_;
  bool have_counter_ = false;
  uint32_t last_counter_ = 0;
  uint64_t seq_ = 0;
  int64_t t_first_ns_ = -1, last_scan_ns_ = 0;
  bool reopened_ = false;  // the port came back since the last scan
  double period_ns_ = 0;
  int64_t gone_since_ns_ = 0, next_try_ns_ = 0, backoff_ns_ = kFirstBackoffNs;
};

}  // namespace

STRAINFLOW_PLUGIN(Serial, SF_KIND_DRIVER, "serial", "1.0", "driver",
                  "scans from a microcontroller board on a serial port (text lines or COBS frames with CRC-32C); "
                  "bad lines, CRC errors, lost scans and reopens counted",
                  kParams)
