// SPDX-License-Identifier: Apache-2.0
// strainflow udp-send: emulates a networked ADC streaming the packets of
// daq_drivers/udp/udp_packet.hpp, with faults injected on purpose (lost,
// duplicated, reordered packets and garbage datagrams), and prints exactly
// what it injected, so the udp driver's counts can be checked against it.
// Sample k of scan s is s + k / 1000, so a receiver can check every value.
#include "udp_send.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "formats/udp/udp_packet.hpp"

namespace sf {
namespace {

struct Options {
  std::string host = "127.0.0.1";
  unsigned long long port = 5600, board = 0, channels = 42, per = 10, packets = 1000, window = 8;
  double rate = 10000, loss = 0, dup = 0, reorder = 0, garbage = 0;
  unsigned long long seed = 1, first = 0;
};

// Every value checked: a whole number or a finite number in its range.
bool parse_options(int argc, char** argv, Options& o, std::string& err) {
  struct Count {
    const char* flag;
    unsigned long long* v;
    unsigned long long lo, hi;
  } counts[] = {{"--port", &o.port, 1, 65535},          {"--board", &o.board, 0, 4294967295ull},
                {"--channels", &o.channels, 1, 8000},   {"--scans-per-packet", &o.per, 1, 65535},
                {"--packets", &o.packets, 1, 1u << 31}, {"--window", &o.window, 0, 1u << 20},
                {"--seed", &o.seed, 0, ~0ull},          {"--first-seq", &o.first, 0, 1ull << 62}};
  struct Number {
    const char* flag;
    double* v;
    double lo, hi;
  } numbers[] = {{"--rate", &o.rate, 0, 1e7},
                 {"--loss", &o.loss, 0, 1},
                 {"--dup", &o.dup, 0, 1},
                 {"--reorder", &o.reorder, 0, 1},
                 {"--garbage", &o.garbage, 0, 1}};
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (!cli::is_flag("udp-send", a)) {
      err = a[0] == '-' ? cli::unknown_option("udp-send", a) : "unexpected argument '" + a + "'";
      return false;
    }
    if (i + 1 >= argc) {
      err = a + " needs a value";
      return false;
    }
    const char* v = argv[++i];
    if (a == "--host") o.host = v;
    for (auto& c : counts)
      if (a == c.flag && (!cli::option_count(a, v, *c.v, err) || *c.v < c.lo || *c.v > c.hi)) {
        if (err.empty())
          err = a + ": expected a whole number in [" + std::to_string(c.lo) + ", " + std::to_string(c.hi) +
                "], found '" + v + "'";
        return false;
      }
    for (auto& n : numbers)
      if (a == n.flag && (!cli::option_number(a, v, *n.v, err) || *n.v < n.lo || *n.v > n.hi)) {
        if (err.empty())
          err = a + ": expected a number in [" + cli::format_number(n.lo) + ", " + cli::format_number(n.hi) +
                "], found '" + v + "'";
        return false;
      }
  }
  if (udp::packet_bytes(static_cast<uint32_t>(o.per), static_cast<uint32_t>(o.channels)) > 65000) {
    err = std::to_string(o.per) + " scans of " + std::to_string(o.channels) + " channels do not fit a datagram";
    return false;
  }
  return true;
}

// The faults, planned first: at most one per packet, none on the first and
// last, a swap only with a clean neighbour, and no swap within the
// receiver's reorder window after a loss (so every count is unambiguous).
enum Fault { kNone, kLost, kDup, kSwap, kSwapped };
std::vector<Fault> plan_faults(const Options& o, std::mt19937_64& rng) {
  std::vector<Fault> plan(o.packets, kNone);
  std::uniform_real_distribution<double> u(0, 1);
  unsigned long long since_loss = o.window + 2;
  for (unsigned long long i = 1; i + 2 < o.packets; ++i) {
    ++since_loss;
    if (plan[i] != kNone) continue;
    const double r = u(rng);
    if (r < o.loss) {
      plan[i] = kLost;
      since_loss = 0;
    } else if (r < o.loss + o.dup) {
      plan[i] = kDup;
    } else if (r < o.loss + o.dup + o.reorder && since_loss > o.window + 1 && plan[i + 1] == kNone) {
      plan[i] = kSwap;
      plan[i + 1] = kSwapped;
    }
  }
  return plan;
}

// Packet i: consecutive sequence numbers, channel k of scan s = seq + k/1000.
void build_packet(const Options& o, uint64_t i, std::vector<unsigned char>& buf) {
  udp::Header h;
  h.board_id = static_cast<uint32_t>(o.board);
  h.channels = static_cast<uint32_t>(o.channels);
  h.first_seq = o.first + i * o.per;
  h.t_ns = static_cast<int64_t>(i) * 1'000'000;
  h.scans = static_cast<uint32_t>(o.per);
  h.period_ns = static_cast<uint32_t>(1'000'000 / o.per);
  std::memcpy(buf.data(), &h, sizeof h);
  for (unsigned long long s = 0; s < o.per; ++s)
    for (unsigned long long k = 0; k < o.channels; ++k) {
      const double v = static_cast<double>(h.first_seq + s) + static_cast<double>(k) / 1000.0;
      std::memcpy(buf.data() + udp::kHeaderBytes + 8 * (s * o.channels + k), &v, 8);
    }
}

}  // namespace

int cmd_udp_send(int argc, char** argv) {
  Options o;
  std::string err;
  if (!parse_options(argc, argv, o, err)) return cli::usage_error("udp-send", err);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(o.port));
  if (inet_pton(AF_INET, o.host.c_str(), &to.sin_addr) != 1)
    return cli::usage_error("udp-send", "--host: '" + o.host + "' is not an IPv4 address");
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) {
    std::fprintf(stderr, "strainflow udp-send: socket: %s\n", std::strerror(errno));
    return 1;
  }
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0, 1);
  const std::vector<Fault> plan = plan_faults(o, rng);
  std::vector<unsigned char> buf(udp::packet_bytes(static_cast<uint32_t>(o.per), static_cast<uint32_t>(o.channels)));
  auto send = [&](const void* p, size_t n) { ::sendto(fd, p, n, 0, reinterpret_cast<sockaddr*>(&to), sizeof to); };
  unsigned long long lost = 0, dups = 0, swaps = 0, junk = 0, sent = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<unsigned char> later;
  for (unsigned long long i = 0; i < o.packets; ++i) {
    if (o.rate > 0) std::this_thread::sleep_until(t0 + std::chrono::duration<double>(static_cast<double>(i) / o.rate));
    if (o.garbage > 0 && i > 0 && i + 1 < o.packets && u(rng) < o.garbage) {
      std::vector<unsigned char> g(1 + rng() % 200);
      for (auto& c : g) c = static_cast<unsigned char>(rng());
      if (g.size() >= 4 && rng() % 2) std::memcpy(g.data(), &udp::kMagic, 4);  // half look like packets, badly sized
      send(g.data(), g.size());
      ++junk;
    }
    if (plan[i] == kLost) {
      ++lost;
      continue;
    }
    build_packet(o, i, buf);
    if (plan[i] == kSwap) {  // hold this one back until after the next
      later = buf;
      ++swaps;
      continue;
    }
    send(buf.data(), buf.size());
    ++sent;
    if (plan[i] == kSwapped) {
      send(later.data(), later.size());
      ++sent;
    } else if (plan[i] == kDup) {
      send(buf.data(), buf.size());
      ++dups;
    }
  }
  ::close(fd);
  std::printf(
      "udp-send: %llu packets of %llu scans, %llu sent, lost %llu (%llu scans), duplicated %llu, reordered %llu, "
      "garbage %llu\n",
      o.packets, o.per, sent, lost, lost * o.per, dups, swaps, junk);
  return 0;
}

}  // namespace sf
