// SPDX-License-Identifier: Apache-2.0
// MCAP's record encoding, shared by the writer (mcap_writer.cpp) and the
// reader (mcap_reader.cpp): little-endian fields, length-prefixed strings
// and maps, bounds-checked reads, chunk compression.
#pragma once

#include <strainflow/mcap.hpp>

#include <cstdint>
#include <string>
#include <utility>

namespace sf::mcap {

// A reader refuses chunks that claim more (the writer's chunk_kib limit).
constexpr uint64_t kMaxChunk = uint64_t{256} << 20;

void put8(std::string& b, uint8_t v);
void put16(std::string& b, uint16_t v);
void put32(std::string& b, uint32_t v);
void put64(std::string& b, uint64_t v);
void put_str(std::string& b, const std::string& s);
void put_map(std::string& b, const StringMap& m);
// A record: opcode, body length, body.
std::string record(uint8_t op, const std::string& body);
bool valid_utf8(const std::string& s);
// `in` compressed as `how` ("zstd" or "lz4") into the front of `out`
// (grown to the bound if smaller, never shrunk); returns its length.
size_t compress(const std::string& how, const std::string& in, std::string& out);
// `in` decompressed into `out`, which must come to `size` bytes: "" or why not.
std::string decompress(const std::string& how, const std::string& in, uint64_t size, std::string& out);

// Bounds-checked reads from a record's body.
struct In {
  const std::string& b;
  size_t at = 0;
  bool ok = true;
  bool utf8 = true;  // every str() so far was UTF-8
  uint64_t u(int bytes) {
    if (b.size() - at < static_cast<size_t>(bytes) || at > b.size()) {
      ok = false;
      return 0;
    }
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
    at += static_cast<size_t>(bytes);
    return v;
  }
  std::string bytes(uint64_t n) {
    if (!ok || n > b.size() - at) {
      ok = false;
      return {};
    }
    std::string s = b.substr(at, n);
    at += n;
    return s;
  }
  std::string str() {
    std::string s = bytes(u(4));
    utf8 = utf8 && valid_utf8(s);
    return s;
  }
  StringMap map() {
    const uint64_t len = u(4);
    StringMap m;
    if (!ok || len > b.size() - at) {
      ok = false;
      return m;
    }
    const size_t end = at + len;
    while (ok && at < end) {
      std::string k = str();
      std::string v = str();
      m.emplace_back(std::move(k), std::move(v));
    }
    if (at != end) ok = false;
    return m;
  }
};

}  // namespace sf::mcap
