// SPDX-License-Identifier: Apache-2.0
// An independent reader of the MCAP files strainflow writes: Foxglove's
// @mcap/core, its indexed reader (through the summary) and its stream
// reader (front to back, CRCs checked), with zstd (fzstd) and lz4 (lz4js).
//
//   node mcap_check.mjs FILE.mcap [--stream-only] [--expect-scans N]
//
// Prints one JSON line: per topic the message count, and for /scans the
// sequence numbers' first, last and count. Exit 1 with the reason on any
// disagreement: the indexed reader and the stream reader must find the same
// messages, the statistics and chunk indexes must agree with the data, and
// every schema must parse as JSON.
import fs from "node:fs";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress as zstdDecompress } from "fzstd";
import lz4 from "lz4js";

const [file, ...flags] = process.argv.slice(2);
const streamOnly = flags.includes("--stream-only");
const expectAt = flags.indexOf("--expect-scans");
const expectScans = expectAt >= 0 ? Number(flags[expectAt + 1]) : undefined;
const fail = (m) => { console.error(`FAIL: ${file}: ${m}`); process.exit(1); };
const decompressHandlers = {
  zstd: (buf, size) => zstdDecompress(buf, new Uint8Array(Number(size))),
  lz4: (buf, size) => Uint8Array.from(lz4.decompress(buf, Number(size))),
};
const bytes = new Uint8Array(fs.readFileSync(file));
const decoder = new TextDecoder();

function summarise(messages, channels) {
  const topics = {};
  let seqs = [];
  for (const m of messages) {
    const topic = channels.get(m.channelId).topic;
    topics[topic] = (topics[topic] || 0) + 1;
    if (topic === "/scans") {
      const j = JSON.parse(decoder.decode(m.data));
      if (j.seq.length !== j.n) fail(`a /scans message with n ${j.n} and ${j.seq.length} sequence numbers`);
      seqs = seqs.concat(j.seq);
    }
  }
  let gaps = 0;
  for (let i = 1; i < seqs.length; i++) {
    if (seqs[i] <= seqs[i - 1]) fail(`/scans seq ${seqs[i]} after ${seqs[i - 1]}`);
    gaps += seqs[i] - seqs[i - 1] - 1;
  }
  return { topics, scans: seqs.length, first: seqs[0], last: seqs[seqs.length - 1], gaps };
}

// The stream reader: every record front to back.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const streamed = [], streamChannels = new Map();
let rec;
try {
  while ((rec = stream.nextRecord())) {
    if (rec.type === "Schema") JSON.parse(decoder.decode(rec.data));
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
for (const sc of reader.schemasById.values()) JSON.parse(decoder.decode(sc.data));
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
for await (const m of reader.readMetadata()) md.push(m.name);
const att = [];
for await (const a of reader.readAttachments({ validateCrcs: true })) att.push(a.name);
s.metadata = md;
s.attachments = att;
s.chunks = reader.chunkIndexes.length;
if (expectScans !== undefined && s.scans !== expectScans) fail(`${s.scans} scans, expected ${expectScans}`);
console.log(JSON.stringify(s));
