// SPDX-License-Identifier: Apache-2.0
// The view's HTTP + WebSocket server (Boost.Beast), one port, one thread:
//   GET /            the page and its files (read into memory at start)
//   GET /metrics     Prometheus text exposition
//   WebSocket        foxglove.websocket.v1 only
// Every client has a bounded send queue; a slow one loses its oldest
// messages (counted, and told so in a status message). Nothing here ever
// blocks the pipeline: the sink hands batches over through the Feed.
#pragma once

#include <strainflow/abi.h>

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "encode.hpp"
#include "feed.hpp"

namespace sf::view {

struct ServerConfig {
  std::string bind = "127.0.0.1";
  uint16_t port = 8765;
  std::string web_root;       // "" : no page (the protocol and /metrics only)
  size_t client_queue = 256;  // messages per client
  size_t max_clients = 64;
  size_t max_connections = 256;    // TCP connections at once, HTTP and WebSocket; more are closed at once
  int request_timeout_ms = 10000;  // a request (headers and body) or a reply must finish within this
  std::vector<std::string> allow_hosts, allow_origins;  // besides the view's own (admission.hpp)
  size_t max_frame = 64 * 1024;                         // largest frame a client may send, bytes
  int poll_ms = 5;                                      // how often the feed is drained
  int stats_ms = 500;                                   // the /stats channel's period
  double scene_scale = 20;
  std::string name = "strainflow";
  std::map<std::string, std::string> metadata;  // serverInfo's
};

class Server {
 public:
  Server(ServerConfig cfg, const Layout& layout, Feed& feed, const sf_binding* binding);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Listens and starts the thread; throws with the address when it cannot.
  void start();
  // Closes every client and stops the thread. Idempotent.
  void stop();
  // The port actually bound (port 0 asks the system for one).
  uint16_t port() const { return bound_port_; }
  std::string url() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  std::thread thread_;
  uint16_t bound_port_ = 0;
  bool running_ = false;
};

}  // namespace sf::view
