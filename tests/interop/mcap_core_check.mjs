// Reads a stewart-recorder MCAP file with the MCAP reference library for TypeScript
// (@mcap/core, from the npm registry) and checks it against what stewart-telemetry says the
// recorder wrote: schemas, channels, message counts, the run metadata, and one PlatformState
// decoded from its protobuf bytes here (a wire-format decoder of its own, independent of ours).
//
// Usage: node mcap_core_check.mjs FILE.mcap SUMMARY.json STATES.csv
// Exits 0 when everything agrees, 1 with the first disagreement otherwise.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { open, readFile } from "node:fs/promises";

// unindexed-ok: the file may end without a summary (a recording cut short by a full disk,
// where the summary did not fit: DataEnd and a bare footer); then the indexed reader's checks
// are made on what the streaming reader reads.
const [file, summaryPath, csvPath, mode] = process.argv.slice(2);
const fail = (msg) => {
  console.error(`mcap_core_check: ${msg}`);
  process.exit(1);
};
const expectEq = (what, got, want) => {
  if (got !== want) fail(`${what}: @mcap/core read ${got}, stewart-telemetry says ${want}`);
};

// Protobuf wire format: varints, 64-bit, length-delimited and 32-bit fields.
function* fields(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  let i = 0;
  const varint = () => {
    let v = 0n, shift = 0n;
    for (;;) {
      if (i >= bytes.length) fail("protobuf: varint past the end");
      const b = bytes[i++];
      v |= BigInt(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
      shift += 7n;
    }
  };
  while (i < bytes.length) {
    const key = varint();
    const number = Number(key >> 3n), wire = Number(key & 7n);
    if (wire === 0) yield { number, wire, value: varint() };
    else if (wire === 1) { yield { number, wire, value: view.getFloat64(i, true) }; i += 8; }
    else if (wire === 2) {
      const len = Number(varint());
      yield { number, wire, value: bytes.subarray(i, i + len) };
      i += len;
    } else if (wire === 5) { yield { number, wire, value: view.getUint32(i, true) }; i += 4; }
    else fail(`protobuf: wire type ${wire}`);
  }
}
const packedDoubles = (b) => {
  const v = new DataView(b.buffer, b.byteOffset, b.byteLength);
  return Array.from({ length: b.byteLength / 8 }, (_, k) => v.getFloat64(8 * k, true));
};
const text = (b) => new TextDecoder().decode(b);

const summary = JSON.parse(await readFile(summaryPath, "utf8"));
const handle = await open(file, "r");
const size = BigInt((await handle.stat()).size);
const readable = {
  size: async () => size,
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    await handle.read(buf, 0, Number(length), Number(offset));
    return buf;
  },
};

// The streaming reader over the whole file (data section and chunk CRCs checked): what every
// file must give.
const stream = new McapStreamReader({ validateCrcs: true });
stream.append(await readFile(file));
let streamed = 0, sawFooter = false, summaryStart = 0n;
const streamChannels = new Map(), streamSchemas = new Map(), streamCounts = new Map();
let streamState, streamStates = 0, streamMetadata;
for (let r; (r = stream.nextRecord()); ) {
  if (r.type === "Channel") streamChannels.set(r.id, r);
  if (r.type === "Schema") streamSchemas.set(r.id, r);
  if (r.type === "Message") {
    ++streamed;
    streamCounts.set(r.channelId, (streamCounts.get(r.channelId) ?? 0) + 1);
    if (streamChannels.get(r.channelId)?.topic === "stewart_platform_state" && streamStates++ === 100)
      streamState = r;
  }
  if (r.type === "Metadata" && r.name === "stewart_run") streamMetadata = r;
  if (r.type === "Footer") {
    sawFooter = true;
    summaryStart = r.summaryStart;
  }
}
expectEq("messages streamed", streamed, summary.file.messages);
if (!sawFooter || !stream.done()) fail("the streaming reader did not reach the footer");

// 1. The indexed reader: footer, summary, chunk indexes and message indexes (or, for a file
// without a summary where that is allowed, the same from the stream).
const indexed = summaryStart !== 0n || mode !== "unindexed-ok";
let reader;
const counts = new Map();
let state, statesSeen = 0;  // the 101st state: early ones hold many proto3 defaults
let metadata;
if (indexed) {
  reader = await McapIndexedReader.Initialize({ readable });
  expectEq("chunk indexes", reader.chunkIndexes.length, summary.file.chunks);
  expectEq("statistics.messageCount", reader.statistics?.messageCount, BigInt(summary.file.messages));
  expectEq("channels", reader.channelsById.size, summary.channels.length);
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    counts.set(m.channelId, (counts.get(m.channelId) ?? 0) + 1);
    const topic = reader.channelsById.get(m.channelId).topic;
    if (topic === "stewart_platform_state" && statesSeen++ === 100) state = m;
  }
  for await (const m of reader.readMetadata({ name: "stewart_run" })) metadata = m;
} else {
  console.log(`mcap_core_check: ${file}: no summary (cut short); checked from the stream`);
  expectEq("channels", streamChannels.size, summary.channels.length);
  for (const [id, n] of streamCounts) counts.set(id, n);
  state = streamState;
  metadata = streamMetadata;
}
const channelsById = indexed ? reader.channelsById : streamChannels;
const schemasById = indexed ? reader.schemasById : streamSchemas;
for (const ch of summary.channels) {
  const c = channelsById.get(ch.id);
  if (!c) fail(`channel ${ch.id} (${ch.topic}) missing`);
  expectEq(`channel ${ch.id} topic`, c.topic, ch.topic);
  expectEq(`channel ${ch.id} encoding`, c.messageEncoding, ch.message_encoding);
  const sc = schemasById.get(c.schemaId);
  if (!sc) fail(`schema ${c.schemaId} missing`);
  expectEq(`schema of ${ch.topic}`, sc.name, ch.schema_name);
  expectEq(`schema encoding of ${ch.topic}`, sc.encoding, ch.schema_encoding);
  // The schema is a FileDescriptorSet: file { name = "stewart.proto", package = "stewart.msg" }.
  const fileDesc = [...fields(sc.data)].find((f) => f.number === 1);
  if (!fileDesc) fail(`schema ${sc.name} holds no FileDescriptorProto`);
  const props = Object.fromEntries([...fields(fileDesc.value)].filter((f) => f.wire === 2 && f.number <= 2).map((f) => [f.number, text(f.value)]));
  expectEq(`schema ${sc.name} file`, props[1], "stewart.proto");
  expectEq(`schema ${sc.name} package`, props[2], "stewart.msg");
  expectEq(`messages on ${ch.topic}`, counts.get(ch.id) ?? 0, ch.messages);
}
if (!metadata || !metadata.metadata.get("config_toml")) fail("no stewart_run metadata with config_toml");

// 2. One PlatformState decoded, against the CSV export of that topic (the row of its seq).
if (!state) fail("fewer than 101 stewart_platform_state messages");
// proto3 leaves zero-valued fields out of the bytes: zero is their value.
const decoded = { platform_id: 0, seq: 0, platform_time: 0, pose: [] };
for (const f of fields(state.data)) {
  if (f.number === 1) decoded.platform_id = Number(f.value);
  if (f.number === 2) decoded.seq = Number(f.value);
  if (f.number === 4) decoded.platform_time = f.value;
  if (f.number === 5) decoded.pose = f.wire === 2 ? packedDoubles(f.value) : [...decoded.pose, f.value];
}
const [header, ...rows] = (await readFile(csvPath, "utf8")).split("\n");
const names = header.split(",");
const row = rows.map((r) => r.split(",")).find((r) => Number(r[names.indexOf("seq")]) === decoded.seq);
if (!row) fail(`state seq ${decoded.seq} is not in the CSV export`);
const col = Object.fromEntries(names.map((h, k) => [h, row[k]]));
expectEq("state platform_id", decoded.platform_id, Number(col.platform_id));
expectEq("state seq = MCAP sequence", state.sequence, decoded.seq);
expectEq("state platform_time", decoded.platform_time, Number(col.platform_time));
if (decoded.pose.length !== 6) fail(`state pose has ${decoded.pose.length} values`);
["x", "y", "z", "roll", "pitch", "yaw"].forEach((a, k) =>
  expectEq(`state pose_${a}`, decoded.pose[k], Number(col[`pose_${a}`])));

await handle.close();
console.log(`mcap_core_check: ${file}: ${streamed} messages` +
            (indexed ? ` in ${reader.chunkIndexes.length} chunks` : "") +
            ` on ${streamChannels.size} channels agree with stewart-telemetry (@mcap/core)`);
