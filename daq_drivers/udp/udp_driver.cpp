// SPDX-License-Identifier: Apache-2.0
// udp: scans from a networked ADC that streams the packets of
// udp_packet.hpp. Lost packets become sequence gaps (counted by every sink
// as the board's gaps); duplicated packets are dropped and counted;
// packets that arrive out of order are held in a reorder window and
// delivered in order; malformed packets are counted and never crash the
// driver. Counts are printed when the driver stops.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <cerrno>
#include <cstring>
#include <map>
#include <set>

#include "formats/udp/udp_packet.hpp"

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_string("bind", "127.0.0.1", "address to listen on (0.0.0.0: every interface)"),
    sf::param_int("port", "", "5600", 1, 65535, "UDP port"),
    sf::param_int("board_id", "", "0", 0, 4294967295.0, "accept packets of this board only"),
    sf::param_list("channels", "",
                   "the board's channel names in packet order (default: the robot's scan channels; name them "
                   "with condition's channel_map)"),
    sf::param_list("extra", "", "channels after those, in packet order"),
    sf::param_int("reorder_window", "packets", "8", 0, 4096,
                  "packets held while waiting for a missing one before it is declared lost"),
    sf::param_int("receive_buffer", "bytes", "8388608", 65536, 1073741824, "socket receive buffer (SO_RCVBUF)"),
};

class Udp : public sf::Node {
 public:
  Udp(const sf::Params& p, const sf_robot& robot) {
    bind_ = p.str("bind");
    port_ = static_cast<uint16_t>(p.integer("port"));
    board_ = static_cast<uint32_t>(p.integer("board_id"));
    window_ = static_cast<size_t>(p.integer("reorder_window"));
    rcvbuf_ = static_cast<int>(p.integer("receive_buffer"));
    in_addr a{};
    if (inet_pton(AF_INET, bind_.c_str(), &a) != 1)
      throw sf::ParamError("bind", "'" + bind_ + "' is not an IPv4 address");
    outputs_ = sf::channels::board_channels(robot, p.list("channels"), p.list("extra"));
  }

  void start() override {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    if (fd_ < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_, sizeof rcvbuf_);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_port = htons(port_);
    inet_pton(AF_INET, bind_.c_str(), &sa.sin_addr);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0) {
      const std::string e = std::strerror(errno);
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error("bind " + bind_ + ":" + std::to_string(port_) + ": " + e);
    }
    packet_.resize(65536);
    have_expected_ = false;
    held_.clear();
    cur_.scans = 0;
    cur_i_ = 0;
    received_ = duplicated_ = reordered_ = malformed_ = lost_ = too_late_ = overlapping_ = 0;
    highest_end_ = 0;
    delivered_.clear();
  }

  void stop() override {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    std::fprintf(stderr,
                 "udp %s:%u board %u: %llu packets received, %llu scans lost in gaps, %llu duplicated, "
                 "%llu reordered, %llu too late, %llu overlapping, %llu malformed, %zu held behind a gap at stop "
                 "(not delivered)\n",
                 bind_.c_str(), port_, board_, static_cast<unsigned long long>(received_),
                 static_cast<unsigned long long>(lost_), static_cast<unsigned long long>(duplicated_),
                 static_cast<unsigned long long>(reordered_), static_cast<unsigned long long>(too_late_),
                 static_cast<unsigned long long>(overlapping_), static_cast<unsigned long long>(malformed_),
                 held_.size());
  }
  ~Udp() override {
    if (fd_ >= 0) ::close(fd_);
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const int64_t deadline = sf::mono_ns() + timeout_ns;
    const uint32_t end = b.n + max;  // up to `max` scans after those the block has
    while (b.n < end) {
      if (cur_i_ < cur_.scans) {
        copy_scans(b, end);
        continue;
      }
      if (next_in_order()) continue;
      // Nothing in order to deliver: receive, waiting at most until the deadline.
      const int64_t left = deadline - sf::mono_ns();
      if (b.n > 0 && left <= 0) break;
      pollfd pfd{fd_, POLLIN, 0};
      const int r = ::poll(&pfd, 1, left > 0 ? static_cast<int>((left + 999'999) / 1'000'000) : 0);
      if (r < 0 && errno != EINTR) return fail(std::string("poll: ") + std::strerror(errno));
      if (r <= 0) break;
      drain();
    }
    return SF_OK;
  }

 private:
  struct Packet {
    sf::udp::Header h;
    std::vector<double> samples;
  };

  // Reads every datagram waiting on the socket into the reorder store.
  void drain() {
    for (;;) {
      const ssize_t n = ::recv(fd_, packet_.data(), packet_.size(), 0);
      if (n < 0) return;  // EAGAIN: drained
      accept(static_cast<size_t>(n));
    }
  }

  void accept(size_t n) {
    sf::udp::Header h;
    if (!sf::udp::parse_packet(packet_.data(), n, static_cast<uint32_t>(outputs_.size()), h)) {
      ++malformed_;
      return;
    }
    if (h.board_id != board_) return;  // another board on the same port
    ++received_;
    if (!have_expected_) {
      have_expected_ = true;
      expected_ = h.first_seq;
    }
    if (h.first_seq < expected_ || held_.count(h.first_seq)) {
      // Delivered, or held, already: a duplicate; or a packet declared
      // lost that turned up after all, too late to deliver.
      if (delivered_.count(h.first_seq) || held_.count(h.first_seq))
        ++duplicated_;
      else
        ++too_late_;
      return;
    }
    // Late: a packet with a higher sequence number arrived before this one.
    if (h.first_seq < highest_end_) ++reordered_;
    highest_end_ = std::max<uint64_t>(highest_end_, h.first_seq + h.scans);
    Packet& p = held_[h.first_seq];
    p.h = h;
    p.samples.resize(static_cast<size_t>(h.scans) * h.channels);
    std::memcpy(p.samples.data(), packet_.data() + sf::udp::kHeaderBytes, p.samples.size() * 8);
  }

  // Moves the next packet in sequence to cur_, or, when the window is full,
  // gives up on the missing one (lost: a gap the engine sees too).
  bool next_in_order() {
    if (held_.empty()) return false;
    auto it = held_.begin();
    if (it->first > expected_) {
      if (held_.size() <= window_) return false;  // wait for the missing packet
      lost_ += it->first - expected_;
      expected_ = it->first;
    }
    cur_ = it->second.h;
    cur_samples_.swap(it->second.samples);
    held_.erase(it);
    // Remember what was delivered lately, to tell duplicates from packets
    // that arrive after being given up.
    delivered_.insert(cur_.first_seq);
    if (delivered_.size() > 4 * window_ + 64) delivered_.erase(delivered_.begin());
    // A packet starting before what was delivered (a board resending an
    // overlapping range) gives only its new scans: none twice, and the
    // lost count never runs backwards.
    cur_i_ = 0;
    if (cur_.first_seq < expected_) {
      ++overlapping_;
      cur_i_ = static_cast<uint32_t>(std::min<uint64_t>(expected_ - cur_.first_seq, cur_.scans));
    }
    expected_ = std::max<uint64_t>(expected_, cur_.first_seq + cur_.scans);
    return true;
  }

  void copy_scans(sf_block& b, uint32_t max) {
    const size_t c = cur_.channels;
    while (cur_i_ < cur_.scans && b.n < max) {
      const uint32_t i = b.n++;
      for (size_t k = 0; k < c; ++k) sf::column(b, out_col(k))[i] = cur_samples_[cur_i_ * c + k];
      b.seq[i] = cur_.first_seq + cur_i_;
      b.t_ns[i] = cur_.t_ns + static_cast<int64_t>(cur_i_) * cur_.period_ns;
      ++cur_i_;
    }
  }

  std::string bind_;
  uint16_t port_ = 0;
  uint32_t board_ = 0;
  size_t window_ = 8;
  int rcvbuf_ = 0, fd_ = -1;
  std::vector<unsigned char> packet_;
  std::map<uint64_t, Packet> held_;  // by first sequence number
  bool have_expected_ = false;
  uint64_t expected_ = 0;
  sf::udp::Header cur_;  // the packet being copied out (scans = 0: none)
  std::vector<double> cur_samples_;
  uint32_t cur_i_ = 0;
  uint64_t received_ = 0, duplicated_ = 0, reordered_ = 0, malformed_ = 0, lost_ = 0, too_late_ = 0, overlapping_ = 0;
  uint64_t highest_end_ = 0;      // end of the highest packet received
  std::set<uint64_t> delivered_;  // recent packets delivered, by first sequence number
};

}  // namespace

STRAINFLOW_PLUGIN(Udp, SF_KIND_DRIVER, "udp", "1.0", "driver",
                  "scans from a networked ADC streaming strainflow UDP packets; loss, duplicates, reordering counted",
                  kParams)
