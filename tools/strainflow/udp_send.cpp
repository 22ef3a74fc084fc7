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

#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "udp_packet.hpp"

namespace sf {

int cmd_udp_send(int argc, char** argv) {
  std::string host = "127.0.0.1";
  unsigned port = 5600, board = 0, channels = 42, per = 10, packets = 1000, window = 8;
  double rate = 10000, loss = 0, dup = 0, reorder = 0, garbage = 0;
  unsigned long long seed = 1, first = 0;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (!cli::is_flag("udp-send", a))
      return cli::usage_error("udp-send", a[0] == '-' ? cli::unknown_option("udp-send", a) : "unexpected argument '" + a + "'");
    if (i + 1 >= argc) return cli::usage_error("udp-send", a + " needs a value");
    const char* v = argv[++i];
    if (a == "--host") host = v;
    else if (a == "--port") port = static_cast<unsigned>(std::atoi(v));
    else if (a == "--board") board = static_cast<unsigned>(std::atoi(v));
    else if (a == "--channels") channels = static_cast<unsigned>(std::atoi(v));
    else if (a == "--scans-per-packet") per = static_cast<unsigned>(std::atoi(v));
    else if (a == "--packets") packets = static_cast<unsigned>(std::atoi(v));
    else if (a == "--rate") rate = std::atof(v);
    else if (a == "--loss") loss = std::atof(v);
    else if (a == "--dup") dup = std::atof(v);
    else if (a == "--reorder") reorder = std::atof(v);
    else if (a == "--garbage") garbage = std::atof(v);
    else if (a == "--seed") seed = std::strtoull(v, nullptr, 10);
    else if (a == "--first-seq") first = std::strtoull(v, nullptr, 10);
    else if (a == "--window") window = static_cast<unsigned>(std::atoi(v));
  }
  if (udp::packet_bytes(per, channels) > 65000) {
    std::fprintf(stderr, "strainflow udp-send: %u scans of %u channels do not fit a datagram\n", per, channels);
    return 2;
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &to.sin_addr) != 1) {
    std::fprintf(stderr, "strainflow udp-send: '%s' is not an IPv4 address\n", host.c_str());
    return 2;
  }
  // Plan the faults first: at most one per packet, none on the first and
  // last, a swap only with a clean neighbour, and no swap within the
  // receiver's reorder window after a loss (so every count is unambiguous).
  enum Fault { kNone, kLost, kDup, kSwap, kSwapped };
  std::vector<Fault> plan(packets, kNone);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  unsigned since_loss = window + 2;
  for (unsigned i = 1; i + 2 < packets; ++i) {
    ++since_loss;
    if (plan[i] != kNone) continue;
    const double r = u(rng);
    if (r < loss) {
      plan[i] = kLost;
      since_loss = 0;
    } else if (r < loss + dup) {
      plan[i] = kDup;
    } else if (r < loss + dup + reorder && since_loss > window + 1 && plan[i + 1] == kNone) {
      plan[i] = kSwap;
      plan[i + 1] = kSwapped;
    }
  }
  std::vector<unsigned char> buf(udp::packet_bytes(per, channels));
  auto build = [&](unsigned i) {
    udp::Header h;
    h.board_id = board;
    h.channels = channels;
    h.first_seq = first + static_cast<uint64_t>(i) * per;
    h.t_ns = static_cast<int64_t>(i) * 1'000'000;
    h.scans = per;
    h.period_ns = per ? 1'000'000 / per : 0;
    std::memcpy(buf.data(), &h, sizeof h);
    for (unsigned s = 0; s < per; ++s)
      for (unsigned k = 0; k < channels; ++k) {
        const double v = static_cast<double>(h.first_seq + s) + k / 1000.0;
        std::memcpy(buf.data() + udp::kHeaderBytes + 8 * (static_cast<size_t>(s) * channels + k), &v, 8);
      }
  };
  auto send = [&](const void* p, size_t n) { ::sendto(fd, p, n, 0, reinterpret_cast<sockaddr*>(&to), sizeof to); };
  unsigned long long lost = 0, dups = 0, swaps = 0, junk = 0, sent = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<unsigned char> later;
  for (unsigned i = 0; i < packets; ++i) {
    if (rate > 0) std::this_thread::sleep_until(t0 + std::chrono::duration<double>(i / rate));
    if (garbage > 0 && i > 0 && i + 1 < packets && u(rng) < garbage) {
      std::vector<unsigned char> g(1 + rng() % 200);
      for (auto& c : g) c = static_cast<unsigned char>(rng());
      if (g.size() >= 4 && rng() % 2) std::memcpy(g.data(), &udp::kMagic, 4);  // half look like packets, badly sized
      send(g.data(), g.size());
      ++junk;
    }
    switch (plan[i]) {
      case kLost: ++lost; continue;
      case kSwap:  // hold this one back until after the next
        build(i);
        later = buf;
        ++swaps;
        continue;
      case kSwapped:
        build(i);
        send(buf.data(), buf.size());
        send(later.data(), later.size());
        sent += 2;
        continue;
      default: break;
    }
    build(i);
    send(buf.data(), buf.size());
    ++sent;
    if (plan[i] == kDup) {
      send(buf.data(), buf.size());
      ++dups;
    }
  }
  ::close(fd);
  std::printf("udp-send: %u packets of %u scans, %llu sent, lost %llu (%llu scans), duplicated %llu, reordered %llu, garbage %llu\n",
              packets, per, sent, lost, lost * per, dups, swaps, junk);
  return 0;
}

}  // namespace sf
