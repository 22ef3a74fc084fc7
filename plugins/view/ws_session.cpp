// SPDX-License-Identifier: Apache-2.0
// One Foxglove WebSocket client: the handshake, subscribe and
// unsubscribe, and a bounded send queue that drops its oldest messages
// (counted, and told in a status message) rather than ever block.
#include <nlohmann/json.hpp>

#include <chrono>
#include <deque>

#include "server_impl.hpp"

namespace sf::view {
namespace {

using json = nlohmann::json;

std::string status_message(int level, const std::string& text) {
  return json{{"op", "status"}, {"level", level}, {"message", text}}.dump();
}

// One WebSocket client.
class WsSession : public Client, public std::enable_shared_from_this<WsSession> {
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
  void send_data(uint32_t sub, uint64_t stamp, const std::shared_ptr<const std::string>& payload) override {
    Out o;
    o.header = message_header(sub, stamp);
    o.payload = payload;
    o.binary = true;
    enqueue(std::move(o));
  }
  int64_t subscription(Channel c) const override { return sub_of_[c]; }
  void report_drops() override {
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
  void close() override {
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

}  // namespace

void open_websocket(tcp::socket&& s, Slot slot, Server::Impl& srv, http::request<http::string_body> req) {
  auto c = std::make_shared<WsSession>(std::move(s), std::move(slot), srv);
  srv.sessions.push_back(c);
  c->accept(std::move(req));
}

}  // namespace sf::view
