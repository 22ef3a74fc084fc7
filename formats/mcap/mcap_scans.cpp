// SPDX-License-Identifier: Apache-2.0
#include <strainflow/mcap_scans.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace sf::mcap {

std::string decode_block(const std::string& text, const std::vector<std::string>& channels, rec::BlockData& out) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    return std::string("a /scans message is not JSON: ") + e.what();
  }
  if (!j.is_object() || !j.contains("n") || !j["n"].is_number_unsigned()) return "a /scans message without its count n";
  const uint64_t n = j["n"].get<uint64_t>();
  if (n > (1u << 24)) return "a /scans message claims " + std::to_string(n) + " scans";
  auto arr = [&](const char* k) -> const nlohmann::json* {
    if (!j.contains(k) || !j[k].is_array() || j[k].size() != n) return nullptr;
    return &j[k];
  };
  const auto *seq = arr("seq"), *t = arr("t_ns"), *fl = arr("flags");
  if (!seq || !t || !fl) return "a /scans message whose seq, t_ns or flags is not an array of n";
  if (!j.contains("values") || !j["values"].is_object()) return "a /scans message without values";
  // Exactly the header's channels: a damaged header (its metadata has no
  // CRC) must not drop or rename columns silently.
  if (j["values"].size() != channels.size())
    return "a /scans message with " + std::to_string(j["values"].size()) + " channels, the header lists " +
           std::to_string(channels.size());
  out.n = static_cast<uint32_t>(n);
  out.channels = static_cast<uint32_t>(channels.size());
  out.seq.resize(n);
  out.t_ns.resize(n);
  out.flags.resize(n);
  out.samples.resize(n * channels.size());
  try {
    // Refused, never converted: a fraction, a negative seq, a t_ns past
    // int64 or flags past uint32 (nlohmann would truncate or wrap them).
    for (uint64_t i = 0; i < n; ++i) {
      const auto &sv = (*seq)[i], &tv = (*t)[i], &fv = (*fl)[i];
      if (!sv.is_number_unsigned())
        return "scan " + std::to_string(i) + ": seq " + sv.dump() + " is not a whole number >= 0";
      if (!tv.is_number_integer() || (tv.is_number_unsigned() && tv.get<uint64_t>() > uint64_t{INT64_MAX}))
        return "scan " + std::to_string(i) + ": t_ns " + tv.dump() + " is not a whole number in int64's range";
      if (!fv.is_number_unsigned() || fv.get<uint64_t>() > UINT32_MAX)
        return "scan " + std::to_string(i) + ": flags " + fv.dump() + " is not a whole number in uint32's range";
      out.seq[i] = sv.get<uint64_t>();
      out.t_ns[i] = tv.get<int64_t>();
      out.flags[i] = static_cast<uint32_t>(fv.get<uint64_t>());
    }
    const auto& values = j["values"];
    for (size_t c = 0; c < channels.size(); ++c) {
      if (!values.contains(channels[c])) return "a /scans message lacks channel '" + channels[c] + "'";
      const auto& col = values[channels[c]];
      if (!col.is_array() || col.size() != n) return "channel '" + channels[c] + "' is not an array of n";
      for (uint64_t i = 0; i < n; ++i) {
        const auto& v = col[i];
        double x;
        if (v.is_number()) {
          x = v.get<double>();
        } else if (v.is_string() && (v == "nan" || v == "inf" || v == "-inf")) {
          x = v == "nan" ? NAN : v == "inf" ? INFINITY : -INFINITY;
        } else {
          return "channel '" + channels[c] + "' scan " + std::to_string(i) + ": not a number";
        }
        out.samples[i * channels.size() + c] = x;
      }
    }
  } catch (const std::exception& e) {
    return std::string("a /scans message: ") + e.what();
  }
  return "";
}

// ---- CDR (the ROS 2 wire form: XCDR1, little-endian) ---------------------
namespace {

constexpr unsigned char kCdrLe[4] = {0x00, 0x01, 0x00, 0x00};  // encapsulation: CDR, little-endian

// Appends CDR to a buffer; alignment is from the first byte after the
// encapsulation header. An empty sequence of 8-byte elements has no
// padding, as Fast-CDR writes one.
class CdrOut {
 public:
  explicit CdrOut(std::string& b) : b_(b) { b_.assign(reinterpret_cast<const char*>(kCdrLe), 4); }
  void align(size_t n) { b_.resize(4 + ((b_.size() - 4 + n - 1) / n) * n, '\0'); }
  void u32(uint32_t v) {
    align(4);
    raw(&v, 4);
  }
  template <class T>
  void seq(const T* v, size_t n) {
    u32(static_cast<uint32_t>(n));
    if (n == 0) return;
    align(sizeof(T));
    raw(v, n * sizeof(T));
  }
  void str(const std::string& s) {
    u32(static_cast<uint32_t>(s.size() + 1));
    b_.append(s);
    b_ += '\0';
  }

 private:
  void raw(const void* p, size_t n) { b_.append(static_cast<const char*>(p), n); }
  std::string& b_;
};

// Reads what CdrOut wrote; every length is checked against what is left.
class CdrIn {
 public:
  explicit CdrIn(const std::string& d) : d_(d) {}
  bool header() const { return d_.size() >= 4 && std::memcmp(d_.data(), kCdrLe, 4) == 0; }
  bool align(size_t n) {
    at_ = 4 + ((at_ - 4 + n - 1) / n) * n;
    return at_ <= d_.size();
  }
  bool u32(uint32_t& v) {
    if (!align(4) || d_.size() - at_ < 4) return false;
    std::memcpy(&v, d_.data() + at_, 4);
    at_ += 4;
    return true;
  }
  template <class T>
  bool seq(std::vector<T>& out, uint64_t most) {
    uint32_t n = 0;
    if (!u32(n) || n > most) return false;
    if (n == 0) {
      out.clear();
      return true;
    }
    // The bytes are there before anything is allocated for them.
    if (!align(sizeof(T)) || (d_.size() - at_) / sizeof(T) < n) return false;
    out.resize(n);
    std::memcpy(out.data(), d_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
    return true;
  }
  bool str(std::string& s) {
    uint32_t n = 0;
    if (!u32(n) || n == 0 || d_.size() - at_ < n || d_[at_ + n - 1] != '\0') return false;
    s.assign(d_.data() + at_, n - 1);
    at_ += n;
    return true;
  }
  bool done() const { return at_ == d_.size(); }

 private:
  const std::string& d_;
  size_t at_ = 4;
};

}  // namespace

const char* const kScanMsg =
    "# strainflow's raw scans: one pipeline block, n scans of the channels the\n"
    "# recording lists (the same names, in the same order, in every message).\n"
    "uint64[] seq        # scan sequence numbers\n"
    "int64[] t_ns        # acquisition time, ns, CLOCK_MONOTONIC\n"
    "uint32[] flags      # quality flags\n"
    "string[] channels   # the channel names\n"
    "float64[] samples   # scan-major: scan i's channel c at i * len(channels) + c\n";

void encode_block_cdr(const rec::BlockData& b, const std::vector<std::string>& channels, std::string& out) {
  CdrOut o(out);
  o.seq(b.seq.data(), b.n);
  o.seq(b.t_ns.data(), b.n);
  o.seq(b.flags.data(), b.n);
  o.u32(static_cast<uint32_t>(channels.size()));
  for (const auto& c : channels) o.str(c);
  o.seq(b.samples.data(), static_cast<size_t>(b.n) * channels.size());
}

std::string decode_block_cdr(const std::string& data, const std::vector<std::string>& channels, rec::BlockData& out) {
  CdrIn in(data);
  if (!in.header()) return "a /scans message that is not little-endian CDR (its first four bytes)";
  constexpr uint64_t kMost = 1u << 24;
  if (!in.seq(out.seq, kMost)) return "a /scans message whose seq is cut short or longer than 2^24";
  const size_t n = out.seq.size();
  if (!in.seq(out.t_ns, kMost) || out.t_ns.size() != n) return "a /scans message whose t_ns is not n long";
  if (!in.seq(out.flags, kMost) || out.flags.size() != n) return "a /scans message whose flags is not n long";
  uint32_t nc = 0;
  if (!in.u32(nc) || nc != channels.size())
    return "a /scans message with " + std::to_string(nc) + " channels, the header lists " +
           std::to_string(channels.size());
  std::string name;
  for (uint32_t c = 0; c < nc; ++c)
    if (!in.str(name) || name != channels[c])
      return "a /scans message whose channel " + std::to_string(c) + " is not the header's '" + channels[c] + "'";
  if (!in.seq(out.samples, kMost * std::max<uint64_t>(nc, 1)) || out.samples.size() != n * nc)
    return "a /scans message whose samples are not n x channels";
  if (!in.done()) return "a /scans message with bytes after its samples";
  out.n = static_cast<uint32_t>(n);
  out.channels = nc;
  return "";
}

std::string qos_profiles_yaml(bool reliable, int depth) {
  // rmw's enums: history 1 keep last; reliability 1 reliable, 2 best
  // effort; durability 2 volatile; liveliness 1 automatic. The limits
  // not set are rmw's "infinite" (2^31 - 1 s, 2^32 - 1 ns).
  const char* inf = "\n    sec: 2147483647\n    nsec: 4294967295";
  return std::string("- history: 1\n  depth: ") + std::to_string(depth) + "\n  reliability: " + (reliable ? "1" : "2") +
         "\n  durability: 2\n  deadline:" + inf + "\n  lifespan:" + inf +
         "\n  liveliness: 1\n  liveliness_lease_duration:" + inf + "\n  avoid_ros_namespace_conventions: false";
}

namespace {

// A YAML double-quoted scalar.
std::string yaml_quoted(const std::string& v) {
  std::string o = "\"";
  for (const char c : v) {
    if (c == '"' || c == '\\')
      o += '\\', o += c;
    else if (c == '\n')
      o += "\\n";
    else
      o += c;
  }
  return o + '"';
}

WriterOptions ros2_profile(WriterOptions o) {
  o.profile = "ros2";
  return o;
}

}  // namespace

ScanWriter::ScanWriter(const std::string& path, const rec::Header& h, WriterOptions opts, BagOptions bag)
    : h_(h), w_(path, ros2_profile(std::move(opts))), bag_(std::move(bag)) {
  if (bag_.file_name.empty()) bag_.file_name = path.substr(path.rfind('/') + 1);
  std::vector<std::pair<std::string, std::string>> md = {{"format", "1"},
                                                         {"channels", rec::join_list(h.channels)},
                                                         {"units", rec::join_list(h.units)},
                                                         {"calibration", h.calibration}};
  if (h.mono_to_epoch_ns != 0) md.emplace_back("mono_to_epoch_ns", rec::epoch_offset_text(h.mono_to_epoch_ns));
  w_.add_metadata(kHeaderMetadata, md);
  const uint64_t now = rec::epoch_now_ns();
  if (!h.robot.empty()) w_.add_attachment("robot.yaml", "application/yaml", h.robot, now);
  if (!h.graph.empty()) w_.add_attachment("graph.yaml", "application/yaml", h.graph, now);
  scans_ = add_topic(bag_.ns.empty() ? "/scans" : "/" + bag_.ns + "/scans", kScanSchemaName, kScanMsg,
                     qos_profiles_yaml(true, 10));
}

uint16_t ScanWriter::add_topic(const std::string& topic, const std::string& type, const std::string& msg_text,
                               const std::string& qos_yaml) {
  auto s = schemas_.find(type);
  if (s == schemas_.end()) s = schemas_.emplace(type, w_.add_schema(type, "ros2msg", msg_text)).first;
  const uint16_t c = w_.add_channel(s->second, topic, "cdr", {{"offered_qos_profiles", qos_yaml}});
  topics_.push_back({topic, type, qos_yaml, c});
  return c;
}

void ScanWriter::write(const rec::BlockData& b) {
  if (b.n == 0) return;
  encode_block_cdr(b, h_.channels, buf_);
  const int64_t t = b.t_ns[0] + h_.mono_to_epoch_ns;
  w_.write(scans_, sequence_++, t > 0 ? static_cast<uint64_t>(t) : 0, rec::epoch_now_ns(), buf_.data(), buf_.size());
}

void ScanWriter::close() {
  if (w_.closed()) return;
  // rosbag2's own description of the bag (what `ros2 bag info` prints),
  // in the layout of its metadata.yaml, version 5.
  const uint64_t start = w_.messages() ? w_.first_time() : 0, span = w_.messages() ? w_.last_time() - start : 0;
  const std::string n = std::to_string(w_.messages()), t0 = std::to_string(start), d = std::to_string(span);
  std::string y =
      "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  duration:\n    nanoseconds: " + d +
      "\n  starting_time:\n    nanoseconds_since_epoch: " + t0 + "\n  message_count: " + n +
      "\n  topics_with_message_count:\n";
  for (const Topic& t : topics_)
    y += "    - topic_metadata:\n        name: " + t.name + "\n        type: " + t.type +
         "\n        serialization_format: cdr\n        offered_qos_profiles: " + yaml_quoted(t.qos) +
         "\n      message_count: " + std::to_string(w_.channel_messages(t.channel)) + "\n";
  y += "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - " +
       yaml_quoted(bag_.file_name) + "\n  files:\n    - path: " + yaml_quoted(bag_.file_name) +
       "\n      starting_time:\n        nanoseconds_since_epoch: " + t0 +
       "\n      duration:\n        nanoseconds: " + d + "\n      message_count: " + n + "\n";
  w_.add_metadata("rosbag2", {{"serialized_metadata", y}});
  w_.close();
}

ScanReader::ScanReader(const std::string& path, bool salvage) : path_(path), r_(path) {
  r_.set_salvage(salvage);
  if (!read_header())
    throw std::runtime_error(path + ": an MCAP file without strainflow's header (metadata '" +
                             std::string(kHeaderMetadata) + "') before its scans");
  // Each name once: a block's values are then exactly the header's channels.
  std::vector<std::string> names = h_.channels;
  std::sort(names.begin(), names.end());
  if (const auto d = std::adjacent_find(names.begin(), names.end()); d != names.end())
    throw DamageError(path + ": its header lists channel '" + *d + "' twice");
}

// The scans: the channel of the ScanBlock schema (any namespace), or the
// JSON layout's /scans. A second such channel is damage: which would the
// scans be?
bool ScanReader::is_scans(const Channel& c) {
  const auto s = r_.schemas().find(c.schema_id);
  const std::string schema = s != r_.schemas().end() ? s->second.name : "";
  const bool scans = (c.message_encoding == "cdr" && schema == kScanSchemaName) ||
                     (c.topic == kScansTopic && c.message_encoding == "json");
  // A topic that says it is the scans, or a ScanBlock schema, in any other
  // form is damage named with what it is, not a recording of no scans: a
  // bag whose scans topic carries JointState, or ScanBlock as ros1.
  const bool scans_topic =
      c.topic == kScansTopic ||
      (c.topic.size() > 6 && c.topic.rfind("/scans") == c.topic.size() - 6 && c.topic.rfind("/strainflow", 0) == 0);
  if (!scans && (schema == kScanSchemaName || scans_topic))
    throw DamageError(path_ + ": channel '" + c.topic + "' is " +
                      (schema.empty() ? "of no schema" : "of type '" + schema + "'") + " in encoding '" +
                      c.message_encoding + "', where strainflow's scans are " + kScanSchemaName +
                      " in cdr (or, before strainflow 0.2, /scans in json)");
  if (!scans) return false;
  if (scans_channel_ < 0) scans_channel_ = c.id;
  if (scans_channel_ != c.id)
    throw DamageError(path_ + ": two channels of scans ('" +
                      r_.channels().at(static_cast<uint16_t>(scans_channel_)).topic + "' and '" + c.topic + "')");
  return true;
}

bool ScanReader::read_header() {
  auto found = [&] {
    for (const auto& [name, md] : r_.metadata()) {
      if (name != kHeaderMetadata) continue;
      const auto& a = r_.attachments();  // written before the first scan, as the header is
      if (a.count("robot.yaml")) h_.robot = a.at("robot.yaml");
      if (a.count("graph.yaml")) h_.graph = a.at("graph.yaml");
      for (const auto& [k, v] : md) {
        if (k == "channels") h_.channels = rec::split_list(v);
        if (k == "units") h_.units = rec::split_list(v);
        if (k == "calibration") h_.calibration = v;
        if (k == "mono_to_epoch_ns" && !rec::parse_epoch_offset(v, h_.mono_to_epoch_ns))
          throw DamageError(path_ + ": its header's mono_to_epoch_ns '" + v.substr(0, 40) +
                            "' is not a whole number of ns");
      }
      return true;
    }
    return false;
  };
  for (;;) {
    const Reader::Status st = r_.next(pending_);
    if (st != Reader::Status::kMessage) {
      pending_status_ = st == Reader::Status::kEnd ? rec::ReadStatus::kEnd : rec::ReadStatus::kTruncated;
      has_pending_ = false;
      return found();
    }
    has_pending_ = true;
    if (found()) return true;
    // A message before the header: only a scan makes that an error.
    const auto it = r_.channels().find(pending_.channel);
    if (it != r_.channels().end() && is_scans(it->second)) return false;
  }
}

rec::ReadStatus ScanReader::next(rec::BlockData& out) {
  auto attach = [&] {
    const auto& a = r_.attachments();
    if (h_.robot.empty() && a.count("robot.yaml")) h_.robot = a.at("robot.yaml");
    if (h_.graph.empty() && a.count("graph.yaml")) h_.graph = a.at("graph.yaml");
  };
  for (;;) {
    Message m;
    rec::ReadStatus st;
    if (has_pending_) {
      m = std::move(pending_);
      has_pending_ = false;
      st = rec::ReadStatus::kBlock;
    } else if (pending_status_ != rec::ReadStatus::kBlock) {
      st = pending_status_;
    } else {
      const Reader::Status s = r_.next(m);
      st = s == Reader::Status::kMessage ? rec::ReadStatus::kBlock
           : s == Reader::Status::kEnd   ? rec::ReadStatus::kEnd
                                         : rec::ReadStatus::kTruncated;
    }
    attach();
    if (st != rec::ReadStatus::kBlock) {
      account_damage(nullptr);
      return st;
    }
    const auto it = r_.channels().find(m.channel);
    if (it == r_.channels().end() || !is_scans(it->second)) continue;
    // CDR since strainflow 0.2; JSON before it.
    const std::string& enc = it->second.message_encoding;
    const std::string why = enc == "cdr"    ? decode_block_cdr(m.data, h_.channels, out)
                            : enc == "json" ? decode_block(m.data, h_.channels, out)
                                            : "a /scans channel of message encoding '" + enc + "'";
    if (!why.empty()) throw DamageError(path_ + ": /scans message " + std::to_string(m.sequence) + ": " + why);
    account_damage(&out);
    return rec::ReadStatus::kBlock;
  }
}

void ScanReader::account_damage(const rec::BlockData* b) {
  for (size_t k = damage_.size(); k < r_.damage().size(); ++k) {
    std::string d = r_.damage()[k];
    const bool last = k + 1 == r_.damage().size();  // the stretch the next block ends
    if (last && b && b->n && !any_block_) {
      d += "; the scans before sequence number " + std::to_string(b->seq[0]) + " lost";
    } else if (last && b && b->n && b->seq[0] > last_seq_ + 1) {
      d += "; sequence numbers " + std::to_string(last_seq_ + 1) + ".." + std::to_string(b->seq[0] - 1) + " lost";
      lost_ += b->seq[0] - last_seq_ - 1;
    } else if (last && !b && r_.skipped_to_end()) {
      d += any_block_ ? "; every scan after sequence number " + std::to_string(last_seq_) + " lost"
                      : "; every scan lost";
    }
    damage_.push_back(std::move(d));
  }
  if (b && b->n) {
    last_seq_ = b->seq[b->n - 1];
    any_block_ = true;
  }
}

std::unique_ptr<rec::BlockSource> open_recording(const std::string& path, bool salvage) {
  if (Reader::is_mcap(path)) return std::make_unique<ScanReader>(path, salvage);
  return std::make_unique<rec::Reader>(path, salvage);
}

bool is_recording(const std::string& path) { return Reader::is_mcap(path) || rec::Reader::is_recording(path); }

}  // namespace sf::mcap
