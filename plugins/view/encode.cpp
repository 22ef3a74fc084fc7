// SPDX-License-Identifier: Apache-2.0
#include "encode.hpp"

#include <strainflow/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>

namespace sf::view {

const ChannelInfo kChannelInfo[kChannels] = {
    {"/eecp", "strainflow.EecpState"},  {"/tips", "strainflow.LinkTips"},   {"/joints", "strainflow.Joints"},
    {"/strains", "strainflow.Strains"}, {"/arm", "strainflow.ArmGeometry"}, {"/scene", "foxglove.SceneUpdate"},
    {"/tf", "foxglove.FrameTransform"}, {"/stats", "strainflow.NodeStats"},
};

namespace {

using P6 = ArmPoint;
constexpr const char* kFrameWorld = "world";

void append_int(std::string& out, uint64_t v) {
  char b[24];
  const int n = std::snprintf(b, sizeof b, "%llu", static_cast<unsigned long long>(v));
  out.append(b, static_cast<size_t>(n));
}

void append_string(std::string& out, const std::string& s) { sf::append_json_string(out, s); }

void append_time(std::string& out, int64_t epoch_ns) {
  if (epoch_ns < 0) epoch_ns = 0;
  out += "{\"sec\":";
  append_int(out, static_cast<uint64_t>(epoch_ns / 1'000'000'000));
  out += ",\"nsec\":";
  append_int(out, static_cast<uint64_t>(epoch_ns % 1'000'000'000));
  out += '}';
}

// The fields a data channel carries, as positions into the row.
const std::vector<int>& fields_of(Channel c, const Layout& l) {
  static const std::vector<int> none;
  switch (c) {
    case kEecp:
      return l.eecp;
    case kTips:
      return l.tips;
    case kJoints:
      return l.joints;
    case kStrains:
      return l.strains;
    default:
      return none;
  }
}

// Strains travel in microstrain, everything else in SI.
double wire_scale(Channel c) { return c == kStrains ? 1e6 : 1.0; }
std::string unit_of(Channel c, const Layout& l, int field) {
  const std::string& name = l.names[field];
  if (c == kStrains) return "microstrain";
  if (c == kJoints) {
    for (size_t k = 0; k < l.joints.size(); ++k)
      if (l.joints[k] == field && k < l.joint_units.size()) return l.joint_units[k];
    return "rad";
  }
  if (c == kTips) {  // <prefix>_u, _v, _w in m; _tx, _ty, _tz in rad
    const size_t us = name.rfind('_');
    return us != std::string::npos && name.compare(us, 2, "_t") == 0 ? "rad" : "m";
  }
  if (c == kEecp) return name[0] == 'r' ? "rad (rotation vector)" : "m";
  return "";
}

void append_fields(std::string& out, Channel c, const Layout& l, const Batch& b, uint32_t k) {
  out += "\"seq\":";
  append_int(out, b.seq[k]);
  out += ",\"t\":";
  append_number(out, static_cast<double>(b.t_ns[k]) * 1e-9);
  out += ",\"flags\":";
  append_int(out, b.flags[k]);
  const double* row = &b.v[static_cast<size_t>(k) * l.width()];
  const double scale = wire_scale(c);
  for (int f : fields_of(c, l)) {
    out += ',';
    append_string(out, l.names[f]);
    out += ':';
    append_number(out, row[f] * scale);
  }
}

void append_points(std::string& out, const std::vector<P6>& pts) {
  out += '[';
  for (size_t i = 0; i < pts.size(); ++i) {
    if (i) out += ',';
    out += '[';
    for (int c = 0; c < 6; ++c) {
      if (c) out += ',';
      append_number(out, pts[i][c]);
    }
    out += ']';
  }
  out += ']';
}

void append_vec3(std::string& out, const double* p) {
  out += "{\"x\":";
  append_number(out, p[0]);
  out += ",\"y\":";
  append_number(out, p[1]);
  out += ",\"z\":";
  append_number(out, p[2]);
  out += '}';
}

constexpr const char* kIdentityPose =
    "{\"position\":{\"x\":0,\"y\":0,\"z\":0},\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}";

void append_color(std::string& out, double r, double g, double b, double a) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "{\"r\":%.3g,\"g\":%.3g,\"b\":%.3g,\"a\":%.3g}", r, g, b, a);
  out += buf;
}

// A foxglove.LinePrimitive (LINE_STRIP) through the points, deflections
// magnified by `k`.
void append_line(std::string& out, const std::vector<P6>& pts, double k, double thickness, double r, double g, double b,
                 double a) {
  out += "{\"type\":0,\"pose\":";
  out += kIdentityPose;
  out += ",\"thickness\":";
  append_number(out, thickness);
  out += ",\"scale_invariant\":false,\"points\":[";
  for (size_t i = 0; i < pts.size(); ++i) {
    if (i) out += ',';
    const double p[3] = {pts[i][0] + k * pts[i][3], pts[i][1] + k * pts[i][4], pts[i][2] + k * pts[i][5]};
    append_vec3(out, p);
  }
  out += "],\"color\":";
  append_color(out, r, g, b, a);
  out += ",\"colors\":[],\"indices\":[]}";
}

void append_sphere(std::string& out, const P6& p, double k, double size, double r, double g, double b) {
  const double c[3] = {p[0] + k * p[3], p[1] + k * p[4], p[2] + k * p[5]};
  out += "{\"pose\":{\"position\":";
  append_vec3(out, c);
  out += ",\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}},\"size\":";
  const double s[3] = {size, size, size};
  append_vec3(out, s);
  out += ",\"color\":";
  append_color(out, r, g, b, 1);
  out += '}';
}

}  // namespace

void append_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char b[32];
  const int n = std::snprintf(b, sizeof b, "%.17g", v);
  out.append(b, static_cast<size_t>(n));
}

std::vector<Channel> available_channels(const Layout& l) {
  std::vector<Channel> out;
  if (!l.eecp.empty()) out.push_back(kEecp);
  if (!l.tips.empty()) out.push_back(kTips);
  if (!l.joints.empty()) out.push_back(kJoints);
  if (!l.strains.empty()) out.push_back(kStrains);
  if (draws_arm(l)) {
    out.push_back(kArm);
    out.push_back(kScene);
    out.push_back(kFrame);
  }
  out.push_back(kStats);
  return out;
}

std::string schema_for(Channel c, const Layout& l) {
  std::string s;
  switch (c) {
    case kEecp:
    case kTips:
    case kJoints:
    case kStrains: {
      std::string fields =
          "\"seq\":{\"type\":\"integer\",\"description\":\"scan sequence number\"},"
          "\"t\":{\"type\":\"number\",\"description\":\"acquisition time, s (CLOCK_MONOTONIC)\"},"
          "\"flags\":{\"type\":\"integer\",\"description\":\"quality flags (OR over the path)\"}";
      for (int f : fields_of(c, l)) {
        fields += ',';
        append_string(fields, l.names[f]);
        fields += ":{\"type\":[\"number\",\"null\"],\"description\":";
        append_string(fields, unit_of(c, l, f));
        fields += '}';
      }
      s = "{\"type\":\"object\",\"description\":\"the newest scan of the batch at the top level, every kept scan in "
          "scans\",\"properties\":{" +
          fields +
          ",\"timestamp\":{\"type\":\"object\",\"properties\":{\"sec\":{\"type\":\"integer\"},\"nsec\":{\"type\":"
          "\"integer\"}}},\"scans\":{\"type\":\"array\",\"items\":{\"type\":\"object\",\"properties\":{" +
          fields + "}}}}}";
      return s;
    }
    case kArm:
      return "{\"type\":\"object\",\"description\":\"the arm, m, in frame (up: its vertical axis): one polyline per "
             "link, base to EECP, of points [x0,y0,z0,dx,dy,dz], the undeflected point and its deflection\","
             "\"properties\":{\"seq\":{\"type\":\"integer\"},\"t\":{\"type\":\"number\"},\"frame\":{\"type\":"
             "\"string\"},\"up\":{\"type\":\"string\",\"enum\":[\"y\",\"z\"]},\"links\":{\"type\":\"array\",\"items\":{"
             "\"type\":\"object\",\"properties\":{\"name\":{\"type\":\"string\"},\"flexible\":{\"type\":\"boolean\"},"
             "\"points\":{\"type\":\"array\"}}}}}}";
    case kScene:
      return R"({"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array","items":{"type":"object","properties":{"timestamp":{"$ref":"#/$defs/time"},"type":{"type":"integer"},"id":{"type":"string"}}}},"entities":{"type":"array","items":{"type":"object","properties":{"timestamp":{"$ref":"#/$defs/time"},"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"$ref":"#/$defs/duration"},"frame_locked":{"type":"boolean"},"metadata":{"type":"array"},"arrows":{"type":"array"},"cubes":{"type":"array"},"spheres":{"type":"array","items":{"type":"object","properties":{"pose":{"$ref":"#/$defs/pose"},"size":{"$ref":"#/$defs/vector3"},"color":{"$ref":"#/$defs/color"}}}},"cylinders":{"type":"array"},"lines":{"type":"array","items":{"type":"object","properties":{"type":{"type":"integer"},"pose":{"$ref":"#/$defs/pose"},"thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},"points":{"type":"array","items":{"$ref":"#/$defs/vector3"}},"color":{"$ref":"#/$defs/color"},"colors":{"type":"array"},"indices":{"type":"array"}}}},"triangles":{"type":"array"},"texts":{"type":"array"},"models":{"type":"array"}}}}},"$defs":{"time":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"duration":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"vector3":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"quaternion":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}},"pose":{"type":"object","properties":{"position":{"$ref":"#/$defs/vector3"},"orientation":{"$ref":"#/$defs/quaternion"}}},"color":{"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}}}})";
    case kFrame:
      return R"({"title":"foxglove.FrameTransform","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}})";
    case kStats:
      return "{\"type\":\"object\",\"description\":\"the run's per-node statistics, as the summary table\","
             "\"properties\":{\"state\":{\"type\":\"string\"},\"elapsed_s\":{\"type\":\"number\"},\"nodes\":{\"type\":"
             "\"array\"},\"view\":{\"type\":\"object\"}}}";
    default:
      return "{}";
  }
}

std::string encode(Channel c, const Layout& l, const Batch& b, const Clock& clk, double scene_scale) {
  std::string out;
  if (b.n == 0) return out;
  const uint32_t last = b.n - 1;
  const int64_t stamp = b.t_ns[last] + clk.mono_to_epoch_ns;
  const double* row = &b.v[static_cast<size_t>(last) * l.width()];
  switch (c) {
    case kEecp:
    case kTips:
    case kJoints:
    case kStrains: {
      out.reserve(64 + (b.n + 1) * (48 + 28 * fields_of(c, l).size()));
      out += '{';
      append_fields(out, c, l, b, last);
      out += ",\"timestamp\":";
      append_time(out, stamp);
      out += ",\"scans\":[";
      for (uint32_t k = 0; k < b.n; ++k) {
        if (k) out += ',';
        out += '{';
        append_fields(out, c, l, b, k);
        out += '}';
      }
      out += "]}";
      return out;
    }
    case kArm: {
      const ArmGeometry g = arm_geometry(l, row);
      out += "{\"seq\":";
      append_int(out, b.seq[last]);
      out += ",\"t\":";
      append_number(out, static_cast<double>(b.t_ns[last]) * 1e-9);
      out += ",\"timestamp\":";
      append_time(out, stamp);
      out += ",\"frame\":";
      append_string(out, l.frame);
      out += l.z_up ? ",\"up\":\"z\"" : ",\"up\":\"y\"";
      out += ",\"links\":[";
      for (size_t k = 0; k < g.links.size(); ++k) {
        if (k) out += ',';
        out += "{\"name\":";
        append_string(out, g.links[k].name);
        out += g.links[k].flexible ? ",\"flexible\":true" : ",\"flexible\":false";
        out += ",\"points\":";
        append_points(out, g.links[k].points);
        out += '}';
      }
      out += "]}";
      return out;
    }
    case kScene: {
      const ArmGeometry g = arm_geometry(l, row);
      const std::vector<P6> arm = whole_arm(g);
      out += "{\"deletions\":[],\"entities\":[{\"timestamp\":";
      append_time(out, stamp);
      out += ",\"frame_id\":";
      append_string(out, l.frame);
      out +=
          ",\"id\":\"arm\",\"lifetime\":{\"sec\":0,\"nsec\":0},\"frame_locked\":false,\"metadata\":[{\"key\":"
          "\"deflection_scale\",\"value\":\"";
      append_number(out, scene_scale);
      out += "\"}],\"arrows\":[],\"cubes\":[],\"cylinders\":[],\"triangles\":[],\"texts\":[],\"models\":[],";
      out += "\"lines\":[";
      append_line(out, arm, 0.0, 0.01, 0.6, 0.6, 0.6, 0.5);  // the undeflected arm, a ghost
      out += ',';
      append_line(out, arm, scene_scale, 0.03, 0.15, 0.45, 0.9, 1.0);  // the deflected arm
      out += "],\"spheres\":[";
      for (size_t k = 1; k < g.links.size(); ++k) {  // the joints between links
        append_sphere(out, g.links[k].points.front(), scene_scale, 0.08, 0.2, 0.2, 0.2);
        out += ',';
      }
      if (!arm.empty()) append_sphere(out, arm.back(), scene_scale, 0.1, 0.9, 0.2, 0.1);  // the EECP
      out += "]}]}";
      return out;
    }
    case kFrame: {
      // Foxglove's world has z up: a base link with y up (the paper's G) is
      // the world turned +90 degrees about x; one with z up is the world.
      const double turn = l.z_up ? 0.0 : std::sqrt(0.5);
      out += "{\"timestamp\":";
      append_time(out, stamp);
      out += ",\"parent_frame_id\":\"";
      out += kFrameWorld;
      out += "\",\"child_frame_id\":";
      append_string(out, l.frame);
      out += ",\"translation\":{\"x\":0,\"y\":0,\"z\":0},\"rotation\":{\"x\":";
      append_number(out, turn);
      out += ",\"y\":0,\"z\":0,\"w\":";
      append_number(out, l.z_up ? 1.0 : turn);
      out += "}}";
      return out;
    }
    default:
      return out;
  }
}

std::array<uint8_t, 13> message_header(uint32_t subscription, uint64_t t_ns) {
  std::array<uint8_t, 13> h{};
  h[0] = 0x01;
  for (int i = 0; i < 4; ++i) h[1 + i] = static_cast<uint8_t>(subscription >> (8 * i));
  for (int i = 0; i < 8; ++i) h[5 + i] = static_cast<uint8_t>(t_ns >> (8 * i));
  return h;
}

namespace {
const char* state_name(sf_run_state s) { return s == SF_RUN_ACTIVE ? "active" : s == SF_RUN_ENDED ? "ended" : "idle"; }
}  // namespace

std::string stats_json(const sf_run_stats& run, const std::vector<sf_node_stats>& nodes, const ViewCounters& v,
                       const Clock& clk, int64_t now_mono_ns) {
  std::string o = "{\"timestamp\":";
  append_time(o, now_mono_ns + clk.mono_to_epoch_ns);
  o += ",\"state\":\"";
  o += state_name(run.state);
  o += "\",\"elapsed_s\":";
  append_number(o, run.elapsed_s);
  o += ",\"nodes\":";
  append_node_stats_json(o, nodes.data(), nodes.size());
  o += ",\"view\":{\"clients\":";
  append_int(o, v.clients);
  o += ",\"messages_sent\":";
  append_int(o, v.messages_sent);
  o += ",\"messages_dropped\":";
  append_int(o, v.messages_dropped);
  o += ",\"batches_lost\":";
  append_int(o, v.batches_lost);
  o += "}}";
  return o;
}

namespace {

std::string label_value(const char* s) {
  std::string o;
  for (const char* p = s ? s : ""; *p; ++p) {
    if (*p == '\\')
      o += "\\\\";
    else if (*p == '"')
      o += "\\\"";
    else if (*p == '\n')
      o += "\\n";
    else
      o += *p;
  }
  return o;
}

void family(std::string& o, const char* name, const char* type, const char* help) {
  o += "# HELP ";
  o += name;
  o += ' ';
  o += help;
  o += "\n# TYPE ";
  o += name;
  o += ' ';
  o += type;
  o += '\n';
}

void sample(std::string& o, const std::string& name, const std::string& labels, double value, bool integer) {
  o += name;
  if (!labels.empty()) o += "{" + labels + "}";
  o += ' ';
  if (integer)
    append_int(o, static_cast<uint64_t>(value));
  else
    append_number(o, value);
  o += '\n';
}

}  // namespace

std::string metrics_text(const sf_run_stats& run, const std::vector<sf_node_stats>& nodes, const ViewCounters& v) {
  std::string o;
  std::vector<std::string> labels;
  for (const auto& n : nodes)
    labels.push_back("node=\"" + label_value(n.name) + "\",plugin=\"" + label_value(n.plugin) + "\"");
  struct Counter {
    const char* name;
    const char* type;
    const char* help;
    uint64_t sf_node_stats::*field;
    const char* extra;  // more labels
  };
  const Counter counters[] = {
      {"strainflow_scans_in_total", "counter", "Scans a node has taken from its input edge.", &sf_node_stats::scans_in,
       ""},
      {"strainflow_scans_out_total", "counter", "Scans a node has passed on (the driver: acquired).",
       &sf_node_stats::scans_out, ""},
      {"strainflow_dropped_scans_total", "counter",
       "Scans evicted from a node's full input edge (policy drop), by reason.", &sf_node_stats::dropped_scans,
       ",reason=\"queue_full\""},
      {"strainflow_dropped_blocks_total", "counter", "Blocks evicted from a node's full input edge, by reason.",
       &sf_node_stats::dropped_blocks, ",reason=\"queue_full\""},
      {"strainflow_gap_scans_total", "counter", "Scans the board lost before the pipeline, as a sink counted them.",
       &sf_node_stats::gap_scans, ""},
      {"strainflow_missing_scans_total", "counter", "Scans a sink did not see because an edge upstream dropped them.",
       &sf_node_stats::drop_seen, ",reason=\"dropped_upstream\""},
      {"strainflow_disorder_scans_total", "counter", "Scans whose sequence number went backwards at a sink.",
       &sf_node_stats::disorder, ""},
      {"strainflow_queue_depth_blocks", "gauge", "Blocks waiting on a node's input edge now.",
       &sf_node_stats::queue_depth, ""},
      {"strainflow_queue_capacity_blocks", "gauge", "Capacity of a node's input edge, blocks.",
       &sf_node_stats::queue_capacity, ""},
      {"strainflow_queue_high_water_blocks", "gauge", "Most blocks ever waiting on a node's input edge.",
       &sf_node_stats::queue_hwm, ""},
  };
  for (const auto& c : counters) {
    family(o, c.name, c.type, c.help);
    for (size_t i = 0; i < nodes.size(); ++i) {
      const bool sink_only =
          std::strstr(c.name, "gap_") || std::strstr(c.name, "missing_") || std::strstr(c.name, "disorder_");
      if (sink_only && std::strcmp(nodes[i].kind ? nodes[i].kind : "", "sink") != 0) continue;
      sample(o, c.name, labels[i] + c.extra, static_cast<double>(nodes[i].*c.field), true);
    }
  }
  family(o, "strainflow_busy_seconds_total", "counter", "Time a node spent in its plugin.");
  for (size_t i = 0; i < nodes.size(); ++i)
    sample(o, "strainflow_busy_seconds_total", labels[i], static_cast<double>(nodes[i].busy_ns) * 1e-9, false);
  family(o, "strainflow_busy_ratio", "gauge", "Fraction of the run a node spent in its plugin.");
  for (size_t i = 0; i < nodes.size(); ++i)
    sample(o, "strainflow_busy_ratio", labels[i], nodes[i].busy_fraction, false);
  family(o, "strainflow_latency_seconds", "histogram",
         "From acquisition to done at a node, the oldest scan of each block.");
  for (size_t i = 0; i < nodes.size(); ++i) {
    const sf_node_stats& n = nodes[i];
    for (int k = 0; k < SF_LAT_BUCKETS; ++k) {
      char le[40];
      // lat_below[k] counts latencies < 2^(10+k) ns, that is <= 2^(10+k) - 1 ns.
      std::snprintf(le, sizeof le, "%.9g", static_cast<double>((uint64_t{1} << (10 + k)) - 1) * 1e-9);
      sample(o, "strainflow_latency_seconds_bucket", labels[i] + ",le=\"" + le + "\"",
             static_cast<double>(n.lat_below[k]), true);
    }
    sample(o, "strainflow_latency_seconds_bucket", labels[i] + ",le=\"+Inf\"", static_cast<double>(n.lat_count), true);
    sample(o, "strainflow_latency_seconds_sum", labels[i], static_cast<double>(n.lat_sum_ns) * 1e-9, false);
    sample(o, "strainflow_latency_seconds_count", labels[i], static_cast<double>(n.lat_count), true);
  }
  family(o, "strainflow_run_elapsed_seconds", "gauge", "Time since the run started (frozen at its end).");
  sample(o, "strainflow_run_elapsed_seconds", "", run.elapsed_s, false);
  family(o, "strainflow_run_state", "gauge", "0 not started, 1 running, 2 ended (the counters are final).");
  sample(o, "strainflow_run_state", "", static_cast<double>(run.state), true);
  family(o, "strainflow_view_clients", "gauge", "WebSocket clients connected to the view now.");
  sample(o, "strainflow_view_clients", "", static_cast<double>(v.clients), true);
  family(o, "strainflow_view_connections_total", "counter", "WebSocket clients accepted since start.");
  sample(o, "strainflow_view_connections_total", "", static_cast<double>(v.clients_total), true);
  family(o, "strainflow_view_messages_sent_total", "counter", "Messages the view wrote to its clients.");
  sample(o, "strainflow_view_messages_sent_total", "", static_cast<double>(v.messages_sent), true);
  family(o, "strainflow_view_messages_dropped_total", "counter",
         "Messages dropped from slow clients' send queues (the oldest first), by reason.");
  sample(o, "strainflow_view_messages_dropped_total", "reason=\"client_slow\"", static_cast<double>(v.messages_dropped),
         true);
  family(o, "strainflow_view_batches_lost_total", "counter",
         "Batches of scans the view sink could not hand to its server.");
  sample(o, "strainflow_view_batches_lost_total", "", static_cast<double>(v.batches_lost), true);
  family(o, "strainflow_view_refused_total", "counter", "Connections and frames the view refused.");
  sample(o, "strainflow_view_refused_total", "", static_cast<double>(v.refused), true);
  family(o, "strainflow_view_open_connections", "gauge", "TCP connections open to the view now (HTTP and WebSocket).");
  sample(o, "strainflow_view_open_connections", "", static_cast<double>(v.connections_open), true);
  family(o, "strainflow_view_accept_waits_total", "counter",
         "Times the view paused accepting connections because the process had no descriptor left.");
  sample(o, "strainflow_view_accept_waits_total", "", static_cast<double>(v.accept_waits), true);
  return o;
}

}  // namespace sf::view
