// Independent reader check: decode a dcm_walking bag the way Foxglove does
// (@mcap/core + @mcap/support decompress handlers + @foxglove/rosmsg + @foxglove/rosmsg2-serialization).
//
// usage: node read_bag.mjs FILE.mcap [--stream]
//   default:  McapIndexedReader (summary + chunk indexes, what Foxglove uses for local files), CRCs validated
//   --stream: McapStreamReader (sequential, no summary needed), CRCs validated
// prints one JSON object: {mode, profile, topics: {name: {type, schemaEncoding, messageEncoding,
// count, first}}, compression: [...], messages}
import { open } from "node:fs/promises";
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse as parseMsgDef } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const args = process.argv.slice(2);
const file = args.find((a) => !a.startsWith("--"));
const stream = args.includes("--stream");
if (!file) {
  console.error("usage: node read_bag.mjs FILE.mcap [--stream]");
  process.exit(2);
}

const decompressHandlers = await loadDecompressHandlers();
const readers = new Map(); // schema id -> MessageReader
const out = { mode: stream ? "stream" : "indexed", profile: "", topics: {}, compression: [], messages: 0 };
const channels = new Map();
const schemas = new Map();

function readerFor(schema) {
  let r = readers.get(schema.id);
  if (!r) {
    if (schema.encoding !== "ros2msg") throw new Error(`unexpected schema encoding ${schema.encoding}`);
    const text = new TextDecoder().decode(schema.data);
    r = new MessageReader(parseMsgDef(text, { ros2: true }));
    readers.set(schema.id, r);
  }
  return r;
}

function summarize(msg) {
  // JSON-safe (BigInt, typed arrays), truncated long strings/arrays.
  return JSON.parse(
    JSON.stringify(msg, (_k, v) => {
      if (typeof v === "bigint") return v.toString();
      if (ArrayBuffer.isView(v)) return Array.from(v).slice(0, 8);
      if (Array.isArray(v)) return v.slice(0, 8);
      if (typeof v === "string" && v.length > 80) return v.slice(0, 80) + "...";
      return v;
    }),
  );
}

function onMessage(channel, schema, message) {
  const t = out.topics[channel.topic];
  const decoded = readerFor(schema).readMessage(message.data);
  t.count += 1;
  if (t.first === undefined) t.first = summarize(decoded);
  out.messages += 1;
}

function onChannel(channel) {
  const schema = schemas.get(channel.schemaId);
  out.topics[channel.topic] ??= {
    type: schema ? schema.name : "",
    schemaEncoding: schema ? schema.encoding : "",
    messageEncoding: channel.messageEncoding,
    offeredQos: channel.metadata.get("offered_qos_profiles") ?? "",
    count: 0,
  };
}

if (!stream) {
  const fh = await open(file, "r");
  const readable = {
    size: async () => BigInt((await fh.stat()).size),
    read: async (offset, size) => {
      const buf = new Uint8Array(Number(size));
      await fh.read(buf, 0, Number(size), Number(offset));
      return buf;
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  out.profile = reader.header.profile;
  for (const s of reader.schemasById.values()) schemas.set(s.id, s);
  for (const c of reader.channelsById.values()) {
    channels.set(c.id, c);
    onChannel(c);
  }
  out.compression = [...new Set(reader.chunkIndexes.map((c) => c.compression))];
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const c = channels.get(m.channelId);
    onMessage(c, schemas.get(c.schemaId), m);
  }
  await fh.close();
} else {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true, includeChunks: true });
  reader.append(new Uint8Array(await readFile(file)));
  const comp = new Set();
  for (let rec; (rec = reader.nextRecord()); ) {
    if (rec.type === "Header") out.profile = rec.profile;
    else if (rec.type === "Schema") schemas.set(rec.id, rec);
    else if (rec.type === "Channel") {
      channels.set(rec.id, rec);
      onChannel(rec);
    } else if (rec.type === "Chunk") comp.add(rec.compression);
    else if (rec.type === "Message") {
      const c = channels.get(rec.channelId);
      onMessage(c, schemas.get(c.schemaId), rec);
    }
  }
  out.compression = [...comp];
  out.done = reader.done();
}
console.log(JSON.stringify(out, null, 1));
