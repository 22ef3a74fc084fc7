// SPDX-License-Identifier: Apache-2.0
// JSON pieces the host's --stats-json and the plugins that write JSON (the
// view and mcap sinks, the MCAP scan format) share.
#pragma once

#include <strainflow/abi.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

namespace sf {

inline void append_json_string(std::string& out, const std::string& s) {
  out += '"';
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      out += b;
    } else {
      out += c;
    }
  }
  out += '"';
}

// A double as JSON that reads back to the same double: shortest round-trip
// digits; -0 as "-0.0" (a JSON reader takes "-0" for the integer 0); NaN
// and the infinities, which JSON lacks, as the strings "nan", "inf", "-inf".
inline void append_json_double(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "\"nan\"";
  } else if (std::isinf(v)) {
    out += v > 0 ? "\"inf\"" : "\"-inf\"";
  } else if (v == 0 && std::signbit(v)) {
    out += "-0.0";
  } else {
    char b[32];
    out.append(b, std::to_chars(b, b + sizeof b, v).ptr);
  }
}

// The run's per-node statistics (ABI 1.4's sf_node_stats) as a JSON array
// of objects: what the view's /stats and the mcap sink's /stats carry.
inline void append_node_stats_json(std::string& out, const sf_node_stats* nodes, size_t n) {
  char b[32];
  out += '[';
  for (size_t i = 0; i < n; ++i) {
    const sf_node_stats& s = nodes[i];
    if (i) out += ',';
    out += "{\"name\":";
    append_json_string(out, s.name ? s.name : "");
    out += ",\"plugin\":";
    append_json_string(out, s.plugin ? s.plugin : "");
    out += ",\"kind\":";
    append_json_string(out, s.kind ? s.kind : "");
    const std::pair<const char*, uint64_t> ints[] = {
        {"scans_in", s.scans_in},       {"scans_out", s.scans_out},   {"dropped_scans", s.dropped_scans},
        {"gap_scans", s.gap_scans},     {"drop_seen", s.drop_seen},   {"disorder", s.disorder},
        {"queue_depth", s.queue_depth}, {"queue_hwm", s.queue_hwm},   {"queue_capacity", s.queue_capacity},
        {"lat_p50_ns", s.lat_p50_ns},   {"lat_p99_ns", s.lat_p99_ns}, {"lat_max_ns", s.lat_max_ns},
    };
    for (const auto& [k, v] : ints) {
      out += ",\"";
      out += k;
      out += "\":";
      out.append(b, std::to_chars(b, b + sizeof b, v).ptr);
    }
    out += ",\"busy_fraction\":";
    append_json_double(out, s.busy_fraction);
    out += '}';
  }
  out += ']';
}

}  // namespace sf
