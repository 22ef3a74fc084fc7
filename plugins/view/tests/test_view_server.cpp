// SPDX-License-Identifier: Apache-2.0
// The view's server in process: a producer thread (as the sink's) hands
// batches through the Feed's lock-free rings while the server's thread
// drains, encodes and sends them to a WebSocket client. Every value that
// arrives is the one its scan was given; sequence numbers only increase
// (a batch the server could not take is lost and counted, never reordered).
// Runs under ThreadSanitizer (label tsan).
#include <utility>  // before Boost 1.74's asio (std::exchange in C++20)

#include <gtest/gtest.h>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <strainflow/plugin.hpp>

#include <atomic>
#include <thread>

#include "encode.hpp"
#include "feed.hpp"
#include "server.hpp"

namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using json = nlohmann::json;

TEST(ViewServer, BatchesFromAProducerThreadReachAClientIntactAndInOrder) {
  sf::view::Layout l;
  l.names = {"x", "y", "z", "dx", "dy", "dz", "rx", "ry", "rz"};
  for (int c = 0; c < 9; ++c) {
    l.cols.push_back(c);
    l.eecp.push_back(c);
  }
  constexpr int kPerBatch = 4;
  sf::view::Feed feed(8, kPerBatch, l.width());
  sf::view::ServerConfig cfg;
  cfg.port = 0;
  cfg.poll_ms = 1;
  sf::view::Server srv(cfg, l, feed, nullptr);
  srv.start();

  std::atomic<bool> stop{false};
  std::thread producer([&] {
    uint64_t seq = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      sf::view::Batch& b = feed.current();
      for (int k = 0; k < kPerBatch; ++k, ++seq) {
        b.seq[k] = seq;
        b.t_ns[k] = sf::mono_ns();
        b.flags[k] = static_cast<uint32_t>(seq % 3);
        for (int c = 0; c < 9; ++c) b.v[k * 9 + c] = static_cast<double>(seq) * 10 + c;
      }
      b.n = kPerBatch;
      feed.publish();
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  });

  net::io_context ioc;
  websocket::stream<tcp::socket> ws(ioc);
  ws.next_layer().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), srv.port()));
  ws.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
    req.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1");
  }));
  ws.handshake("127.0.0.1:" + std::to_string(srv.port()), "/");
  beast::flat_buffer buf;
  ws.read(buf);
  EXPECT_EQ(json::parse(beast::buffers_to_string(buf.data()))["op"], "serverInfo");
  buf.consume(buf.size());
  ws.read(buf);
  const json adv = json::parse(beast::buffers_to_string(buf.data()));
  buf.consume(buf.size());
  ASSERT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"][0]["topic"], "/eecp");
  ws.write(net::buffer(
      json{{"op", "subscribe"}, {"subscriptions", {{{"id", 5}, {"channelId", adv["channels"][0]["id"]}}}}}.dump()));

  int64_t last = -1;
  int messages = 0, scans = 0;
  while (messages < 200) {
    ws.read(buf);
    const std::string m = beast::buffers_to_string(buf.data());
    buf.consume(buf.size());
    if (!ws.got_binary()) continue;
    ASSERT_GE(m.size(), 13u);
    ASSERT_EQ(static_cast<uint8_t>(m[0]), 1);
    uint32_t sub = 0;
    for (int i = 0; i < 4; ++i) sub |= static_cast<uint32_t>(static_cast<uint8_t>(m[1 + i])) << (8 * i);
    ASSERT_EQ(sub, 5u);
    const json j = json::parse(m.substr(13));
    for (const auto& s : j["scans"]) {
      const int64_t seq = s["seq"].get<int64_t>();
      ASSERT_GT(seq, last);
      last = seq;
      EXPECT_EQ(s["flags"].get<int64_t>(), seq % 3);
      EXPECT_EQ(s["x"].get<double>(), seq * 10.0);
      EXPECT_EQ(s["rz"].get<double>(), seq * 10.0 + 8);
      ++scans;
    }
    ++messages;
  }
  stop = true;
  producer.join();
  srv.stop();
  EXPECT_EQ(scans % kPerBatch, 0);
  EXPECT_GE(scans, 200 * kPerBatch);
}

}  // namespace
