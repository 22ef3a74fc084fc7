// SPDX-License-Identifier: Apache-2.0
// serial_board: a microcontroller board for the serial driver's tests and
// benchmark, on a pseudo-terminal it creates. It streams scans in either
// wire format at a chosen rate, injects faults on purpose (lines that do
// not parse, frames with a damaged byte, counter jumps, a hang-up and a
// new port behind the same name, a clock that drifts) and prints exactly
// what it sent and injected, for the test to compare with the driver's
// counters.
//
//   serial_board --link PATH [--format text|binary] [--channels N]
//                [--rate HZ] [--scans N] [--sample int24|int32|float32]
//                [--names a,b,c] [--counter] [--bad-lines K] [--crc-errors K]
//                [--jumps K] [--jump-len L] [--hangup-at SCAN] [--hangup-ms MS]
//                [--drift-ppm P] [--counter-start C] [--clock-start-us U]
//                [--noise BYTES]
//
// PATH becomes a symlink to the pty's slave (as udev's /dev/serial/by-id
// links name a board); a hang-up closes the pty and, --hangup-ms later,
// points PATH at a new one. Scans start once another process has the
// slave open, so the driver sees the first byte. Channel c of the scan
// whose counter is k holds value(k, c) below; when done it keeps the port
// open until it is killed.
#include <pty.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "formats/serial/serial_port.hpp"
#include "formats/serial/serial_wire.hpp"

namespace {

namespace fs = std::filesystem;

struct Options {
  std::string link, format = "text", sample = "int24", names;
  long channels = 4, scans = 1000, bad_lines = 0, crc_errors = 0, jumps = 0, jump_len = 5, hangup_at = -1,
       hangup_ms = 300, noise = 0;
  double rate = 1000, drift_ppm = 0;
  bool counter = false;
  uint32_t counter_start = 0, clock_start_us = 0;
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr, "serial_board: %s\n", why.c_str());
  std::exit(2);
}

double number(const char* s, const char* what) {
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (!*s || *end) usage(std::string(what) + ": '" + s + "' is not a number");
  return v;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--counter") {
      o.counter = true;
      continue;
    }
    if (i + 1 >= argc) usage(a + " needs a value");
    const char* v = argv[++i];
    if (a == "--link")
      o.link = v;
    else if (a == "--format")
      o.format = v;
    else if (a == "--sample")
      o.sample = v;
    else if (a == "--names")
      o.names = v;
    else if (a == "--channels")
      o.channels = static_cast<long>(number(v, "--channels"));
    else if (a == "--scans")
      o.scans = static_cast<long>(number(v, "--scans"));
    else if (a == "--rate")
      o.rate = number(v, "--rate");
    else if (a == "--bad-lines")
      o.bad_lines = static_cast<long>(number(v, "--bad-lines"));
    else if (a == "--crc-errors")
      o.crc_errors = static_cast<long>(number(v, "--crc-errors"));
    else if (a == "--jumps")
      o.jumps = static_cast<long>(number(v, "--jumps"));
    else if (a == "--jump-len")
      o.jump_len = static_cast<long>(number(v, "--jump-len"));
    else if (a == "--hangup-at")
      o.hangup_at = static_cast<long>(number(v, "--hangup-at"));
    else if (a == "--hangup-ms")
      o.hangup_ms = static_cast<long>(number(v, "--hangup-ms"));
    else if (a == "--noise")
      o.noise = static_cast<long>(number(v, "--noise"));
    else if (a == "--drift-ppm")
      o.drift_ppm = number(v, "--drift-ppm");
    else if (a == "--counter-start")
      o.counter_start = static_cast<uint32_t>(number(v, "--counter-start"));
    else if (a == "--clock-start-us")
      o.clock_start_us = static_cast<uint32_t>(number(v, "--clock-start-us"));
    else
      usage("unknown option " + a);
  }
  if (o.link.empty()) usage("--link PATH is required");
  if (o.channels < 1 || o.channels > 4096 || o.rate <= 0 || o.scans < 0) usage("channels 1-4096, rate > 0, scans >= 0");
  if (o.format != "text" && o.format != "binary") usage("--format is text or binary");
  return o;
}

// The value of channel c in the scan whose counter is k: within int24,
// and exact in float32.
double value(uint64_t k, long c) {
  return static_cast<double>((k * 131 + static_cast<uint64_t>(c) * 7919) % 2000001) - 1e6;
}

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// A new pty behind `link`; returns the master. Waits until another
// process opens the slave (at most 30 s).
int new_port(const std::string& link) {
  int master = -1, slave = -1;
  char name[128];
  if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) usage(std::string("openpty: ") + std::strerror(errno));
  ::close(slave);
  std::error_code ec;
  const fs::path tmp = link + ".new";
  fs::remove(tmp, ec);
  fs::create_symlink(name, tmp, ec);
  if (ec) usage("symlink " + tmp.string() + ": " + ec.message());
  fs::rename(tmp, link, ec);  // atomic: the driver never sees no link
  if (ec) usage("rename to " + link + ": " + ec.message());
  for (int i = 0; i < 6000 && sf::serial::holders_of(name).empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return master;
}

bool write_all(int fd, const std::string& s) {
  for (size_t done = 0; done < s.size();) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

// One scan in the wire format; `damage`: flip a sample byte after the CRC.
std::string encode(const Options& o, uint32_t counter, uint32_t device_us, bool damage) {
  std::vector<double> v(static_cast<size_t>(o.channels));
  for (long c = 0; c < o.channels; ++c) v[static_cast<size_t>(c)] = value(counter, c);
  if (o.format == "text") {
    std::string line = o.counter ? std::to_string(counter) + "," : "";
    char b[32];
    for (long c = 0; c < o.channels; ++c) {
      std::snprintf(b, sizeof b, "%s%.0f", c ? "," : "", v[static_cast<size_t>(c)]);
      line += b;
    }
    return line + "\r\n";
  }
  const auto type = o.sample == "int32"     ? sf::serial::SampleType::kInt32
                    : o.sample == "float32" ? sf::serial::SampleType::kFloat32
                                            : sf::serial::SampleType::kInt24;
  std::vector<uint8_t> f =
      sf::serial::build_frame(type, counter, device_us, v.data(), static_cast<uint32_t>(o.channels));
  if (damage) f[sf::serial::kFrameHeaderBytes] ^= 0x5A;
  std::string out(sf::serial::cobs_max_encoded(f.size()) + 1, '\0');
  const size_t n = sf::serial::cobs_encode(f.data(), f.size(), reinterpret_cast<uint8_t*>(out.data()));
  out.resize(n + 1);  // and the delimiter, a zero
  return out;
}

// Scans k of n at which one of `count` evenly spread events falls.
bool event_at(long k, long n, long count) {
  if (count <= 0 || n <= 0) return false;
  const long every = n / (count + 1);
  return every > 0 && k > 0 && k % every == 0 && k / every <= count;
}

}  // namespace

int main(int argc, char** argv) {
  ::signal(SIGPIPE, SIG_IGN);
  const Options o = parse(argc, argv);
  int master = new_port(o.link);
  // Noise first, as a UART at the wrong rate gives: random bytes, and its
  // lines (text: each "\n" ends one, a bad one); it ends with a "\n".
  long noise_lines = 0;
  if (o.noise > 0) {
    std::string junk;
    uint32_t x = 12345;
    for (long i = 0; i < o.noise; ++i) {
      x = x * 1664525u + 1013904223u;
      junk += static_cast<char>(x >> 24);
    }
    junk += '\n';
    for (char ch : junk) noise_lines += ch == '\n';
    write_all(master, junk);
  }
  if (!o.names.empty() && o.format == "text") write_all(master, (o.counter ? "n," : "") + o.names + "\r\n");
  long sent = 0, bad = 0, crc = 0, jumped = 0, jumps = 0, hangups = 0, hangup_lost = 0;
  uint32_t counter = o.counter_start;
  const int64_t t0 = now_ns();
  const double period_ns = 1e9 / o.rate;
  std::string batch;
  long missed = 0;  // scans the board took while its port was away: its counter and clock went on
  for (long k = 0; k < o.scans; ++k) {
    // The scan's time: paced on absolute deadlines, a millisecond's worth a write.
    const int64_t due = t0 + static_cast<int64_t>(static_cast<double>(k + missed) * period_ns);
    if (due > now_ns() + 1'000'000 || batch.size() > 32768) {
      if (!write_all(master, batch)) usage("write: the port closed");
      batch.clear();
      while (now_ns() < due) std::this_thread::sleep_for(std::chrono::nanoseconds(due - now_ns()));
    }
    const auto device_us =
        static_cast<uint32_t>(o.clock_start_us + static_cast<uint64_t>((due - t0) / 1e3 * (1 + o.drift_ppm * 1e-6)));
    if (k == o.hangup_at && hangups == 0) {
      write_all(master, batch);
      batch.clear();
      const int64_t gone = now_ns();
      ::close(master);
      ++hangups;
      std::error_code ec;
      fs::remove(o.link, ec);
      std::this_thread::sleep_for(std::chrono::milliseconds(o.hangup_ms));
      master = new_port(o.link);
      const long away = static_cast<long>(static_cast<double>(now_ns() - gone) / period_ns);
      counter += static_cast<uint32_t>(away);
      missed += away;
      hangup_lost += away;
      if (!o.names.empty() && o.format == "text") write_all(master, (o.counter ? "n," : "") + o.names + "\r\n");
      --k;  // this scan is taken now
      continue;
    }
    if (event_at(k, o.scans, o.jumps)) {
      counter += static_cast<uint32_t>(o.jump_len);
      jumped += o.jump_len;
      ++jumps;
    }
    if (o.format == "text" && event_at(k, o.scans, o.bad_lines)) {
      static const char* kBad[] = {"12,abc,7\r\n", ",,,\r\n", "1.5.5,2\r\n", "\x81\xfe\x11garbage\r\n", "\r\n"};
      batch += kBad[bad % 5];
      ++bad;
    }
    const bool damage = o.format == "binary" && event_at(k, o.scans, o.crc_errors);
    crc += damage ? 1 : 0;
    batch += encode(o, counter, device_us, damage);
    ++counter;
    ++sent;
  }
  write_all(master, batch);
  std::printf(
      "sent %ld scans, bad lines %ld, crc errors %ld, jumped %ld scans in %ld jumps, hangups %ld, lost %ld "
      "scans in hangups, counters %u to %u, noise lines %ld\n",
      sent, bad, crc, jumped, jumps, hangups, hangup_lost, o.counter_start, counter - 1, noise_lines);
  std::fflush(stdout);
  for (;;) ::pause();  // the port stays open until the test is done with it
}
