// SPDX-License-Identifier: Apache-2.0
// The MCAP writer: records, chunks, the summary and the footer.
#include <strainflow/mcap.hpp>
#include <strainflow/recording.hpp>  // rec::crc32: the same CRC-32 as MCAP's

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>

#include "mcap_records.hpp"

namespace sf::mcap {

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

void Writer::emit(const std::string& rec) { emit(rec.data(), rec.size()); }

void Writer::emit(const char* p, size_t n) {
  if (std::fwrite(p, 1, n, f_) != n) throw std::runtime_error("writing '" + path_ + "': " + std::strerror(errno));
  data_crc_ = rec::crc32(p, n, data_crc_);
  pos_ += n;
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
  // The chunk's records, compressed (or as they are) into packed_, written
  // after the Chunk record's header without being copied into one string.
  const bool raw = opts_.compression.empty();
  const size_t packed_n = raw ? chunk_.size() : compress(opts_.compression, chunk_, packed_);
  const char* packed = raw ? chunk_.data() : packed_.data();
  std::string b;
  put64(b, chunk_start_);
  put64(b, chunk_end_);
  put64(b, chunk_.size());
  put32(b, rec::crc32(chunk_.data(), chunk_.size()));
  put_str(b, opts_.compression);
  put64(b, packed_n);
  std::string head;
  put8(head, kChunk);
  put64(head, b.size() + packed_n);
  head += b;
  const uint64_t chunk_at = pos_, chunk_len = head.size() + packed_n;
  emit(head);
  emit(packed, packed_n);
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
    put64(offsets, chunk_at + chunk_len + indexes.size());
    indexes += record(kMessageIndex, mi);
  }
  emit(indexes);
  std::string ci;
  put64(ci, chunk_start_);
  put64(ci, chunk_end_);
  put64(ci, chunk_at);
  put64(ci, chunk_len);
  put32(ci, static_cast<uint32_t>(offsets.size()));
  ci += offsets;
  put64(ci, indexes.size());
  put_str(ci, opts_.compression);
  put64(ci, packed_n);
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

}  // namespace sf::mcap
