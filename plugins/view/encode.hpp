// SPDX-License-Identifier: Apache-2.0
// The view's messages: every channel's JSON payload and JSON schema, the
// arm's geometry (shared by the page's /arm channel and Foxglove's
// SceneUpdate), the Foxglove binary frame header, and the Prometheus text.
// Pure functions of their inputs: no sockets, no threads.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/estimation/kinematics.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "feed.hpp"

namespace sf::view {

// The channels the server advertises; ids are index + 1.
enum Channel { kEecp, kTips, kJoints, kStrains, kArm, kScene, kFrame, kStats, kChannels };
struct ChannelInfo {
  const char* topic;
  const char* schema_name;
};
extern const ChannelInfo kChannelInfo[kChannels];

// Which channels this layout can fill.
std::vector<Channel> available_channels(const Layout& l);
// The channel's JSON schema (as the advertise message carries it).
std::string schema_for(Channel c, const Layout& l);

// Nanoseconds to add to CLOCK_MONOTONIC to get the Unix epoch (measured
// once at start), for message timestamps.
struct Clock {
  int64_t mono_to_epoch_ns = 0;
};

// A batch's payload on one data channel (kEecp .. kFrame). Empty when the
// batch has no scans. `scene_scale` magnifies deflections in the scene.
std::string encode(Channel c, const Layout& l, const Batch& b, const Clock& clk, double scene_scale);

// The arm as the view draws it: its chain (the
// joints' undeflected origins at the scan's joint values), and for each
// joint and then the EECP, the link that ends there (its parent) and
// whether that link is flexible.
struct ArmShape {
  sf::est::KinChain chain;
  std::vector<std::string> link;
  std::vector<char> flexible;
  static ArmShape of(const sf_robot& r);
};

// The arm as polylines, one per link from the base to the EECP: each
// point its undeflected position and its deflection (x0 y0 z0 dx dy dz),
// in the layout's frame. From one row (one scan) of the batch.
struct ArmLink {
  std::string name;
  bool flexible = false;
  std::vector<std::array<double, 6>> points;  // x0 y0 z0 dx dy dz
};
struct ArmGeometry {
  std::vector<ArmLink> links;
};
using ArmPoint = std::array<double, 6>;
// Whether the layout has what drawing its arm needs (else no /arm, /scene).
bool draws_arm(const Layout& l);
ArmGeometry arm_geometry(const Layout& l, const double* row);
// Every link's points in turn, each after the first without the joint it shares.
std::vector<ArmPoint> whole_arm(const ArmGeometry& g);
inline constexpr int kLinkSegments = 16;  // a flexible link's polyline: 17 points

// Foxglove "Message Data" frame header: opcode 1, subscription id, ns.
std::array<uint8_t, 13> message_header(uint32_t subscription, uint64_t t_ns);

// JSON number (null for NaN or infinity, which JSON cannot carry).
void append_number(std::string& out, double v);

// What the view adds to the run's statistics.
struct ViewCounters {
  uint64_t clients = 0;
  uint64_t clients_total = 0;     // connections accepted since start
  uint64_t messages_sent = 0;     // frames written to clients
  uint64_t messages_dropped = 0;  // oldest messages dropped from slow clients' queues
  uint64_t batches_lost = 0;      // batches the sink could not hand over (server behind)
  uint64_t refused = 0;           // connections refused (too many, bad request, bad frames)
  uint64_t connections_open = 0;  // TCP connections open now (HTTP and WebSocket)
  uint64_t accept_waits = 0;      // times accepting paused for want of descriptors (EMFILE)
};

// The per-node statistics as the /stats channel's JSON payload.
std::string stats_json(const sf_run_stats& run, const std::vector<sf_node_stats>& nodes, const ViewCounters& v,
                       const Clock& clk, int64_t now_mono_ns);
// The Prometheus text exposition (format 0.0.4) of the same.
std::string metrics_text(const sf_run_stats& run, const std::vector<sf_node_stats>& nodes, const ViewCounters& v);

}  // namespace sf::view
