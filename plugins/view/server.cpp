// SPDX-License-Identifier: Apache-2.0
#include "server.hpp"

#include "admission.hpp"

#include <strainflow/plugin.hpp>

#include <utility>  // before Boost 1.74's asio, which needs std::exchange in C++20

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace sf::view {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using json = nlohmann::json;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";

namespace {

struct File {
  std::string body, type;
};

const char* content_type(const std::string& path) {
  auto ends = [&](const char* s) {
    const size_t n = std::strlen(s);
    return path.size() >= n && path.compare(path.size() - n, n, s) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js") || ends(".mjs")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".png")) return "image/png";
  if (ends(".svg")) return "image/svg+xml";
  if (ends(".json")) return "application/json";
  return "application/octet-stream";
}

// Every regular file under root, read once: the server answers only for
// these paths, so no request can reach outside them.
std::map<std::string, File> load_files(const std::string& root) {
  namespace fs = std::filesystem;
  std::map<std::string, File> out;
  if (root.empty()) return out;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw std::runtime_error("web_root '" + root + "' is not a folder");
  uint64_t total = 0;
  for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it.depth() > 4) it.disable_recursion_pending();
    if (!it->is_regular_file(ec) || it->is_symlink(ec)) continue;
    const uint64_t size = it->file_size(ec);
    if (ec || size > (16u << 20) || total + size > (64u << 20)) continue;
    std::ifstream f(it->path(), std::ios::binary);
    std::ostringstream s;
    s << f.rdbuf();
    const std::string rel = "/" + fs::relative(it->path(), root, ec).generic_string();
    total += size;
    out[rel] = File{s.str(), content_type(rel)};
  }
  return out;
}

bool offers_subprotocol(beast::string_view header) {
  std::string h(header);
  size_t p = 0;
  while (p <= h.size()) {
    size_t c = h.find(',', p);
    if (c == std::string::npos) c = h.size();
    std::string tok = h.substr(p, c - p);
    const size_t a = tok.find_first_not_of(" \t"), b = tok.find_last_not_of(" \t");
    if (a != std::string::npos && tok.substr(a, b - a + 1) == kSubprotocol) return true;
    p = c + 1;
  }
  return false;
}

std::string status_message(int level, const std::string& text) {
  return json{{"op", "status"}, {"level", level}, {"message", text}}.dump();
}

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

}  // namespace

class WsSession;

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
  std::vector<std::shared_ptr<WsSession>> sessions;
  std::vector<Channel> channels;
  std::string server_info, advertise;
  std::array<int, kChannels> subscribers{};  // per channel, over every client
  Clock clock;
  bool stopping = false;

  void do_accept();
  void poll();
  void stats_tick();
  void fan_out(Channel c, const std::shared_ptr<const std::string>& payload, uint64_t stamp);
  void remove(WsSession* s);
  void gather(sf_run_stats& run, std::vector<sf_node_stats>& nodes);
  std::string metrics();
  std::string stats_payload();
  void shutdown();
};

// One WebSocket client.
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket&& s, Slot slot, Server::Impl& srv) : ws_(std::move(s)), slot_(std::move(slot)), srv_(srv) {
    sub_of_.fill(-1);
  }

  void accept(http::request<http::string_body> req) {
    ws_.set_option(websocket::stream_base::timeout{std::chrono::seconds(10), std::chrono::seconds(60), true});
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, kSubprotocol);
      res.set(http::field::server, "strainflow-view");
    }));
    ws_.read_message_max(srv_.cfg.max_frame);
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  void send_text(std::string text) {
    Out o;
    o.payload = std::make_shared<const std::string>(std::move(text));
    o.binary = false;
    enqueue(std::move(o));
  }
  void send_data(uint32_t sub, uint64_t stamp, const std::shared_ptr<const std::string>& payload) {
    Out o;
    o.header = message_header(sub, stamp);
    o.payload = payload;
    o.binary = true;
    enqueue(std::move(o));
  }
  int64_t subscription(Channel c) const { return sub_of_[c]; }
  void report_drops() {
    if (dropped_ == reported_) return;
    const uint64_t now = dropped_ - reported_;
    reported_ = dropped_;
    send_text(json{{"op", "status"},
                   {"level", 1},
                   {"id", "strainflow.dropped"},
                   {"message", "strainflow: " + std::to_string(now) +
                                   " messages dropped: this client reads slower than the data arrives (" +
                                   std::to_string(dropped_) + " in all)"},
                   {"dropped", dropped_}}
                  .dump());
  }
  void close() {
    closed_ = true;
    beast::error_code ec;
    if (!writing_) {
      ws_.async_close(websocket::close_code::going_away, [self = shared_from_this()](beast::error_code) {});
    } else {
      beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
      beast::get_lowest_layer(ws_).socket().close(ec);
    }
  }
  void drop_subscriptions() {
    for (int c = 0; c < kChannels; ++c)
      if (sub_of_[c] >= 0) srv_.subscribers[c]--;
    sub_of_.fill(-1);
  }

 private:
  struct Out {
    std::array<uint8_t, 13> header{};
    std::shared_ptr<const std::string> payload;
    bool binary = false;
  };

  void on_accept(beast::error_code ec) {
    if (ec) {
      srv_.counters.refused++;
      srv_.remove(this);
      return;
    }
    srv_.counters.clients_total++;
    send_text(srv_.server_info);
    send_text(srv_.advertise);
    do_read();
  }
  void do_read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) {
      if (ec == websocket::error::message_too_big) srv_.counters.refused++;
      drop_subscriptions();
      srv_.remove(this);
      return;
    }
    if (ws_.got_binary())
      send_text(status_message(2, "strainflow: this server accepts no client messages in binary (no clientPublish)"));
    else
      handle(beast::buffers_to_string(in_.data()));
    in_.consume(in_.size());
    do_read();
  }

  void handle(const std::string& text) {
    json m;
    try {
      m = json::parse(text);
    } catch (const std::exception& e) {
      srv_.counters.refused++;
      send_text(status_message(2, std::string("strainflow: not JSON: ") + e.what()));
      return;
    }
    if (!m.is_object() || !m.contains("op") || !m["op"].is_string()) {
      srv_.counters.refused++;
      send_text(status_message(2, "strainflow: a text message must be a JSON object with a string 'op'"));
      return;
    }
    const std::string op = m["op"].get<std::string>();
    if (op == "subscribe") return subscribe(m);
    if (op == "unsubscribe") return unsubscribe(m);
    send_text(status_message(1, "strainflow: operation '" + op.substr(0, 64) + "' is not supported"));
  }

  static bool as_u32(const json& v, uint32_t& out) {
    if (!v.is_number_integer() && !v.is_number_unsigned()) return false;
    if (v.is_number_unsigned()) {
      const uint64_t u = v.get<uint64_t>();
      if (u > 0xffffffffu) return false;
      out = static_cast<uint32_t>(u);
      return true;
    }
    const int64_t i = v.get<int64_t>();
    if (i < 0 || i > 0xffffffffLL) return false;
    out = static_cast<uint32_t>(i);
    return true;
  }

  void subscribe(const json& m) {
    if (!m.contains("subscriptions") || !m["subscriptions"].is_array()) {
      send_text(status_message(2, "strainflow: subscribe needs an array 'subscriptions'"));
      return;
    }
    for (const auto& s : m["subscriptions"]) {
      uint32_t id = 0, ch = 0;
      if (!s.is_object() || !s.contains("id") || !s.contains("channelId") || !as_u32(s["id"], id) ||
          !as_u32(s["channelId"], ch)) {
        send_text(status_message(2, "strainflow: each subscription needs an 'id' and a 'channelId', whole numbers"));
        continue;
      }
      const bool known =
          ch >= 1 && ch <= kChannels &&
          std::find(srv_.channels.begin(), srv_.channels.end(), static_cast<Channel>(ch - 1)) != srv_.channels.end();
      if (!known) {
        send_text(status_message(2, "strainflow: no channel " + std::to_string(ch)));
        continue;
      }
      bool reused = false;
      for (int64_t sid : sub_of_) reused |= sid == static_cast<int64_t>(id);
      if (reused) {
        send_text(status_message(2, "strainflow: subscription id " + std::to_string(id) + " is in use"));
        continue;
      }
      const Channel c = static_cast<Channel>(ch - 1);
      if (sub_of_[c] >= 0) {
        send_text(status_message(1, "strainflow: already subscribed to channel " + std::to_string(ch)));
        continue;
      }
      sub_of_[c] = id;
      srv_.subscribers[c]++;
    }
  }

  void unsubscribe(const json& m) {
    if (!m.contains("subscriptionIds") || !m["subscriptionIds"].is_array()) {
      send_text(status_message(2, "strainflow: unsubscribe needs an array 'subscriptionIds'"));
      return;
    }
    for (const auto& v : m["subscriptionIds"]) {
      uint32_t id = 0;
      if (!as_u32(v, id)) continue;
      for (int c = 0; c < kChannels; ++c)
        if (sub_of_[c] == static_cast<int64_t>(id)) {
          sub_of_[c] = -1;
          srv_.subscribers[c]--;
        }
    }
  }

  // The bounded queue: when full, the oldest waiting message goes.
  void enqueue(Out o) {
    if (closed_) return;
    if (pending_.size() >= srv_.cfg.client_queue) {
      pending_.pop_front();
      dropped_++;
      srv_.counters.messages_dropped++;
    }
    pending_.push_back(std::move(o));
    if (!writing_) do_write();
  }
  void do_write() {
    if (pending_.empty() || closed_) {
      writing_ = false;
      return;
    }
    writing_ = true;
    inflight_ = std::move(pending_.front());
    pending_.pop_front();
    auto done = [self = shared_from_this()](beast::error_code ec, size_t) { self->on_write(ec); };
    if (inflight_.binary) {
      ws_.binary(true);
      const std::array<net::const_buffer, 2> bufs{net::buffer(inflight_.header),
                                                  net::buffer(inflight_.payload->data(), inflight_.payload->size())};
      ws_.async_write(bufs, std::move(done));
    } else {
      ws_.text(true);
      ws_.async_write(net::buffer(inflight_.payload->data(), inflight_.payload->size()), std::move(done));
    }
  }
  void on_write(beast::error_code ec) {
    inflight_.payload.reset();
    writing_ = false;
    if (ec) {
      closed_ = true;
      beast::error_code ignored;
      beast::get_lowest_layer(ws_).socket().close(ignored);
      return;
    }
    srv_.counters.messages_sent++;
    do_write();
  }

  websocket::stream<beast::tcp_stream> ws_;
  Slot slot_;
  Server::Impl& srv_;
  beast::flat_buffer in_;
  std::deque<Out> pending_;
  Out inflight_;
  bool writing_ = false, closed_ = false;
  uint64_t dropped_ = 0, reported_ = 0;
  std::array<int64_t, kChannels> sub_of_{};
};

// One HTTP connection: files, /metrics, or the upgrade to a WebSocket.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& s, Server::Impl& srv)
      : stream_(std::move(s)), slot_(srv.counters.connections_open), srv_(srv) {}
  void run() { do_read(); }

 private:
  void do_read() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(16 * 1024);
    // Headers that never finish, or an idle keep-alive: closed after this.
    stream_.expires_after(std::chrono::milliseconds(srv_.cfg.request_timeout_ms));
    http::async_read(stream_, buf_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) {
      if (ec != http::error::end_of_stream && ec != beast::error::timeout && ec != net::error::operation_aborted)
        srv_.counters.refused++;
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
      return;
    }
    http::request<http::string_body> req = parser_->release();
    if (const std::string why =
            srv_.admission->refuse(std::string(req[http::field::host]), std::string(req[http::field::origin]));
        !why.empty()) {
      srv_.counters.refused++;
      return reply(req, http::status::forbidden, "text/plain", "strainflow view: " + why + "\n", false);
    }
    if (websocket::is_upgrade(req)) {
      if (!offers_subprotocol(req[http::field::sec_websocket_protocol]))
        return reply(req, http::status::bad_request, "text/plain",
                     std::string("this server speaks the WebSocket subprotocol ") + kSubprotocol + " only\n", false);
      // A client must wait for the 101 before it sends frames (RFC 6455 4.1):
      // refuse one that did not rather than lose what it sent.
      if (buf_.size() > 0) {
        srv_.counters.refused++;
        return reply(req, http::status::bad_request, "text/plain",
                     "data sent before the WebSocket handshake was answered\n", false);
      }
      if (srv_.stopping) return reply(req, http::status::service_unavailable, "text/plain", "stopping\n", false);
      if (srv_.sessions.size() >= srv_.cfg.max_clients) {
        srv_.counters.refused++;
        return reply(req, http::status::service_unavailable, "text/plain",
                     "too many viewers (max_clients " + std::to_string(srv_.cfg.max_clients) + ")\n", false);
      }
      stream_.expires_never();
      auto s = std::make_shared<WsSession>(stream_.release_socket(), std::move(slot_), srv_);
      srv_.sessions.push_back(s);
      s->accept(std::move(req));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head)
      return reply(req, http::status::method_not_allowed, "text/plain", "GET only\n", req.keep_alive());
    std::string path(req.target());
    const size_t q = path.find('?');
    if (q != std::string::npos) path.resize(q);
    if (path == "/metrics")
      return reply(req, http::status::ok, "text/plain; version=0.0.4; charset=utf-8", srv_.metrics(), req.keep_alive());
    if (path == "/stats.json")
      return reply(req, http::status::ok, "application/json", srv_.stats_payload(), req.keep_alive());
    if (path == "/") path = "/index.html";
    auto it = srv_.files.find(path);
    if (it == srv_.files.end()) {
      if (path == "/index.html")
        return reply(req, http::status::ok, "text/html; charset=utf-8",
                     "<!doctype html><title>strainflow view</title><p>The page's files are not installed "
                     "(web_root is empty); the Foxglove WebSocket protocol and <a href=/metrics>/metrics</a> work.\n",
                     req.keep_alive());
      return reply(req, http::status::not_found, "text/plain", "not found\n", req.keep_alive());
    }
    reply(req, http::status::ok, it->second.type, it->second.body, req.keep_alive());
  }

  void reply(const http::request<http::string_body>& req, http::status st, const std::string& type, std::string body,
             bool keep) {
    auto res = std::make_shared<http::response<http::string_body>>(st, req.version());
    res->set(http::field::server, "strainflow-view");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-cache");
    res->keep_alive(keep);
    if (req.method() != http::verb::head) res->body() = std::move(body);
    res->prepare_payload();
    stream_.expires_after(std::chrono::milliseconds(srv_.cfg.request_timeout_ms));  // a client that does not read
    http::async_write(stream_, *res, [self = shared_from_this(), res, keep](beast::error_code ec, size_t) {
      if (!ec && keep) return self->do_read();
      beast::error_code ignored;
      self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    });
  }

  beast::tcp_stream stream_;
  Slot slot_;
  Server::Impl& srv_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

void Server::Impl::do_accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket s) {
    if (stopping) return;
    if (ec == net::error::no_descriptors || ec.value() == ENFILE) {
      // Out of descriptors: the connection waits in the backlog; accepting
      // again at once would spin a core on the same error.
      counters.accept_waits++;
      accept_timer.expires_after(std::chrono::milliseconds(100));
      accept_timer.async_wait([this](beast::error_code e) {
        if (!e && !stopping) do_accept();
      });
      return;
    }
    if (!ec && counters.connections_open >= cfg.max_connections) {
      counters.refused++;  // closed at once: every connection holds a descriptor
      beast::error_code ignored;
      s.close(ignored);
    } else if (!ec) {
      std::make_shared<HttpSession>(std::move(s), *this)->run();
    }
    do_accept();
  });
}

void Server::Impl::remove(WsSession* s) {
  for (size_t i = 0; i < sessions.size(); ++i)
    if (sessions[i].get() == s) {
      sessions.erase(sessions.begin() + static_cast<long>(i));
      return;
    }
}

void Server::Impl::fan_out(Channel c, const std::shared_ptr<const std::string>& payload, uint64_t stamp) {
  for (auto& s : sessions) {
    const int64_t sub = s->subscription(c);
    if (sub >= 0) s->send_data(static_cast<uint32_t>(sub), stamp, payload);
  }
}

void Server::Impl::poll() {
  uint32_t slot;
  while (const Batch* b = feed.take(slot)) {
    if (b->n > 0) {
      const uint64_t stamp = static_cast<uint64_t>(b->t_ns[b->n - 1] + clock.mono_to_epoch_ns);
      for (Channel c : channels) {
        if (c == kStats || subscribers[c] <= 0) continue;
        auto payload = std::make_shared<const std::string>(encode(c, layout, *b, clock, cfg.scene_scale));
        fan_out(c, payload, stamp);
      }
    }
    feed.release(slot);
  }
  counters.batches_lost = feed.lost_batches();
  if (stopping) return;
  poll_timer.expires_after(std::chrono::milliseconds(cfg.poll_ms));
  poll_timer.async_wait([this](beast::error_code ec) {
    if (!ec) poll();
  });
}

// The run's statistics now, and the view's counters brought up to date.
void Server::Impl::gather(sf_run_stats& run, std::vector<sf_node_stats>& nodes) {
  run = sf_run_stats{};
  if (binding) sf::run_stats(*binding, run, nodes);
  counters.clients = sessions.size();
  counters.batches_lost = feed.lost_batches();
}

std::string Server::Impl::stats_payload() {
  sf_run_stats run;
  std::vector<sf_node_stats> nodes;
  gather(run, nodes);
  return stats_json(run, nodes, counters, clock, sf::mono_ns());
}

std::string Server::Impl::metrics() {
  sf_run_stats run;
  std::vector<sf_node_stats> nodes;
  gather(run, nodes);
  return metrics_text(run, nodes, counters);
}

void Server::Impl::stats_tick() {
  if (subscribers[kStats] > 0) {
    auto payload = std::make_shared<const std::string>(stats_payload());
    fan_out(kStats, payload, static_cast<uint64_t>(sf::mono_ns() + clock.mono_to_epoch_ns));
  }
  for (auto& s : sessions) s->report_drops();
  if (stopping) return;
  stats_timer.expires_after(std::chrono::milliseconds(cfg.stats_ms));
  stats_timer.async_wait([this](beast::error_code ec) {
    if (!ec) stats_tick();
  });
}

void Server::Impl::shutdown() {
  // The last batches and the final statistics first, then goodbye.
  poll();
  stats_tick();
  stopping = true;
  beast::error_code ec;
  acceptor.close(ec);
  poll_timer.cancel();
  stats_timer.cancel();
  accept_timer.cancel();
  for (auto& s : sessions) s->close();
  stop_timer.expires_after(std::chrono::milliseconds(300));
  stop_timer.async_wait([this](beast::error_code) { ioc.stop(); });
}

Server::Server(ServerConfig cfg, const Layout& layout, Feed& feed, const sf_binding* binding)
    : impl_(std::make_unique<Impl>(std::move(cfg), layout, feed, binding)) {}

Server::~Server() { stop(); }

std::string Server::url() const {
  const std::string host = impl_->cfg.bind == "0.0.0.0" || impl_->cfg.bind == "::" ? "localhost" : impl_->cfg.bind;
  const bool v6 = host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(bound_port_) + "/";
}

void Server::start() {
  Impl& s = *impl_;
  s.files = load_files(s.cfg.web_root);
  s.clock.mono_to_epoch_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count() -
      sf::mono_ns();
  s.channels = available_channels(s.layout);
  json info{{"op", "serverInfo"},
            {"name", s.cfg.name},
            {"capabilities", json::array()},
            {"sessionId", std::to_string(s.clock.mono_to_epoch_ns + sf::mono_ns())}};
  info["metadata"] = json::object();
  for (const auto& [k, v] : s.cfg.metadata) info["metadata"][k] = v;
  s.server_info = info.dump();
  json adv{{"op", "advertise"}, {"channels", json::array()}};
  for (Channel c : s.channels)
    adv["channels"].push_back({{"id", static_cast<int>(c) + 1},
                               {"topic", kChannelInfo[c].topic},
                               {"encoding", "json"},
                               {"schemaName", kChannelInfo[c].schema_name},
                               {"schema", schema_for(c, s.layout)},
                               {"schemaEncoding", "jsonschema"}});
  s.advertise = adv.dump();

  const std::string where = s.cfg.bind + ":" + std::to_string(s.cfg.port);
  beast::error_code ec;
  const auto addr = net::ip::make_address(s.cfg.bind, ec);
  if (ec) throw std::runtime_error("bind: '" + s.cfg.bind + "' is not an IP address");
  const tcp::endpoint ep(addr, s.cfg.port);
  s.acceptor.open(ep.protocol(), ec);
  if (!ec) s.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(ep, ec);
  if (!ec) s.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
  bound_port_ = s.acceptor.local_endpoint().port();
  s.admission.emplace(s.cfg.bind, bound_port_, s.cfg.allow_hosts, s.cfg.allow_origins);
  s.do_accept();
  s.poll();
  s.stats_tick();
  running_ = true;
  thread_ = std::thread([this] { impl_->ioc.run(); });
}

void Server::stop() {
  if (!running_) return;
  running_ = false;
  net::post(impl_->ioc, [this] { impl_->shutdown(); });
  thread_.join();
  impl_->sessions.clear();
}

}  // namespace sf::view
