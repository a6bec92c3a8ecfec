// The MCAP interoperability checks, with the official readers and writer (npm @mcap/core) and
// Foxglove's own OMG IDL decoder (@foxglove/omgidl-parser + @foxglove/omgidl-serialization).
// They share no code with idl/record/mcap. Driven by ctest (tests/integration/mcap):
//   node mcap_check.mjs brids-file BIN DIR   BIN write makes a file from real DDS samples;
//       both official readers accept it (every record, every CRC), every message decodes to
//       the values written.
//   node mcap_check.mjs torn BIN DIR         a brids_mcap writer killed mid-chunk: the stream
//       reader reads it up to the last whole chunk, as BIN dump --recover does.
//   node mcap_check.mjs js-file BIN DIR      a file of the official writer: BIN dump (brids_mcap)
//       reads exactly what was written.
//   node mcap_check.mjs recording FILE MANIFEST [--torn N]   a brids_recorder recording of a
//       distributed run (tests/integration/recorder): both official readers accept every record
//       and CRC, every channel has its omgidl schema, and per topic the messages decode to
//       exactly the values an independent DDS subscriber received (MANIFEST, JSON). --torn N: a
//       recorder killed mid-run; the stream reader reads N messages in whole chunks, each the
//       published value of its frame, in order.
// Exit 0 when every check holds, 1 otherwise (the failed check on stderr), 2 bad usage.
import assert from "node:assert/strict";
import { spawn, spawnSync } from "node:child_process";
import { mkdirSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { join } from "node:path";

import { crc32 } from "@foxglove/crc";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import zstd from "@foxglove/wasm-zstd";
import { McapIndexedReader, McapStreamReader, McapWriter, TempBuffer } from "@mcap/core";

await zstd.isLoaded;
const decompressHandlers = { zstd: (data, size) => zstd.decompress(data, Number(size)) };

// @foxglove/omgidl-serialization 1.0.3 (the newest) reads a sequence of structs without the
// DHEADER that XCDR2 puts before a sequence of non-primitive elements (XTypes 1.3, 7.4.3.5.3;
// Cyclone writes it), so it cannot decode these types. Checked to fail as described, so the
// check notices the day a release decodes them; their bytes are still compared.
// (EpisodeRecord is decoded by hand instead: decodeEpisodeRecordByHand.)
const KNOWN_DECODER_GAPS = new Map([
  ["brids::wire::EpisodeRecord", "sequence<AgentScore> scores"],
]);

// EpisodeRecord decoded by hand per XCDR2 (little endian, alignment at most 4, a DHEADER before
// every appendable struct and before a sequence of structs), to show the bytes are per the
// standard and carry the values written although the official decoder cannot read them.
function decodeEpisodeRecordByHand(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  assert.equal(view.getUint16(0, false), 0x0009, "XCDR2 little endian, delimited");
  let at = 4;
  const align = (n) => { at = 4 + Math.ceil((at - 4) / n) * n; };
  const u32 = () => { align(4); const v = view.getUint32(at, true); at += 4; return v; };
  const i32 = () => { align(4); const v = view.getInt32(at, true); at += 4; return v; };
  const f64 = () => { align(4); const v = view.getFloat64(at, true); at += 8; return v; };
  const u64 = () => { align(4); const v = view.getBigUint64(at, true); at += 8; return v.toString(); };
  const bool = () => view.getUint8(at++) !== 0;
  const seq = (f) => Array.from({ length: u32() }, f);
  const str = () => { const n = u32(); const s = new TextDecoder().decode(bytes.subarray(at, at + n - 1)); at += n; return s; };
  const end = u32() + at;  // the struct's DHEADER
  const r = { episode: u32(), arrived: bool(), arrival_frame: u32(), iterations: u32(),
    mean_insect_goal_distance_mm: f64(), live_agent_ids: seq(i32) };
  const scoresEnd = u32() + at;  // the sequence's DHEADER
  r.scores = seq(() => {
    const e = u32() + at;
    const s = { agent_id: i32(), score: f64(), weight: f64() };
    assert.equal(at, e, "AgentScore DHEADER");
    return s;
  });
  assert.equal(at, scoresEnd, "sequence<AgentScore> DHEADER");
  Object.assign(r, { strategy: str(), seed: u64(), absent_agent_ids: seq(i32), interrupted_attempts: u32() });
  const reasonsEnd = u32() + at;  // a sequence of strings has a DHEADER too (non-primitive elements)
  r.absent_reasons = seq(str);
  assert.equal(at, reasonsEnd, "sequence<string> DHEADER");
  assert.equal(at, end, "EpisodeRecord DHEADER");
  return r;
}

const hex = (bytes) => Buffer.from(bytes).toString("hex");
const text = new TextEncoder();

// Decoded values in the manifest's form: 64-bit integers as strings, arrays as plain arrays.
function normalize(v) {
  if (typeof v === "bigint") return v.toString();
  if (typeof v === "number" && !Number.isFinite(v)) return null;  // as the manifests write it
  if (ArrayBuffer.isView(v)) return Array.from(v, normalize);
  if (Array.isArray(v)) return v.map(normalize);
  if (v !== null && typeof v === "object") {
    return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, normalize(x)]));
  }
  return v;
}

function run(bin, args) {
  const r = spawnSync(bin, args, { encoding: "utf8", timeout: 60000 });
  if (r.status !== 0) throw new Error(`${bin} ${args.join(" ")}: exit ${r.status}: ${r.stderr}`);
  return r.stdout;
}

// Every record of the file through the stream reader (chunks included), with CRCs checked.
function streamRecords(bytes) {
  const reader = new McapStreamReader({ includeChunks: true, validateCrcs: true, decompressHandlers });
  reader.append(bytes);
  const records = [];
  for (let r; (r = reader.nextRecord()); ) records.push(r);
  return { records, done: reader.done() };
}

async function bridsFile(bin, dir) {
  return [await bridsFileOnce(bin, dir, false), await bridsFileOnce(bin, dir, true)].join("; ");
}

async function bridsFileOnce(bin, dir, compressed) {
  const file = join(dir, compressed ? "brids-zstd.mcap" : "brids.mcap");
  const manifestPath = join(dir, "brids.json");
  run(bin, ["write", ...(compressed ? ["--zstd"] : []), file, manifestPath]);
  const bytes = new Uint8Array(readFileSync(file));
  const manifest = JSON.parse(readFileSync(manifestPath, "utf8")).messages;
  assert.ok(manifest.length >= 15, "the writer recorded the samples");

  // The stream reader: every record parses, every chunk CRC holds, the file is whole.
  const { records, done } = streamRecords(bytes);
  assert.ok(done, "stream reader: the file ends with a footer and magic");
  const byType = (t) => records.filter((r) => r.type === t);
  assert.equal(byType("Header").length, 1);
  assert.ok(byType("Chunk").length >= 3, "several chunks");
  for (const c of byType("Chunk")) assert.equal(c.compression, compressed ? "zstd" : "");
  assert.equal(byType("Footer").length, 1);
  const dataEnd = byType("DataEnd");
  assert.equal(dataEnd.length, 1);
  const footer = byType("Footer")[0];
  // Data section CRC: every byte before the Data End record (13 bytes before the summary).
  const dataEndOffset = Number(footer.summaryStart) - 13;
  assert.equal(dataEnd[0].dataSectionCrc, crc32(bytes.subarray(0, dataEndOffset)), "data section CRC");
  assert.notEqual(footer.summaryCrc, 0, "the footer has a summary CRC");
  const streamMessages = byType("Message");
  assert.equal(streamMessages.length, manifest.length, "stream reader: message count");

  // The indexed reader: footer, summary (CRC checked), chunk indexes, chunks (CRC checked).
  const indexed = await McapIndexedReader.Initialize({ readable: new TempBuffer(bytes), decompressHandlers });
  assert.ok(indexed.chunkIndexes.length >= 3);
  assert.equal(indexed.statistics.messageCount, BigInt(manifest.length), "statistics");
  const meta = [];
  for await (const m of indexed.readMetadata({ name: "brids" })) meta.push(m);
  assert.equal(meta.length, 1);
  // The version the metadata names is the one the channels' schema (the IDL text) declares.
  const idl = new TextDecoder().decode([...indexed.schemasById.values()][0].data);
  const declared = /WIRE_SCHEMA_VERSION\s*=\s*(\d+)/.exec(idl);
  assert.ok(declared, "the schema declares WIRE_SCHEMA_VERSION");
  assert.equal(meta[0].metadata.get("wire_schema_version"), declared[1]);
  const decoders = new Map();
  for (const [id, channel] of indexed.channelsById) {
    const schema = indexed.schemasById.get(channel.schemaId);
    assert.ok(schema, `channel ${channel.topic} has its schema`);
    assert.equal(schema.encoding, "omgidl");
    assert.equal(channel.messageEncoding, "cdr");
    decoders.set(id, { topic: channel.topic, type: schema.name,
      reader: new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data))) });
  }
  const seen = [];
  const gaps = new Set();
  for await (const m of indexed.readMessages({ validateCrcs: true })) {
    const d = decoders.get(m.channelId);
    const want = manifest.find((x) => x.topic === d.topic && x.sequence === m.sequence);
    assert.ok(want, `message ${d.topic} #${m.sequence} was written`);
    assert.equal(d.type, want.type);
    assert.equal(m.logTime.toString(), want.log_time);
    assert.equal(m.publishTime.toString(), want.publish_time);
    assert.equal(hex(m.data), want.cdr, `${d.topic} #${m.sequence}: the bytes Cyclone carried`);
    if (KNOWN_DECODER_GAPS.has(d.type)) {
      assert.throws(() => d.reader.readMessage(m.data), RangeError,
        `${d.type}: the decoder gap (${KNOWN_DECODER_GAPS.get(d.type)}) is closed: update the list`);
      gaps.add(d.type);
      assert.deepEqual(decodeEpisodeRecordByHand(m.data), want.value,
        `${d.topic} #${m.sequence} decodes by hand to the values written`);
    } else {
      assert.deepEqual(normalize(d.reader.readMessage(m.data)), want.value,
        `${d.topic} #${m.sequence} decodes to the values written`);
    }
    seen.push(`${d.topic}#${m.sequence}`);
  }
  assert.equal(new Set(seen).size, manifest.length, "indexed reader: every message once");
  for (const m of streamMessages) {
    const d = decoders.get(m.channelId);
    const want = manifest.find((x) => x.topic === d.topic && x.sequence === m.sequence);
    assert.equal(hex(m.data), want.cdr);
  }
  return `${compressed ? "zstd" : "uncompressed"}: ${manifest.length} messages on ${decoders.size} channels in ${indexed.chunkIndexes.length} ` +
    `chunks; not decodable by @foxglove/omgidl-serialization: ${[...gaps].join(", ") || "none"}`;
}

async function torn(bin, dir) {
  const file = join(dir, "torn.mcap");
  const stallAt = 5000;  // inside the 4th chunk (1 KiB of records + its message index)
  const child = spawn(bin, ["torn", file, String(stallAt)], { stdio: ["ignore", "pipe", "inherit"] });
  const exited = new Promise((resolve) => child.on("exit", (code, signal) => resolve(signal ?? code)));
  await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error("the writer did not stall within 20 s")), 20000);
    let out = "";
    child.stdout.on("data", (d) => {
      out += d;
      if (out.includes("stalled")) { clearTimeout(timer); resolve(); }
    });
    child.on("exit", () => { clearTimeout(timer); reject(new Error("the writer exited: " + out)); });
  });
  child.kill("SIGKILL");
  assert.equal(await exited, "SIGKILL");
  const bytes = new Uint8Array(readFileSync(file));
  assert.equal(bytes.length, stallAt, "the killed writer left exactly the bytes it wrote");

  const { records, done } = streamRecords(bytes);
  assert.ok(!done, "a torn file has no footer");
  const messages = records.filter((r) => r.type === "Message");
  assert.ok(messages.length > 0);
  messages.forEach((m, i) => {
    assert.equal(m.sequence, i, "a prefix of what was written, in order");
    assert.equal(hex(m.data), hex(new Uint8Array(24).fill(i & 0xff)));
  });
  const chunks = records.filter((r) => r.type === "Chunk").length;
  assert.ok(chunks >= 3, `${chunks} whole chunks`);
  await assert.rejects(McapIndexedReader.Initialize({ readable: new TempBuffer(bytes) }),
    "the indexed reader refuses a file without summary");

  const recovered = JSON.parse(run(bin, ["dump", "--recover", file]));
  assert.equal(recovered.complete, false);
  assert.equal(recovered.chunk_count, chunks, "brids_mcap recovers the same whole chunks");
  assert.deepEqual(recovered.messages.map((m) => m.data), messages.map((m) => hex(m.data)));
  assert.equal(recovered.valid_bytes + recovered.dropped_bytes, stallAt);
  assert.ok(recovered.dropped_bytes < 1024 + 200, "less than one chunk dropped");
  assert.equal(bytes[recovered.valid_bytes], 0x06, "what was dropped is the torn chunk");
  return `${messages.length} messages in ${chunks} whole chunks, ${recovered.dropped_bytes} torn bytes dropped`;
}

async function jsFile(bin, dir) {
  return [await jsFileOnce(bin, dir, false), await jsFileOnce(bin, dir, true)].join("; ");
}

async function jsFileOnce(bin, dir, compressed) {
  const file = join(dir, compressed ? "js-zstd.mcap" : "js.mcap");
  const buffer = new TempBuffer();
  const compressChunk = compressed
    ? (data) => ({ compression: "zstd", compressedData: zstd.compress(data, 3) }) : undefined;
  const writer = new McapWriter({ writable: buffer, chunkSize: 300, compressChunk });
  await writer.start({ profile: "x-js", library: "mcap-js interop test" });
  const schemas = [
    { name: "test::A", encoding: "omgidl", data: text.encode("module test { struct A { int32 v; }; };") },
    { name: "test::B", encoding: "omgidl", data: text.encode("module test { struct B { string s; }; };") },
  ];
  const schemaIds = [];
  for (const s of schemas) schemaIds.push(await writer.registerSchema(s));
  const channels = [
    { schemaId: schemaIds[0], topic: "a", messageEncoding: "cdr", metadata: new Map([["k", "v"]]) },
    { schemaId: schemaIds[1], topic: "b", messageEncoding: "cdr", metadata: new Map() },
    { schemaId: 0, topic: "raw", messageEncoding: "x-bytes", metadata: new Map() },
  ];
  const channelIds = [];
  for (const c of channels) channelIds.push(await writer.registerChannel(c));
  const messages = [];
  for (let i = 0; i < 60; i++) {
    const m = { channelId: channelIds[i % 3], sequence: 1000 + i, logTime: 5000n + BigInt(i),
      publishTime: 4000n + BigInt(i), data: new Uint8Array(3 + (i % 11)).fill((i * 7) & 0xff) };
    await writer.addMessage(m);
    messages.push(m);
    if (i === 30) {
      await writer.addMetadata({ name: "mid", metadata: new Map([["at", "30"]]) });
      await writer.addAttachment({ name: "note.txt", logTime: 1n, createTime: 2n,
        mediaType: "text/plain", data: text.encode("an attachment brids_mcap skips") });
    }
  }
  await writer.end();
  writeFileSync(file, buffer.get());

  const want = {
    profile: "x-js", library: "mcap-js interop test",
    schemas: schemas.map((s, i) => ({ id: schemaIds[i], name: s.name, encoding: s.encoding, data: hex(s.data) })),
    channels: channels.map((c, i) => ({ id: channelIds[i], schema_id: c.schemaId, topic: c.topic,
      message_encoding: c.messageEncoding, metadata: Object.fromEntries(c.metadata) })),
    messages: messages.map((m) => ({ channel_id: m.channelId, sequence: m.sequence,
      log_time: m.logTime.toString(), publish_time: m.publishTime.toString(), data: hex(m.data) })),
    metadata: [{ name: "mid", metadata: { at: "30" } }],
  };
  const strip = ({ chunk_count, complete, valid_bytes, dropped_bytes, problem, ...rest }) => rest;
  const indexed = JSON.parse(run(bin, ["dump", file]));
  assert.ok(indexed.chunk_count >= 3, "several chunks");
  assert.deepEqual(strip(indexed), want, "brids_mcap ReadIndexed reads what @mcap/core wrote");
  const recovered = JSON.parse(run(bin, ["dump", "--recover", file]));
  assert.equal(recovered.complete, true, recovered.problem);
  assert.deepEqual(strip(recovered), want, "brids_mcap Recover reads what @mcap/core wrote");
  return `${compressed ? "zstd" : "uncompressed"}: ${messages.length} messages in ${indexed.chunk_count} chunks`;
}

// Decoders by channel id from the channels and schemas a reader found; checks each channel.
function channelDecoders(channelsById, schemasById) {
  const decoders = new Map();
  for (const [id, channel] of channelsById) {
    const schema = schemasById.get(channel.schemaId);
    assert.ok(schema, `channel ${channel.topic} has its schema`);
    assert.equal(schema.encoding, "omgidl", `${channel.topic}: schema encoding`);
    assert.equal(channel.messageEncoding, "cdr", `${channel.topic}: message encoding`);
    assert.match(schema.name, /^brids::wire::[A-Za-z]+$/, `${channel.topic}: schema name`);
    const reader = new MessageReader(schema.name, parseIDL(new TextDecoder().decode(schema.data)));
    const decode = (data) => {
      if (KNOWN_DECODER_GAPS.has(schema.name)) {
        assert.throws(() => reader.readMessage(data), RangeError,
          `${schema.name}: the decoder gap (${KNOWN_DECODER_GAPS.get(schema.name)}) is closed: update the list`);
        return normalize(decodeEpisodeRecordByHand(data));
      }
      return normalize(reader.readMessage(data));
    };
    decoders.set(id, { topic: channel.topic, type: schema.name, decode });
  }
  return decoders;
}

// A value as canonical JSON (keys sorted), so values compare as text.
function canonical(v) {
  if (Array.isArray(v)) return `[${v.map(canonical).join(",")}]`;
  if (v !== null && typeof v === "object") {
    return `{${Object.keys(v).sort().map((k) => `${JSON.stringify(k)}:${canonical(v[k])}`).join(",")}}`;
  }
  return JSON.stringify(v);
}

async function recording(file, manifestPath, torn, tornCount) {
  const bytes = new Uint8Array(readFileSync(file));
  const want = JSON.parse(readFileSync(manifestPath, "utf8")).topics;
  const { records, done } = streamRecords(bytes);
  const byType = (t) => records.filter((r) => r.type === t);
  assert.equal(byType("Header").length, 1);
  assert.equal(byType("Header")[0].profile, "x-brids");
  for (const c of byType("Chunk")) assert.equal(c.compression, "zstd", "chunks are zstd");
  const meta = byType("Metadata").filter((m) => m.name === "brids");
  assert.equal(meta.length, 1, "the brids metadata record");
  assert.ok(meta[0].metadata.get("config_text").includes("episode"), "the deployment config");
  assert.match(meta[0].metadata.get("wire_schema_fingerprint"), /^[0-9a-f]+$/);
  const schemas = new Map(byType("Schema").map((s) => [s.id, s]));
  const channels = new Map(byType("Channel").map((c) => [c.id, c]));
  const idl = new TextDecoder().decode([...schemas.values()][0].data);
  const declared = /WIRE_SCHEMA_VERSION\s*=\s*(\d+)/.exec(idl);
  assert.ok(declared, "the schema declares WIRE_SCHEMA_VERSION");
  assert.equal(meta[0].metadata.get("wire_schema_version"), declared[1]);
  const streamDecoders = channelDecoders(channels, schemas);
  const streamMessages = byType("Message");

  if (torn) {
    assert.ok(!done, "a killed recorder's file has no footer");
    await assert.rejects(McapIndexedReader.Initialize({ readable: new TempBuffer(bytes), decompressHandlers }),
      "the indexed reader refuses a file without summary");
    assert.equal(streamMessages.length, tornCount, "the same messages as brids_mcap Recover");
    const published = want["brids/pose"];
    let last = -1;
    for (const m of streamMessages) {
      const d = streamDecoders.get(m.channelId);
      assert.equal(d.topic, "brids/pose");
      const v = d.decode(m.data);
      assert.ok(v.frame > last, "in publication order");
      assert.deepEqual(v, published[v.frame], `pose of frame ${v.frame} as published`);
      last = v.frame;
    }
    return `${streamMessages.length} messages in ${byType("Chunk").length} whole chunks of a killed recorder`;
  }

  assert.ok(done, "stream reader: the file ends with a footer and magic");
  const footer = byType("Footer")[0];
  const dataEndOffset = Number(footer.summaryStart) - 13;
  assert.equal(byType("DataEnd")[0].dataSectionCrc, crc32(bytes.subarray(0, dataEndOffset)), "data section CRC");
  const indexed = await McapIndexedReader.Initialize({ readable: new TempBuffer(bytes), decompressHandlers });
  const total = Object.values(want).reduce((n, v) => n + v.length, 0);
  assert.equal(indexed.statistics.messageCount, BigInt(total), "statistics: as many as the subscriber received");
  assert.equal(streamMessages.length, total, "stream reader: message count");
  assert.ok(indexed.chunkIndexes.length >= 1);
  const decoders = channelDecoders(indexed.channelsById, indexed.schemasById);
  const got = new Map();
  for await (const m of indexed.readMessages({ validateCrcs: true })) {
    const d = decoders.get(m.channelId);
    assert.ok(m.logTime >= m.publishTime - 5_000_000_000n, `${d.topic}: log time is the receive time`);
    if (!got.has(d.topic)) got.set(d.topic, []);
    got.get(d.topic).push(canonical(d.decode(m.data)));
  }
  const topics = [...new Set([...got.keys(), ...Object.keys(want)])].sort();
  for (const topic of topics) {
    const g = (got.get(topic) ?? []).slice().sort();
    const w = (want[topic] ?? []).map(canonical).sort();
    assert.equal(g.length, w.length, `${topic}: messages in the file vs received by the subscriber`);
    g.forEach((x, i) => assert.equal(x, w[i], `${topic}: a decoded message differs from what the subscriber received`));
  }
  const gaps = [...new Set([...decoders.values()].map((d) => d.type).filter((t) => KNOWN_DECODER_GAPS.has(t)))];
  return `${total} messages on ${topics.length} topics (${decoders.size} channels) in ${indexed.chunkIndexes.length} zstd chunks ` +
    `equal to the subscriber's; decoded by hand (decoder gap): ${gaps.join(", ") || "none"}`;
}

const checks = { "brids-file": bridsFile, torn, "js-file": jsFile };
const [name, bin, dir, ...rest] = process.argv.slice(2);
if (name === "recording" && bin && dir) {
  const tornAt = rest.indexOf("--torn");
  try {
    console.log(`recording: ${await recording(bin, dir, tornAt >= 0, Number(rest[tornAt + 1]))}`);
    console.log("1 passed, 0 failed");
  } catch (e) {
    console.error(`recording: ${e.stack ?? e}`);
    console.log("0 passed, 1 failed");
    process.exit(1);
  }
  process.exit(0);
}
if (!checks[name] || !bin || !dir) {
  console.error("usage: node mcap_check.mjs brids-file|torn|js-file BIN SCRATCH_DIR | recording FILE MANIFEST [--torn N]");
  process.exit(2);
}
rmSync(dir, { recursive: true, force: true });
mkdirSync(dir, { recursive: true });
try {
  console.log(`${name}: ${await checks[name](bin, dir)}`);
  console.log("1 passed, 0 failed");
} catch (e) {
  console.error(`${name}: ${e.stack ?? e}`);
  console.log("0 passed, 1 failed");
  process.exit(1);
}
