// SPDX-License-Identifier: Apache-2.0
#include "mcap_records.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <memory>

namespace sf::mcap {

void put8(std::string& b, uint8_t v) { b.push_back(static_cast<char>(v)); }
void put16(std::string& b, uint16_t v) {
  for (int i = 0; i < 2; ++i) b.push_back(static_cast<char>(v >> (8 * i)));
}
void put32(std::string& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<char>(v >> (8 * i)));
}
void put64(std::string& b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<char>(v >> (8 * i)));
}
void put_str(std::string& b, const std::string& s) {
  put32(b, static_cast<uint32_t>(s.size()));
  b += s;
}
void put_map(std::string& b, const StringMap& m) {
  std::string body;
  for (const auto& [k, v] : m) {
    put_str(body, k);
    put_str(body, v);
  }
  put32(b, static_cast<uint32_t>(body.size()));
  b += body;
}
std::string record(uint8_t op, const std::string& body) {
  std::string r;
  r.reserve(9 + body.size());
  put8(r, op);
  put64(r, body.size());
  r += body;
  return r;
}

// Whether `s` is well-formed UTF-8 (RFC 3629: no overlong forms, no
// surrogates, nothing past U+10FFFF), as the MCAP spec's strings must be.
bool valid_utf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  for (size_t i = 0; i < n;) {
    const unsigned c = p[i];
    size_t len;
    unsigned lo = 0x80, hi = 0xBF;  // the second byte's range
    if (c < 0x80)
      len = 1;
    else if (c >= 0xC2 && c <= 0xDF)
      len = 2;
    else if (c >= 0xE0 && c <= 0xEF)
      len = 3, lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
    else if (c >= 0xF0 && c <= 0xF4)
      len = 4, lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
    else
      return false;
    if (n - i < len) return false;
    for (size_t k = 1; k < len; ++k) {
      const unsigned b = p[i + k];
      if (k == 1 ? (b < lo || b > hi) : (b < 0x80 || b > 0xBF)) return false;
    }
    i += len;
  }
  return true;
}

size_t compress(const std::string& how, const std::string& in, std::string& out) {
  // `out` only grows: a buffer kept from chunk to chunk is filled once.
  const size_t bound = how == "zstd" ? ZSTD_compressBound(in.size()) : LZ4F_compressFrameBound(in.size(), nullptr);
  if (out.size() < bound) out.resize(bound);
  if (how == "zstd") {
    const size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3);
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
    return n;
  }
  const size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), nullptr);
  if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
  return n;
}

// "" on success, else why.
std::string decompress(const std::string& how, const std::string& in, uint64_t size, std::string& out) {
  if (how.empty()) {
    if (in.size() != size)
      return "uncompressed chunk of " + std::to_string(in.size()) + " bytes, header says " + std::to_string(size);
    out = in;
    return "";
  }
  out.resize(size);
  if (how == "zstd") {
    const size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n)) return std::string("zstd: ") + ZSTD_getErrorName(n);
    if (n != size)
      return "zstd chunk decompressed to " + std::to_string(n) + " bytes, header says " + std::to_string(size);
    return "";
  }
  if (how == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) return "lz4: no context";
    std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> guard(ctx, LZ4F_freeDecompressionContext);
    size_t src_at = 0, dst_at = 0;
    while (src_at < in.size()) {
      size_t src_n = in.size() - src_at, dst_n = out.size() - dst_at;
      const size_t r = LZ4F_decompress(ctx, out.data() + dst_at, &dst_n, in.data() + src_at, &src_n, nullptr);
      if (LZ4F_isError(r)) return std::string("lz4: ") + LZ4F_getErrorName(r);
      src_at += src_n;
      dst_at += dst_n;
      if (r == 0) break;
      if (src_n == 0 && dst_n == 0) return "lz4: frame does not fit the chunk's size";
    }
    if (dst_at != size)
      return "lz4 chunk decompressed to " + std::to_string(dst_at) + " bytes, header says " + std::to_string(size);
    return "";
  }
  return "unknown compression '" + how + "'";
}

}  // namespace sf::mcap
