// SPDX-License-Identifier: Apache-2.0
#include <strainflow/mcap.hpp>
#include <strainflow/recording.hpp>  // rec::crc32: the same CRC-32 as MCAP's

#include <lz4frame.h>
#include <zstd.h>

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>

namespace sf::mcap {

namespace {

constexpr uint64_t kMaxChunk = uint64_t{256}
                               << 20;  // a reader refuses chunks that claim more (the writer's chunk_kib limit)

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

std::string compress(const std::string& how, const std::string& in) {
  if (how.empty()) return in;
  std::string out;
  if (how == "zstd") {
    out.resize(ZSTD_compressBound(in.size()));
    const size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3);
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
    out.resize(n);
  } else {
    out.resize(LZ4F_compressFrameBound(in.size(), nullptr));
    const size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), nullptr);
    if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
    out.resize(n);
  }
  return out;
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

}  // namespace

// ---- writer ------------------------------------------------------------

Writer::Writer(const std::string& path, WriterOptions opts) : path_(path), opts_(std::move(opts)) {
  if (opts_.compression == "none") opts_.compression.clear();
  if (!opts_.compression.empty() && opts_.compression != "zstd" && opts_.compression != "lz4")
    throw std::invalid_argument("MCAP compression must be zstd, lz4 or none, found '" + opts_.compression + "'");
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw std::runtime_error("cannot create '" + path + "': " + std::strerror(errno));
  std::string head(reinterpret_cast<const char*>(kMagic), 8);
  std::string h;
  put_str(h, opts_.profile);
  put_str(h, opts_.library);
  head += record(kHeader, h);
  emit(head);
}

Writer::~Writer() {
  try {
    if (!closed_) close();
  } catch (...) {
  }
  if (f_) std::fclose(f_);
}

void Writer::check_open() const {
  if (closed_) throw std::logic_error("MCAP writer for '" + path_ + "' is closed");
}

void Writer::emit(const std::string& rec) {
  if (std::fwrite(rec.data(), 1, rec.size(), f_) != rec.size())
    throw std::runtime_error("writing '" + path_ + "': " + std::strerror(errno));
  data_crc_ = rec::crc32(rec.data(), rec.size(), data_crc_);
  pos_ += rec.size();
}

uint16_t Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  check_open();
  const uint16_t id = static_cast<uint16_t>(schemas_.size() + 1);
  std::string b;
  put16(b, id);
  put_str(b, name);
  put_str(b, encoding);
  put_str(b, data);
  const std::string r = record(kSchema, b);
  flush_chunk();  // records outside chunks go between them
  emit(r);
  schemas_.push_back(r);
  return id;
}

uint16_t Writer::add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                             const StringMap& metadata) {
  check_open();
  const uint16_t id = static_cast<uint16_t>(channels_.size() + 1);
  std::string b;
  put16(b, id);
  put16(b, schema_id);
  put_str(b, topic);
  put_str(b, message_encoding);
  put_map(b, metadata);
  const std::string r = record(kChannel, b);
  flush_chunk();
  emit(r);
  channels_.push_back(r);
  channel_counts_[id] = 0;
  return id;
}

void Writer::add_metadata(const std::string& name, const StringMap& metadata) {
  check_open();
  flush_chunk();
  std::string b;
  put_str(b, name);
  put_map(b, metadata);
  const std::string r = record(kMetadata, b);
  std::string idx;
  put64(idx, pos_);
  put64(idx, r.size());
  put_str(idx, name);
  emit(r);
  metadata_indexes_.push_back(record(kMetadataIndex, idx));
  ++metadata_count_;
}

void Writer::add_attachment(const std::string& name, const std::string& media_type, const std::string& data,
                            uint64_t log_time) {
  check_open();
  flush_chunk();
  std::string b;
  put64(b, log_time);
  put64(b, 0);  // create_time: not known
  put_str(b, name);
  put_str(b, media_type);
  put64(b, data.size());
  b += data;
  put32(b, rec::crc32(b.data(), b.size()));
  const std::string r = record(kAttachment, b);
  std::string idx;
  put64(idx, pos_);
  put64(idx, r.size());
  put64(idx, log_time);
  put64(idx, 0);
  put64(idx, data.size());
  put_str(idx, name);
  put_str(idx, media_type);
  emit(r);
  attachment_indexes_.push_back(record(kAttachmentIndex, idx));
  ++attachment_count_;
}

void Writer::write(uint16_t channel, uint32_t sequence, uint64_t log_time, uint64_t publish_time, const char* data,
                   size_t size) {
  check_open();
  if (chunk_messages_ == 0 || log_time < chunk_start_) chunk_start_ = log_time;
  if (chunk_messages_ == 0 || log_time > chunk_end_) chunk_end_ = log_time;
  chunk_index_[channel].emplace_back(log_time, chunk_.size());
  put8(chunk_, kMessage);
  put64(chunk_, 2 + 4 + 8 + 8 + size);
  put16(chunk_, channel);
  put32(chunk_, sequence);
  put64(chunk_, log_time);
  put64(chunk_, publish_time);
  chunk_.append(data, size);
  ++chunk_messages_;
  if (message_count_ == 0 || log_time < first_time_) first_time_ = log_time;
  if (message_count_ == 0 || log_time > last_time_) last_time_ = log_time;
  ++message_count_;
  ++channel_counts_[channel];
  if (chunk_.size() >= opts_.chunk_bytes) flush_chunk();
}

void Writer::flush_chunk() {
  if (chunk_.empty()) return;
  const std::string packed = compress(opts_.compression, chunk_);
  std::string b;
  put64(b, chunk_start_);
  put64(b, chunk_end_);
  put64(b, chunk_.size());
  put32(b, rec::crc32(chunk_.data(), chunk_.size()));
  put_str(b, opts_.compression);
  put64(b, packed.size());
  b += packed;
  const std::string r = record(kChunk, b);
  const uint64_t chunk_at = pos_;
  emit(r);
  std::string indexes;
  std::string offsets;
  for (const auto& [ch, entries] : chunk_index_) {
    std::string mi;
    put16(mi, ch);
    put32(mi, static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      put64(mi, t);
      put64(mi, off);
    }
    put16(offsets, ch);
    put64(offsets, chunk_at + r.size() + indexes.size());
    indexes += record(kMessageIndex, mi);
  }
  emit(indexes);
  std::string ci;
  put64(ci, chunk_start_);
  put64(ci, chunk_end_);
  put64(ci, chunk_at);
  put64(ci, r.size());
  put32(ci, static_cast<uint32_t>(offsets.size()));
  ci += offsets;
  put64(ci, indexes.size());
  put_str(ci, opts_.compression);
  put64(ci, packed.size());
  put64(ci, chunk_.size());
  chunk_indexes_.push_back(record(kChunkIndex, ci));
  ++chunk_count_;
  chunk_.clear();
  chunk_index_.clear();
  chunk_messages_ = 0;
  // Out of our buffer into the kernel's: a SIGKILL from here on loses nothing of this chunk.
  if (std::fflush(f_) != 0) throw std::runtime_error("writing '" + path_ + "': " + std::strerror(errno));
}

void Writer::close() {
  if (closed_) return;
  flush_chunk();
  std::string de;
  put32(de, data_crc_);
  emit(record(kDataEnd, de));
  const uint64_t summary_start = pos_;
  uint32_t summary_crc = 0;
  std::string offsets;
  auto group = [&](uint8_t op, const std::vector<std::string>& recs) {
    if (recs.empty()) return;
    const uint64_t start = pos_;
    std::string all;
    for (const auto& r : recs) all += r;
    summary_crc = rec::crc32(all.data(), all.size(), summary_crc);
    emit(all);
    std::string so;
    put8(so, op);
    put64(so, start);
    put64(so, all.size());
    offsets += record(kSummaryOffset, so);
  };
  group(kSchema, schemas_);
  group(kChannel, channels_);
  group(kChunkIndex, chunk_indexes_);
  group(kAttachmentIndex, attachment_indexes_);
  group(kMetadataIndex, metadata_indexes_);
  std::string st;
  put64(st, message_count_);
  put16(st, static_cast<uint16_t>(schemas_.size()));
  put32(st, static_cast<uint32_t>(channels_.size()));
  put32(st, attachment_count_);
  put32(st, metadata_count_);
  put32(st, chunk_count_);
  put64(st, message_count_ ? first_time_ : 0);
  put64(st, message_count_ ? last_time_ : 0);
  std::string counts;
  for (const auto& [ch, n] : channel_counts_) {
    put16(counts, ch);
    put64(counts, n);
  }
  put32(st, static_cast<uint32_t>(counts.size()));
  st += counts;
  group(kStatistics, {record(kStatistics, st)});
  const uint64_t offsets_start = pos_;
  summary_crc = rec::crc32(offsets.data(), offsets.size(), summary_crc);
  emit(offsets);
  std::string footer;
  put8(footer, kFooter);
  put64(footer, 8 + 8 + 4);
  put64(footer, summary_start);
  put64(footer, offsets_start);
  summary_crc = rec::crc32(footer.data(), footer.size(), summary_crc);
  put32(footer, summary_crc);
  footer.append(reinterpret_cast<const char*>(kMagic), 8);
  emit(footer);
  closed_ = true;
  const bool ok = std::fflush(f_) == 0;
  const int e = errno;
  std::fclose(f_);
  f_ = nullptr;
  if (!ok) throw std::runtime_error("writing '" + path_ + "': " + std::strerror(e));
}

// ---- reader ------------------------------------------------------------

bool Reader::is_mcap(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  unsigned char m[8] = {};
  const size_t n = std::fread(m, 1, 8, f);
  std::fclose(f);
  // A file cut inside the magic still starts as one: the reader refuses it by name.
  return n > 0 && std::memcmp(m, kMagic, n) == 0;
}

Reader::Reader(const std::string& path) : path_(path) {
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fileno(f_), &st) == 0) size_ = static_cast<uint64_t>(st.st_size);
  unsigned char m[8] = {};
  if (std::fread(m, 1, 8, f_) != 8 || std::memcmp(m, kMagic, 8) != 0) {
    std::fclose(f_);
    f_ = nullptr;
    throw std::runtime_error(path + ": not an MCAP file (no magic \\x89MCAP0\\r\\n at its start)");
  }
  offset_ = 8;
  uint8_t op = 0;
  std::string body;
  if (!read_record(op, body) || op != kHeader) {
    std::fclose(f_);
    f_ = nullptr;
    throw std::runtime_error(path + ": no MCAP Header record after the magic");
  }
  read_summary();
}

// The footer (29 bytes and the magic at the end), then the summary it
// points at: CRC checked, walked for the chunk indexes and the statistics.
// Any fault leaves complete_ false: the file is then read as a stream
// that may have been cut.
void Reader::read_summary() {
  constexpr uint64_t kTail = 9 + 20 + 8;
  if (size_ < offset_ + kTail) return;
  const uint64_t footer_at = size_ - kTail;
  std::string tail(kTail, '\0');
  const long back = static_cast<long>(offset_);
  if (std::fseek(f_, static_cast<long>(footer_at), SEEK_SET) != 0 || std::fread(tail.data(), 1, kTail, f_) != kTail) {
    std::fseek(f_, back, SEEK_SET);
    return;
  }
  In in{tail};
  const uint64_t op = in.u(1), len = in.u(8), summary_start = in.u(8);
  in.u(8);
  const uint32_t crc = static_cast<uint32_t>(in.u(4));
  const bool shaped = op == kFooter && len == 20 && std::memcmp(tail.data() + 29, kMagic, 8) == 0 &&
                      (summary_start == 0 || (summary_start >= offset_ && summary_start < footer_at));
  std::string summary;
  if (shaped && summary_start) {
    // The CRC covers the summary up to the footer's own CRC field.
    const uint64_t n = footer_at + 25 - summary_start;
    if (n <= (uint64_t{64} << 20)) {
      summary.resize(n);
      if (std::fseek(f_, static_cast<long>(summary_start), SEEK_SET) != 0 || std::fread(summary.data(), 1, n, f_) != n)
        summary.clear();
    }
  }
  std::fseek(f_, back, SEEK_SET);
  if (!shaped || (summary_start && summary.empty())) return;
  if (summary_start && crc != 0 && rec::crc32(summary.data(), summary.size()) != crc) return;
  std::vector<std::pair<uint8_t, std::string>> summary_defs;
  for (size_t at = 0; summary_start && at + 9 <= footer_at - summary_start;) {
    In h{summary, at};
    const uint8_t rop = static_cast<uint8_t>(h.u(1));
    const uint64_t rlen = h.u(8);
    if (rlen > footer_at - summary_start - at - 9) return;  // a summary that does not parse: not trusted
    if (rop == kSchema || rop == kChannel) {
      // The summary's definitions first: one in the data section that
      // differs from them (a flipped topic) is then damage, not a channel
      // whose messages are silently not scans.
      summary_defs.emplace_back(rop, summary.substr(at + 9, rlen));
    }
    if (rop == kChunkIndex) {
      In body{summary, at + 9 + 16};  // after message_start_time and message_end_time
      chunk_starts_.push_back(body.u(8));
    }
    if (rop == kStatistics) {
      In body{summary, at + 9};
      summary_messages_ = body.u(8);
      has_statistics_ = true;
    }
    at += 9 + rlen;
  }
  std::sort(chunk_starts_.begin(), chunk_starts_.end());
  Message unused;
  for (const auto& [rop, body] : summary_defs) handle(rop, body, unused, false);
  complete_ = true;
}

Reader::~Reader() {
  if (f_) std::fclose(f_);
}

void Reader::damaged(const std::string& why) const {
  throw DamageError(path_ + ": damaged at byte " + std::to_string(offset_) + " (after " + std::to_string(chunks_) +
                    " whole chunks): " + why);
}

bool Reader::read_record(uint8_t& op, std::string& body) {
  record_at_ = offset_;
  unsigned char h[9];
  const size_t got = std::fread(h, 1, 9, f_);
  if (got < 9) {
    if (got > 0) truncation_ = path_ + ": cut inside a record header at byte " + std::to_string(offset_);
    return false;
  }
  op = h[0];
  uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= static_cast<uint64_t>(h[1 + i]) << (8 * i);
  if (op == 0) damaged("record opcode 0");
  if (len > size_ - offset_ - 9) {
    truncation_ = path_ + ": cut inside a record (opcode " + std::to_string(op) + ", " + std::to_string(len) +
                  " bytes) at byte " + std::to_string(offset_) + "; " + std::to_string(chunks_) + " whole chunks read";
    return false;
  }
  body.resize(len);
  if (len && std::fread(body.data(), 1, len, f_) != len) {
    truncation_ = path_ + ": read error at byte " + std::to_string(offset_);
    return false;
  }
  offset_ += 9 + len;
  return true;
}

void Reader::open_chunk(const std::string& body) {
  In in{body};
  in.u(8);
  in.u(8);
  const uint64_t size = in.u(8);
  const uint32_t crc = static_cast<uint32_t>(in.u(4));
  const std::string how = in.str();
  const std::string packed = in.bytes(in.u(8));
  if (!in.ok) damaged("a chunk record shorter than its fields");
  if (in.at != body.size())
    damaged("a chunk record " + std::to_string(body.size() - in.at) +
            " bytes longer than its fields (a damaged length)");
  if (size > kMaxChunk)
    damaged("a chunk claims " + std::to_string(size) + " bytes uncompressed, more than this reader takes (256 MiB)");
  const std::string why = decompress(how, packed, size, chunk_);
  if (!why.empty()) damaged(why);
  if (crc != 0 && rec::crc32(chunk_.data(), chunk_.size()) != crc) damaged("chunk CRC mismatch");
  chunk_at_ = 0;
  in_chunk_ = true;
  ++chunks_;
}

bool Reader::handle(uint8_t op, const std::string& body, Message& m, bool in_chunk) {
  In in{body};
  switch (op) {
    case kSchema: {
      Schema s;
      s.id = static_cast<uint16_t>(in.u(2));
      s.name = in.str();
      s.encoding = in.str();
      s.data = in.bytes(in.u(4));  // bytes, not a string
      if (!in.ok) damaged("a Schema record shorter than its fields");
      if (!in.utf8) damaged("a Schema record whose name or encoding is not UTF-8");
      if (const auto it = schemas_.find(s.id);
          it != schemas_.end() &&
          (it->second.name != s.name || it->second.encoding != s.encoding || it->second.data != s.data))
        damaged("schema " + std::to_string(s.id) + " defined again, differently ('" + it->second.name + "', then '" +
                s.name + "')");
      schemas_[s.id] = s;
      return false;
    }
    case kChannel: {
      Channel c;
      c.id = static_cast<uint16_t>(in.u(2));
      c.schema_id = static_cast<uint16_t>(in.u(2));
      c.topic = in.str();
      c.message_encoding = in.str();
      c.metadata = in.map();
      if (!in.ok) damaged("a Channel record shorter than its fields");
      if (!in.utf8) damaged("a Channel record with a string that is not UTF-8");
      if (const auto it = channels_.find(c.id);
          it != channels_.end() &&
          (it->second.topic != c.topic || it->second.schema_id != c.schema_id ||
           it->second.message_encoding != c.message_encoding || it->second.metadata != c.metadata))
        damaged("channel " + std::to_string(c.id) + " defined again, differently (topic '" + it->second.topic +
                "', then '" + c.topic + "'): its messages would be read as another channel's");
      channels_[c.id] = c;
      return false;
    }
    case kMessage: {
      m.channel = static_cast<uint16_t>(in.u(2));
      m.sequence = static_cast<uint32_t>(in.u(4));
      m.log_time = in.u(8);
      m.publish_time = in.u(8);
      if (!in.ok) damaged("a Message record shorter than its fields");
      if (!channels_.count(m.channel)) damaged("a message on channel " + std::to_string(m.channel) + ", never defined");
      m.data = body.substr(in.at);
      return true;
    }
    case kMetadata: {
      std::string name = in.str();
      StringMap md = in.map();
      if (!in.ok) damaged("a Metadata record shorter than its fields");
      if (!in.utf8)
        damaged("metadata '" + std::string(valid_utf8(name) ? name : "?") + "' with a string that is not UTF-8");
      metadata_.emplace_back(std::move(name), std::move(md));
      return false;
    }
    case kAttachment: {
      in.u(8);
      in.u(8);
      std::string name = in.str();
      in.str();
      std::string data = in.bytes(in.u(8));
      const size_t crc_at = in.at;
      const uint32_t crc = static_cast<uint32_t>(in.u(4));
      if (!in.ok) damaged("an Attachment record shorter than its fields");
      if (!in.utf8) damaged("an Attachment record whose name or media type is not UTF-8");
      if (crc != 0 && rec::crc32(body.data(), crc_at) != crc) damaged("attachment '" + name + "' CRC mismatch");
      attachments_[name] = std::move(data);
      return false;
    }
    case kChunk:
      if (in_chunk) damaged("a chunk inside a chunk");
      open_chunk(body);
      return false;
    default:
      return false;  // indexes and records this reader does not need
  }
}

Reader::Status Reader::next(Message& m) {
  for (;;) {
    try {
      const Status st = step(m);
      if (st == Status::kMessage) ++messages_;
      if (st != Status::kEnd || !complete_ || !has_statistics_ || !damage_.empty() || messages_ == summary_messages_)
        return st;
      const std::string why = path_ + ": its summary counts " + std::to_string(summary_messages_) +
                              " messages, its data section holds " + std::to_string(messages_) + ": damaged";
      if (!salvage_) throw DamageError(why);
      damage_.push_back(why);
      return st;
    } catch (const DamageError& e) {
      if (skip_damage(e)) continue;
      if (complete_ && !salvage_) throw DamageError(std::string(e.what()) + " (--salvage reads on past it)");
      throw;
    }
  }
}

bool Reader::skip_damage(const DamageError& e) {
  if (!salvage_ || !complete_) return false;
  const auto next_chunk = std::upper_bound(chunk_starts_.begin(), chunk_starts_.end(), record_at_);
  in_chunk_ = false;
  if (next_chunk == chunk_starts_.end() || *next_chunk >= size_) {
    damage_.push_back(std::string(e.what()) + "; nothing indexed after it: the rest of the data section skipped");
    at_end_ = true;
    return true;
  }
  damage_.push_back(std::string(e.what()) + "; skipped to the next chunk, at byte " + std::to_string(*next_chunk));
  offset_ = *next_chunk;
  return std::fseek(f_, static_cast<long>(offset_), SEEK_SET) == 0;
}

Reader::Status Reader::step(Message& m) {
  if (at_end_) return Status::kEnd;
  for (;;) {
    if (in_chunk_) {
      if (chunk_at_ >= chunk_.size()) {
        in_chunk_ = false;
        continue;
      }
      if (chunk_.size() - chunk_at_ < 9) damaged("a chunk's records end inside a record header");
      const uint8_t op = static_cast<uint8_t>(chunk_[chunk_at_]);
      uint64_t len = 0;
      for (int i = 0; i < 8; ++i)
        len |= static_cast<uint64_t>(static_cast<unsigned char>(chunk_[chunk_at_ + 1 + i])) << (8 * i);
      if (len > chunk_.size() - chunk_at_ - 9) damaged("a record runs past the end of its chunk");
      const std::string body = chunk_.substr(chunk_at_ + 9, len);
      chunk_at_ += 9 + len;
      if (handle(op, body, m, true)) return Status::kMessage;
      continue;
    }
    uint8_t op = 0;
    std::string body;
    if (!read_record(op, body)) {
      if (complete_)
        damaged((truncation_.empty() ? std::string("the data section ends before Data End") : truncation_) +
                ", in a file whose footer and summary are intact: damaged, not cut");
      if (truncation_.empty())
        truncation_ = path_ + ": ends at byte " + std::to_string(offset_) +
                      " without Data End (the writer did not finish); " + std::to_string(chunks_) +
                      " whole chunks read";
      return Status::kTruncated;
    }
    if (op == kDataEnd) return Status::kEnd;
    if (op == kFooter) return Status::kEnd;
    if (handle(op, body, m, false)) return Status::kMessage;
  }
}

}  // namespace sf::mcap
