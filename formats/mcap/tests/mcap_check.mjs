// SPDX-License-Identifier: Apache-2.0
// An independent reader of the MCAP files strainflow writes: Foxglove's
// @mcap/core, its indexed reader (through the summary) and its stream
// reader (front to back, CRCs checked), with zstd (fzstd) and lz4 (lz4js);
// CDR messages decoded by Foxglove's ROS 2 libraries (@foxglove/rosmsg
// parses the ros2msg schema, @foxglove/rosmsg2-serialization reads CDR).
//
//   node mcap_check.mjs FILE.mcap [--stream-only] [--expect-scans N] [--dump-scans OUT.json]
//                       [--dump-topics OUT.json] [--bag-info]
//
// Prints one JSON line: per topic the message count, and for the scans
// (the ScanBlock channel, or a JSON-layout /scans) the sequence numbers'
// first, last and count. Exit 1 with the reason on any disagreement: the
// indexed reader and the stream reader must find the same messages, the
// statistics and chunk indexes must agree with the data, every schema must
// parse (JSON schemas as JSON, ros2msg by rosmsg) and every CDR message of
// every topic decode by its schema. A file of profile ros2 must be a ROS 2
// bag: every channel CDR with offered_qos_profiles, and its rosbag2
// metadata (parsed by yaml) must list every topic with its type and count.
// --dump-scans writes what this reader decoded of the scans: channels,
// seq, t_ns (as strings), flags and the samples, scan-major.
// --dump-topics writes every other topic's decoded messages:
// {topic: [{log_time, message}]} (integers as numbers).
// --bag-info prints, instead of the JSON line, what `ros2 bag info` shows,
// from this reader's own count of the file.
import fs from "node:fs";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse as parseMsg } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { decompress as zstdDecompress } from "fzstd";
import lz4 from "lz4js";
import YAML from "yaml";

const [file, ...flags] = process.argv.slice(2);
const streamOnly = flags.includes("--stream-only");
const expectAt = flags.indexOf("--expect-scans");
const expectScans = expectAt >= 0 ? Number(flags[expectAt + 1]) : undefined;
const dumpAt = flags.indexOf("--dump-scans");
const dumpPath = dumpAt >= 0 ? flags[dumpAt + 1] : undefined;
const topicsAt = flags.indexOf("--dump-topics");
const topicsPath = topicsAt >= 0 ? flags[topicsAt + 1] : undefined;
const bagInfo = flags.includes("--bag-info");
const fail = (m) => { console.error(`FAIL: ${file}: ${m}`); process.exit(1); };
const decompressHandlers = {
  zstd: (buf, size) => zstdDecompress(buf, new Uint8Array(Number(size))),
  lz4: (buf, size) => Uint8Array.from(lz4.decompress(buf, Number(size))),
};
const bytes = new Uint8Array(fs.readFileSync(file));
const decoder = new TextDecoder();

// A schema as its encoding says: a JSON schema parses as JSON, a ros2msg
// one by rosmsg (and gives the CDR reader of its messages).
const readers = new Map();  // schema id -> MessageReader
const schemaNames = new Map();  // schema id -> name
function checkSchema(sc) {
  schemaNames.set(sc.id, sc.name);
  if (sc.encoding === "jsonschema") return JSON.parse(decoder.decode(sc.data));
  if (sc.encoding !== "ros2msg") fail(`schema ${sc.name}: encoding ${sc.encoding}`);
  try {
    readers.set(sc.id, new MessageReader(parseMsg(decoder.decode(sc.data), { ros2: true })));
  } catch (e) {
    fail(`schema ${sc.name}: rosmsg: ${e.message}`);
  }
}

// A /scans message, by its channel's encoding: { seq, t_ns, flags, channels, samples }.
function scanBlock(m, ch) {
  if (ch.messageEncoding === "json") {
    const j = JSON.parse(decoder.decode(m.data));
    if (j.seq.length !== j.n) fail(`a /scans message with n ${j.n} and ${j.seq.length} sequence numbers`);
    const channels = Object.keys(j.values);
    const samples = [];
    for (let i = 0; i < j.n; i++) for (const c of channels) samples.push(j.values[c][i]);
    return { seq: j.seq, t_ns: j.t_ns.map(String), flags: j.flags, channels, samples };
  }
  if (ch.messageEncoding !== "cdr" || !readers.has(ch.schemaId)) fail(`/scans in ${ch.messageEncoding} without a ros2msg schema`);
  let b;
  try {
    b = readers.get(ch.schemaId).readMessage(m.data);
  } catch (e) {
    fail(`a /scans message: rosmsg2-serialization: ${e.message}`);
  }
  const n = b.seq.length;
  if (b.t_ns.length !== n || b.flags.length !== n || b.samples.length !== n * b.channels.length)
    fail(`a /scans message of ${n} scans with ${b.t_ns.length} stamps, ${b.flags.length} flags, ${b.samples.length} samples`);
  return { seq: Array.from(b.seq, Number), t_ns: Array.from(b.t_ns, String), flags: Array.from(b.flags),
    channels: b.channels, samples: Array.from(b.samples) };
}

// The scans' channel: the ScanBlock schema's, or the JSON layout's /scans.
const isScans = (ch) => schemaNames.get(ch.schemaId) === "strainflow_msgs/msg/ScanBlock" ||
  (ch.topic === "/scans" && ch.messageEncoding === "json");
// Integers as numbers (int64 fields decode as BigInt), typed arrays as arrays.
const plain = (v) => JSON.parse(JSON.stringify(v, (k, x) =>
  typeof x === "bigint" ? Number(x) : ArrayBuffer.isView(x) ? Array.from(x) : x));

function summarise(messages, channels) {
  const topics = {};
  let seqs = [];
  const dump = { channels: null, seq: [], t_ns: [], flags: [], samples: [] };
  const decoded = {};
  for (const m of messages) {
    const ch = channels.get(m.channelId);
    const topic = ch.topic;
    topics[topic] = (topics[topic] || 0) + 1;
    if (!isScans(ch) && ch.messageEncoding === "cdr") {
      if (!readers.has(ch.schemaId)) fail(`${topic}: CDR without a ros2msg schema`);
      let msg;
      try {
        msg = readers.get(ch.schemaId).readMessage(m.data);
      } catch (e) {
        fail(`${topic} message ${m.sequence}: rosmsg2-serialization: ${e.message}`);
      }
      if (topicsPath) (decoded[topic] = decoded[topic] || []).push({ log_time: Number(m.logTime), message: plain(msg) });
    }
    if (isScans(ch)) {
      const b = scanBlock(m, channels.get(m.channelId));
      if (dump.channels && String(dump.channels) !== String(b.channels)) fail("/scans messages of different channels");
      dump.channels = b.channels;
      seqs = seqs.concat(b.seq);
      if (dumpPath) for (const k of ["seq", "t_ns", "flags", "samples"]) dump[k] = dump[k].concat(b[k]);
    }
  }
  if (dumpPath) fs.writeFileSync(dumpPath, JSON.stringify(dump));
  if (topicsPath) fs.writeFileSync(topicsPath, JSON.stringify(decoded));
  let gaps = 0;
  for (let i = 1; i < seqs.length; i++) {
    if (seqs[i] <= seqs[i - 1]) fail(`/scans seq ${seqs[i]} after ${seqs[i - 1]}`);
    gaps += seqs[i] - seqs[i - 1] - 1;
  }
  const encodings = {};
  for (const ch of channels.values()) encodings[ch.topic] = ch.messageEncoding;
  return { topics, encodings, scans: seqs.length, first: seqs[0], last: seqs[seqs.length - 1], gaps };
}

// The stream reader: every record front to back.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const streamed = [], streamChannels = new Map();
let rec;
try {
  while ((rec = stream.nextRecord())) {
    if (rec.type === "Schema") checkSchema(rec);
    if (rec.type === "Channel") streamChannels.set(rec.id, rec);
    if (rec.type === "Message") streamed.push(rec);
  }
} catch (e) {
  fail(`stream reader: ${e.message}`);
}
const s = summarise(streamed, streamChannels);
s.complete = stream.done();
if (streamOnly) {
  if (expectScans !== undefined && s.scans < expectScans) fail(`${s.scans} scans, expected at least ${expectScans}`);
  console.log(JSON.stringify(s));
  process.exit(0);
}
if (!s.complete) fail("the stream reader did not reach a valid footer");

// The indexed reader: summary, chunk indexes, message indexes.
const readable = { size: async () => BigInt(bytes.length), read: async (off, n) => bytes.subarray(Number(off), Number(off + n)) };
let reader;
try {
  reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
} catch (e) {
  fail(`indexed reader: ${e.message}`);
}
for (const sc of reader.schemasById.values()) checkSchema(sc);
const indexed = [];
for await (const m of reader.readMessages({ validateCrcs: true })) indexed.push(m);
if (indexed.length !== streamed.length) fail(`indexed reader found ${indexed.length} messages, stream reader ${streamed.length}`);
// The same messages (the indexed reader orders by log time; compare as sets of channel+sequence).
const key = (m) => `${m.channelId}/${m.sequence}/${m.logTime}`;
const seen = new Set(streamed.map(key));
for (const m of indexed) if (!seen.has(key(m))) fail(`indexed message ${key(m)} not in the stream`);
const st = reader.statistics;
if (!st) fail("no Statistics record");
if (Number(st.messageCount) !== streamed.length) fail(`statistics say ${st.messageCount} messages, the data has ${streamed.length}`);
if (st.chunkCount !== reader.chunkIndexes.length) fail(`statistics say ${st.chunkCount} chunks, ${reader.chunkIndexes.length} chunk indexes`);
for (const [ch, n] of st.channelMessageCounts) {
  const got = streamed.filter((m) => m.channelId === ch).length;
  if (Number(n) !== got) fail(`statistics: channel ${ch} ${n} messages, the data has ${got}`);
}
let minT, maxT;
for (const m of streamed) {
  if (minT === undefined || m.logTime < minT) minT = m.logTime;
  if (maxT === undefined || m.logTime > maxT) maxT = m.logTime;
}
if (streamed.length && (st.messageStartTime !== minT || st.messageEndTime !== maxT)) fail("statistics' time range is not the messages'");
for (const ci of reader.chunkIndexes) {
  if (ci.messageStartTime > ci.messageEndTime) fail("a chunk index's time range is backwards");
}
// Per topic through the index, as a viewer asks for one.
for (const topic of Object.keys(s.topics)) {
  let n = 0;
  for await (const _ of reader.readMessages({ topics: [topic] })) n++;
  if (n !== s.topics[topic]) fail(`topic ${topic}: ${n} by the index, ${s.topics[topic]} in the data`);
}
const md = [];
let bag;
for await (const m of reader.readMetadata()) {
  md.push(m.name);
  if (m.name === "rosbag2")
    bag = YAML.parse(m.metadata.get("serialized_metadata"), { intAsBigInt: true }).rosbag2_bagfile_information;
}
// A ROS 2 bag, as rosbag2 reads one.
if (reader.header.profile === "ros2") {
  for (const ch of reader.channelsById.values()) {
    if (ch.messageEncoding !== "cdr") fail(`profile ros2, channel ${ch.topic} in ${ch.messageEncoding}`);
    const q = ch.metadata.get("offered_qos_profiles");
    if (!q) fail(`profile ros2, channel ${ch.topic} without offered_qos_profiles`);
    const p = YAML.parse(q);
    if (!Array.isArray(p) || p.length !== 1 || p[0].history !== 1 || !(p[0].depth > 0) || p[0].durability !== 2 ||
        ![1, 2].includes(p[0].reliability))
      fail(`${ch.topic}: offered_qos_profiles ${q}`);
  }
  if (!bag) fail("profile ros2 without the metadata rosbag2");
  if (bag.storage_identifier !== "mcap" || Number(bag.message_count) !== streamed.length)
    fail(`rosbag2 metadata: storage ${bag.storage_identifier}, ${bag.message_count} messages (the file has ${streamed.length})`);
  const listed = new Map(bag.topics_with_message_count.map((t) => [t.topic_metadata.name, t]));
  for (const ch of reader.channelsById.values()) {
    const t = listed.get(ch.topic);
    if (!t || t.topic_metadata.type !== schemaNames.get(ch.schemaId) || t.topic_metadata.serialization_format !== "cdr" ||
        Number(t.message_count) !== (s.topics[ch.topic] || 0) || t.topic_metadata.offered_qos_profiles !== ch.metadata.get("offered_qos_profiles"))
      fail(`rosbag2 metadata: topic ${ch.topic} not as the file has it: ${JSON.stringify(t)}`);
  }
  if (listed.size !== reader.channelsById.size) fail("rosbag2 metadata lists topics the file has not");
  if (streamed.length && (BigInt(bag.starting_time.nanoseconds_since_epoch) !== minT ||
      BigInt(bag.duration.nanoseconds) !== maxT - minT)) fail("rosbag2 metadata: start or duration not the messages'");
}
if (bagInfo) {
  // `ros2 bag info`'s layout, from this reader's own count.
  const sec = (ns) => (Number(ns) / 1e9).toFixed(9);
  const date = (ns) => new Date(Number(ns / 1000000n)).toUTCString();
  const lines = [
    `Files:             ${file.split("/").pop()}`,
    `Bag size:          ${(bytes.length / 1048576).toFixed(1)} MiB`,
    `Storage id:        mcap`,
    `Duration:          ${sec(maxT - minT)}s`,
    `Start:             ${date(minT)} (${sec(minT)})`,
    `End:               ${date(maxT)} (${sec(maxT)})`,
    `Messages:          ${streamed.length}`,
  ];
  const chans = [...reader.channelsById.values()].sort((a, b) => a.topic.localeCompare(b.topic));
  chans.forEach((ch, i) => lines.push(`${i ? "                   " : "Topic information: "}Topic: ${ch.topic} | ` +
    `Type: ${schemaNames.get(ch.schemaId)} | Count: ${s.topics[ch.topic] || 0} | Serialization Format: ${ch.messageEncoding}`));
  console.log(lines.join("\n"));
  process.exit(0);
}
const att = [];
for await (const a of reader.readAttachments({ validateCrcs: true })) att.push(a.name);
s.metadata = md;
s.attachments = att;
s.chunks = reader.chunkIndexes.length;
if (expectScans !== undefined && s.scans !== expectScans) fail(`${s.scans} scans, expected ${expectScans}`);
console.log(JSON.stringify(s));
