// SPDX-License-Identifier: Apache-2.0
// MCAP (mcap.dev, format version "0"): a writer and a sequential reader,
// written from the public specification; no MCAP library is packaged.
//
// The writer puts messages into chunks (compressed with zstd or lz4, or
// not), each followed by its message indexes, and on close writes Data
// End, the summary (schemas, channels, chunk, attachment and metadata
// indexes, statistics), the summary offsets and the footer. Every chunk is
// written out (fflush) as soon as it closes, so a process killed with
// SIGKILL leaves a file whose every completed chunk a streaming reader
// finds: the MCAP way, no summary and the chunks still valid.
//
// The reader walks the data section front to back (the way a stream reader
// does), descending into chunks and checking their CRCs; it tells a cut
// (the file ends inside a record, or without a footer) from damage (a
// chunk whose CRC or structure is wrong: an error).
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sf::mcap {

inline constexpr unsigned char kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F
};

using StringMap = std::vector<std::pair<std::string, std::string>>;  // in the order given

struct WriterOptions {
  std::string compression = "zstd";  // "zstd", "lz4" or "" (none)
  size_t chunk_bytes = 1 << 20;      // a chunk closes when its records reach this
  std::string profile;               // the Header's profile ("" : none of the well-known ones)
  std::string library = "strainflow";
};

class Writer {
 public:
  // Creates (truncates) `path`, writes the magic and the Header; throws
  // naming the path. An unknown compression is refused here.
  Writer(const std::string& path, WriterOptions opts);
  ~Writer();  // closes (the summary) if close() was not called; never throws
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                       const StringMap& metadata = {});
  void add_metadata(const std::string& name, const StringMap& metadata);
  void add_attachment(const std::string& name, const std::string& media_type, const std::string& data,
                      uint64_t log_time);
  // One message into the open chunk (a chunk that reaches chunk_bytes is
  // written out). Throws on an I/O error, naming the file.
  void write(uint16_t channel, uint32_t sequence, uint64_t log_time, uint64_t publish_time, const char* data,
             size_t size);
  // Writes the open chunk out now (its message indexes after it), if any.
  void flush_chunk();
  // Data End, the summary, the footer; then the file is closed. Throws.
  void close();

  uint64_t bytes() const { return pos_; }
  uint64_t messages() const { return message_count_; }
  uint64_t first_time() const { return first_time_; }  // the messages' least and greatest log_time
  uint64_t last_time() const { return last_time_; }
  uint64_t channel_messages(uint16_t channel) const {
    const auto it = channel_counts_.find(channel);
    return it == channel_counts_.end() ? 0 : it->second;
  }
  bool closed() const { return closed_; }
  const std::string& path() const { return path_; }

 private:
  void emit(const std::string& rec);  // to the file, counting and checksumming
  void emit(const char* p, size_t n);
  void check_open() const;

  std::string path_;
  WriterOptions opts_;
  std::FILE* f_ = nullptr;
  uint64_t pos_ = 0;
  uint32_t data_crc_ = 0;
  // The open chunk.
  std::string chunk_;
  std::string packed_;  // the compressed chunk, kept from chunk to chunk
  uint64_t chunk_start_ = 0, chunk_end_ = 0, chunk_messages_ = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // channel -> (log_time, offset)
  // For the summary.
  std::vector<std::string> schemas_, channels_, chunk_indexes_, attachment_indexes_, metadata_indexes_;
  std::map<uint16_t, uint64_t> channel_counts_;
  uint64_t message_count_ = 0, first_time_ = 0, last_time_ = 0;
  uint32_t chunk_count_ = 0, attachment_count_ = 0, metadata_count_ = 0;
  bool closed_ = false;
};

// A chunk or record that breaks the format (not a cut): what() names the
// file, the byte offset and what is wrong.
class DamageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Schema {
  uint16_t id = 0;
  std::string name, encoding, data;
};
struct Channel {
  uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  StringMap metadata;
};
struct Message {
  uint16_t channel = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;
  std::string data;
};

class Reader {
 public:
  // Checks the magic and reads the Header; throws naming the path.
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  enum class Status { kMessage, kEnd, kTruncated };
  // The next message of the data section, in file order. Schemas,
  // channels, metadata and attachments met on the way are collected below.
  // kEnd: Data End reached (a finished file); kTruncated: the file ends
  // inside a record or without Data End (truncation() says where). A
  // damaged chunk throws DamageError.
  Status next(Message& m);

  const std::map<uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, Channel>& channels() const { return channels_; }
  const std::vector<std::pair<std::string, StringMap>>& metadata() const { return metadata_; }
  const std::map<std::string, std::string>& attachments() const { return attachments_; }
  std::string truncation() const { return truncation_; }
  // A finished file: its footer, and its summary (CRC checked), are intact.
  // In one, an early end or a broken length is damage, never a cut, and the
  // messages read must be the summary's count.
  bool complete() const { return complete_; }
  // Salvage: a damaged stretch of a finished file is skipped to the next
  // chunk its summary indexes (reported in damage()) instead of throwing.
  void set_salvage(bool on) { salvage_ = on; }
  const std::vector<std::string>& damage() const { return damage_; }
  bool skipped_to_end() const { return at_end_; }  // salvage skipped the rest of the data section
  uint64_t offset() const { return offset_; }
  uint64_t size() const { return size_; }
  uint64_t chunks_read() const { return chunks_; }

  static bool is_mcap(const std::string& path);

 private:
  bool read_record(uint8_t& op, std::string& body);                             // false: cut
  bool handle(uint8_t op, const std::string& body, Message& m, bool in_chunk);  // true: a message
  void open_chunk(const std::string& body);
  [[noreturn]] void damaged(const std::string& why) const;
  void read_summary();                     // complete_, the chunk offsets and the message count, from the footer
  bool skip_damage(const DamageError& e);  // salvage: to the next indexed chunk; false if none
  Status step(Message& m);                 // next() without salvage

  std::string path_;
  std::FILE* f_ = nullptr;
  uint64_t offset_ = 0, size_ = 0, chunks_ = 0;
  std::string chunk_;    // the open chunk's records, uncompressed
  size_t chunk_at_ = 0;  // next record in chunk_
  bool in_chunk_ = false;
  std::map<uint16_t, Schema> schemas_;
  std::map<uint16_t, Channel> channels_;
  std::vector<std::pair<std::string, StringMap>> metadata_;
  std::map<std::string, std::string> attachments_;
  std::string truncation_;
  bool complete_ = false, salvage_ = false, at_end_ = false;
  bool finished_ = false;  // the file ends with the magic (complete_: and its footer and summary are intact)
  uint32_t data_crc_ = 0, crc_before_ = 0;  // of the data section read so far; before the last record
  bool crc_mismatch_ = false;               // Data End's CRC is not the data section's
  uint64_t record_at_ = 0;                  // where the record being read began
  std::vector<uint64_t> chunk_starts_;      // from the summary's chunk indexes, in order
  uint64_t summary_messages_ = 0, messages_ = 0;
  bool has_statistics_ = false;
  std::vector<std::string> damage_;
};

}  // namespace sf::mcap
