// JSON pieces the host's --stats-json and the plugins that write JSON (the
// view and mcap sinks, the MCAP scan format) share.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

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

}  // namespace sf
