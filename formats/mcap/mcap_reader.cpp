// SPDX-License-Identifier: Apache-2.0
// The MCAP reader: hostile input, every record bounds-checked.
#include <strainflow/mcap.hpp>
#include <strainflow/recording.hpp>  // rec::crc32: the same CRC-32 as MCAP's

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>

#include "mcap_records.hpp"

namespace sf::mcap {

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
  data_crc_ = rec::crc32(kMagic, 8);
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
  // A writer that did not finish leaves no footer: the magic at the end
  // says the file was finished, so an early end of its data is damage,
  // even where the footer or the summary is damaged and cannot be trusted.
  finished_ = std::memcmp(tail.data() + 29, kMagic, 8) == 0;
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
  crc_before_ = data_crc_;
  data_crc_ = rec::crc32(body.data(), body.size(), rec::crc32(h, 9, data_crc_));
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
      if (st != Status::kEnd) return st;
      if (complete_ && has_statistics_ && damage_.empty() && messages_ != summary_messages_) {
        const std::string why = path_ + ": its summary counts " + std::to_string(summary_messages_) +
                                " messages, its data section holds " + std::to_string(messages_) + ": damaged";
        if (!salvage_) throw DamageError(why);
        damage_.push_back(why);
        return st;
      }
      if (crc_mismatch_) {
        crc_mismatch_ = false;
        damaged(
            "the data section's CRC does not match its Data End: a byte before it changed (a schema, channel, "
            "metadata or attachment record: they have no CRC of their own)");
      }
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
      if (complete_ || finished_)
        damaged((truncation_.empty() ? std::string("the data section ends before Data End") : truncation_) +
                (complete_ ? ", in a file whose footer and summary are intact: damaged, not cut"
                           : ", in a file that ends with MCAP's magic (its summary damaged): damaged, not cut"));
      if (truncation_.empty())
        truncation_ = path_ + ": ends at byte " + std::to_string(offset_) +
                      " without Data End (the writer did not finish); " + std::to_string(chunks_) +
                      " whole chunks read";
      return Status::kTruncated;
    }
    if (op == kDataEnd) {
      // Its CRC covers every byte before it: the records outside chunks
      // (schemas, channels, metadata, attachments), which have none of
      // their own. Not checkable once salvage has skipped a stretch.
      In in{body};
      const uint32_t want = body.size() >= 4 ? static_cast<uint32_t>(in.u(4)) : 0;
      crc_mismatch_ = want != 0 && damage_.empty() && crc_before_ != want;
      return Status::kEnd;
    }
    if (op == kFooter) {
      // Only the magic may follow it: one earlier is a changed opcode.
      if (offset_ + 8 != size_) damaged("a Footer record " + std::to_string(size_ - offset_) + " bytes before the end");
      return Status::kEnd;
    }
    if (handle(op, body, m, false)) return Status::kMessage;
  }
}

}  // namespace sf::mcap
