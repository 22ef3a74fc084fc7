// SPDX-License-Identifier: Apache-2.0
#include <strainflow/json.hpp>
#include <strainflow/mcap_scans.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>

namespace sf::mcap {

namespace {

void put_number(std::string& o, double v) { append_json_double(o, v); }
template <class T>
void put_int(std::string& o, T v) {
  char b[24];
  o.append(b, std::to_chars(b, b + sizeof b, v).ptr);
}

uint64_t epoch_now_ns() {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

}  // namespace

std::string encode_block(const rec::BlockData& b, const std::vector<std::string>& channels) {
  std::string o;
  o.reserve(64 + b.n * (40 + 20 * channels.size()));
  o += "{\"n\":";
  put_int(o, b.n);
  o += ",\"seq\":[";
  for (uint32_t i = 0; i < b.n; ++i) {
    if (i) o += ',';
    put_int(o, b.seq[i]);
  }
  o += "],\"t_ns\":[";
  for (uint32_t i = 0; i < b.n; ++i) {
    if (i) o += ',';
    put_int(o, b.t_ns[i]);
  }
  o += "],\"flags\":[";
  for (uint32_t i = 0; i < b.n; ++i) {
    if (i) o += ',';
    put_int(o, b.flags[i]);
  }
  o += "],\"values\":{";
  for (size_t c = 0; c < channels.size(); ++c) {
    if (c) o += ',';
    append_json_string(o, channels[c]);
    o += ":[";
    for (uint32_t i = 0; i < b.n; ++i) {
      if (i) o += ',';
      put_number(o, b.samples[static_cast<size_t>(i) * b.channels + c]);
    }
    o += ']';
  }
  o += "}}";
  return o;
}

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

std::string scans_schema(const std::vector<std::string>& channels, const std::vector<std::string>& units) {
  std::string props;
  for (size_t c = 0; c < channels.size(); ++c) {
    if (c) props += ',';
    append_json_string(props, channels[c]);
    props += ":{\"type\":\"array\",\"items\":{\"type\":[\"number\",\"string\"]},\"description\":";
    append_json_string(props, c < units.size() ? units[c] : "");
    props += '}';
  }
  return "{\"title\":\"strainflow.ScanBlock\",\"type\":\"object\",\"description\":\"one pipeline block of raw scans, "
         "channel-major\",\"properties\":{\"n\":{\"type\":\"integer\"},\"seq\":{\"type\":\"array\",\"items\":{\"type\":"
         "\"integer\"}},\"t_ns\":{\"type\":\"array\",\"items\":{\"type\":\"integer\"},\"description\":\"acquisition "
         "time, "
         "ns, CLOCK_MONOTONIC\"},\"flags\":{\"type\":\"array\",\"items\":{\"type\":\"integer\"}},\"values\":{\"type\":"
         "\"object\",\"properties\":{" +
         props + "}}}}";
}

ScanWriter::ScanWriter(const std::string& path, const rec::Header& h, WriterOptions opts, int64_t mono_to_epoch_ns)
    : h_(h), w_(path, std::move(opts)), offset_ns_(mono_to_epoch_ns) {
  w_.add_metadata(kHeaderMetadata, {{"format", "1"},
                                    {"channels", rec::join_list(h.channels)},
                                    {"units", rec::join_list(h.units)},
                                    {"calibration", h.calibration},
                                    {"mono_to_epoch_ns", std::to_string(mono_to_epoch_ns)}});
  const uint64_t now = epoch_now_ns();
  if (!h.robot.empty()) w_.add_attachment("robot.yaml", "application/yaml", h.robot, now);
  if (!h.graph.empty()) w_.add_attachment("graph.yaml", "application/yaml", h.graph, now);
  const uint16_t s = w_.add_schema("strainflow.ScanBlock", "jsonschema", scans_schema(h.channels, h.units));
  scans_ = w_.add_channel(s, kScansTopic, "json");
}

void ScanWriter::write(const rec::BlockData& b) {
  if (b.n == 0) return;
  const std::string m = encode_block(b, h_.channels);
  const int64_t t = b.t_ns[0] + offset_ns_;
  w_.write(scans_, sequence_++, t > 0 ? static_cast<uint64_t>(t) : 0, epoch_now_ns(), m.data(), m.size());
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
    if (it != r_.channels().end() && it->second.topic == kScansTopic) return false;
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
    if (it == r_.channels().end() || it->second.topic != kScansTopic) continue;
    const std::string why = decode_block(m.data, h_.channels, out);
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
