// SPDX-License-Identifier: Apache-2.0
// The view server's inside, shared by its three parts: server.cpp (the
// acceptor, the feed's fan-out, the timers), http_session.cpp (files,
// /metrics, admission, the upgrade) and ws_session.cpp (a Foxglove client).
// Everything here runs on the server's one io thread.
#pragma once

#include <utility>  // before Boost 1.74's asio, which needs std::exchange in C++20

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "admission.hpp"
#include "server.hpp"

namespace sf::view {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

// A page's file, read at start.
struct File {
  std::string body, type;
};

// One open connection, counted while it lives (moved from the HTTP session
// to the WebSocket session it becomes). The io thread's alone.
class Slot {
 public:
  explicit Slot(uint64_t& open) : open_(&open) { ++*open_; }
  Slot(Slot&& o) noexcept : open_(std::exchange(o.open_, nullptr)) {}
  Slot(const Slot&) = delete;
  Slot& operator=(const Slot&) = delete;
  Slot& operator=(Slot&&) = delete;
  ~Slot() {
    if (open_) --*open_;
  }

 private:
  uint64_t* open_;
};

// A WebSocket client as the server sees it (ws_session.cpp).
class Client {
 public:
  virtual ~Client() = default;
  // Its subscription id for channel c (-1: none).
  virtual int64_t subscription(Channel c) const = 0;
  virtual void send_data(uint32_t sub, uint64_t stamp, const std::shared_ptr<const std::string>& payload) = 0;
  // A status message for the messages dropped since the last one, if any.
  virtual void report_drops() = 0;
  virtual void close() = 0;
};

struct Server::Impl {
  Impl(ServerConfig c, const Layout& l, Feed& f, const sf_binding* b)
      : cfg(std::move(c)),
        layout(l),
        feed(f),
        binding(b),
        acceptor(ioc),
        poll_timer(ioc),
        stats_timer(ioc),
        stop_timer(ioc),
        accept_timer(ioc) {}

  ServerConfig cfg;
  const Layout& layout;
  Feed& feed;
  const sf_binding* binding;
  ViewCounters counters;  // before ioc: the sessions its handlers own count themselves out of it
  net::io_context ioc{1};
  tcp::acceptor acceptor;
  net::steady_timer poll_timer, stats_timer, stop_timer, accept_timer;
  std::optional<Admission> admission;  // once the port is known
  std::map<std::string, File> files;
  std::vector<std::shared_ptr<Client>> sessions;
  std::vector<Channel> channels;
  std::string server_info, advertise;
  std::array<int, kChannels> subscribers{};  // per channel, over every client
  Clock clock;
  bool stopping = false;

  void do_accept();
  void poll();
  void stats_tick();
  void fan_out(Channel c, const std::shared_ptr<const std::string>& payload, uint64_t stamp);
  void remove(Client* s);
  void gather(sf_run_stats& run, std::vector<sf_node_stats>& nodes);
  std::string metrics();
  std::string stats_payload();
  void shutdown();
};

// Every regular file under root, read once (http_session.cpp).
std::map<std::string, File> load_files(const std::string& root);
// One HTTP connection, served until it closes or becomes a WebSocket.
void serve_http(tcp::socket&& s, Server::Impl& srv);
// An upgrade request that passed admission: the client joins srv.sessions
// and the handshake is answered.
void open_websocket(tcp::socket&& s, Slot slot, Server::Impl& srv, http::request<http::string_body> req);

}  // namespace sf::view
