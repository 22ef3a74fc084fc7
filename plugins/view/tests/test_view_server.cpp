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
#include <cmath>
#include <thread>

#include "model/src/robot.hpp"
#include "model/src/robot_abi.hpp"
#include "plugins/view/encode.hpp"
#include "plugins/view/feed.hpp"
#include "plugins/view/server.hpp"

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

// An arm other than the paper's, drawn through its joints: the planar
// two-link arm of pipeline_configs/robots (its URDF: the shoulder 0.10 m
// up the bench's z, the elbow 0.60 m along the upper link's x, the tool
// mount 0.45 m along the forearm's, the EECP 0.05 m past it; both joints
// about z). Its undeflected origins by hand, the deflections given.
TEST(ViewArm, AnyArmIsDrawnThroughItsJointsWhereItsUrdfPutsThem) {
  const sf::RobotAbi abi(
      sf::load_robot_model(std::string(STRAINFLOW_SOURCE_DIR) + "/pipeline_configs/robots/planar_two_link.yaml"));
  sf::view::Layout l;
  l.shape = std::make_shared<sf::view::ArmShape>(sf::view::ArmShape::of(abi.robot()));
  l.frame = "bench";
  l.z_up = true;
  const char* names[] = {"x",
                         "y",
                         "z",
                         "dx",
                         "dy",
                         "dz",
                         "rx",
                         "ry",
                         "rz",
                         "p_shoulder_x",
                         "p_shoulder_y",
                         "p_shoulder_z",
                         "p_elbow_x",
                         "p_elbow_y",
                         "p_elbow_z",
                         "p_tool_mount_x",
                         "p_tool_mount_y",
                         "p_tool_mount_z",
                         "shoulder",
                         "elbow"};
  for (int c = 0; c < 20; ++c) {
    l.names.push_back(names[c]);
    l.cols.push_back(c);
    if (c < 9) l.eecp.push_back(c);
    if (c >= 9 && c < 18) l.chain.push_back(c);
  }
  l.joints = {18, 19};
  const double q1 = 0.4, q2 = -0.7, c1 = std::cos(q1), s1 = std::sin(q1), c12 = std::cos(q1 + q2),
               s12 = std::sin(q1 + q2);
  // Undeflected, by hand: bench origin, shoulder, elbow, tool mount, EECP.
  const double at[5][3] = {{0, 0, 0},
                           {0, 0, 0.10},
                           {0.60 * c1, 0.60 * s1, 0.10},
                           {0.60 * c1 + 0.45 * c12, 0.60 * s1 + 0.45 * s12, 0.10},
                           {0.60 * c1 + 0.50 * c12, 0.60 * s1 + 0.50 * s12, 0.10}};
  const double defl[5][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, -0.002}, {1e-4, 3e-4, -0.005}, {1e-4, 3.2e-4, -0.0055}};
  sf::view::Batch b;
  b.n = 1;
  b.seq = {42};
  b.t_ns = {1'000'000'000};
  b.flags = {0};
  b.v.assign(20, 0.0);
  for (int c = 0; c < 3; ++c) {
    b.v[c] = at[4][c] + defl[4][c];
    b.v[3 + c] = defl[4][c];
    for (int j = 0; j < 3; ++j) b.v[9 + 3 * j + c] = at[1 + j][c] + defl[1 + j][c];
  }
  b.v[18] = q1, b.v[19] = q2;

  const json arm = json::parse(sf::view::encode(sf::view::kArm, l, b, {}, 1));
  EXPECT_EQ(arm["frame"], "bench");
  EXPECT_EQ(arm["up"], "z");
  const auto& links = arm["links"];
  ASSERT_EQ(links.size(), 4u);
  const char* link_names[] = {"bench", "upper", "fore", "tool"};
  const bool flexible[] = {false, true, true, false};
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE(link_names[k]);
    EXPECT_EQ(links[k]["name"], link_names[k]);
    EXPECT_EQ(links[k]["flexible"].get<bool>(), flexible[k]);
    const auto& pts = links[k]["points"];
    ASSERT_EQ(pts.size(), flexible[k] ? 17u : 2u);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(pts.front()[c].get<double>(), at[k][c], 1e-12);
      EXPECT_NEAR(pts.front()[3 + c].get<double>(), defl[k][c], 1e-12);
      EXPECT_NEAR(pts.back()[c].get<double>(), at[k + 1][c], 1e-12);
      EXPECT_NEAR(pts.back()[3 + c].get<double>(), defl[k + 1][c], 1e-12);
    }
    if (flexible[k]) {
      // Half way: the chord's midpoint, and (3/4 - 1/8) / 2 = 5/16 of the
      // way from one end's deflection to the other's (a cantilever).
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(pts[8][c].get<double>(), (at[k][c] + at[k + 1][c]) / 2, 1e-12);
        EXPECT_NEAR(pts[8][3 + c].get<double>(), defl[k][c] + 5.0 / 16 * (defl[k + 1][c] - defl[k][c]), 1e-12);
      }
    }
  }
  // The Foxglove scene: one polyline through all, the joints between
  // links and the EECP as spheres, magnified 10 times; world is the
  // bench's frame (both z up).
  const json scene = json::parse(sf::view::encode(sf::view::kScene, l, b, {}, 10));
  const auto& ent = scene["entities"][0];
  EXPECT_EQ(ent["frame_id"], "bench");
  ASSERT_EQ(ent["lines"][1]["points"].size(), 2u + 16 + 16 + 1);
  ASSERT_EQ(ent["spheres"].size(), 4u);
  EXPECT_NEAR(ent["spheres"][3]["pose"]["position"]["z"].get<double>(), 0.10 + 10 * defl[4][2], 1e-12);
  const json tf = json::parse(sf::view::encode(sf::view::kFrame, l, b, {}, 1));
  EXPECT_EQ(tf["child_frame_id"], "bench");
  EXPECT_EQ(tf["rotation"]["w"].get<double>(), 1.0);
  // Not every joint visible: no arm to draw, and no /arm channel.
  l.joints.pop_back();
  EXPECT_EQ(sf::view::arm_geometry(l, b.v.data()).links.size(), 0u);
  for (auto c : sf::view::available_channels(l)) EXPECT_NE(c, sf::view::kArm);
}

}  // namespace
