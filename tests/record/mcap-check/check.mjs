// Independent check of MCAP files with @mcap/core (not chorus's reader): for each file, the
// indexed reader (summary, chunk indexes, message indexes, CRCs validated) and the stream
// reader (every record in order, chunk CRCs) must agree with each other and with the file's
// statistics. Prints one JSON line per file; exit 0 when every file passes, 1 otherwise.
// Usage: node check.mjs [--allow-truncated] FILE...
//   --allow-truncated: a file without a summary is read with the stream reader up to where it
//   ends (a recorder killed with -9); its count is printed with "truncated": true.
import { open } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";

await zstd.isLoaded;
await lz4.isLoaded;
const decompressHandlers = {
  zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
  lz4: (buffer, size) => lz4(buffer, Number(size)),
};

function readableOf(handle, size) {
  return {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const out = new Uint8Array(Number(length));
      await handle.read(out, 0, Number(length), Number(offset));
      return out;
    },
  };
}

async function streamCount(bytes) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const channels = new Map();
  const topics = {};
  let messages = 0, chunks = 0, error = null, footer = false;
  try {
    for (let record; (record = reader.nextRecord()); ) {
      if (record.type === "Channel") channels.set(record.id, record.topic);
      if (record.type === "Message") {
        messages++;
        const topic = channels.get(record.channelId);
        topics[topic] = (topics[topic] ?? 0) + 1;
      }
      if (record.type === "Footer") footer = true;
    }
  } catch (e) {
    error = String(e.message ?? e);
  }
  return { messages, topics, error, footer, done: reader.done() };
}

async function indexedCount(handle, size, bytes) {
  const reader = await McapIndexedReader.Initialize({ readable: readableOf(handle, size), decompressHandlers });
  const topics = {};
  let messages = 0;
  let lastTime = -1n;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    messages++;
    const topic = reader.channelsById.get(m.channelId).topic;
    topics[topic] = (topics[topic] ?? 0) + 1;
    if (m.logTime < lastTime) throw new Error(`messages out of log-time order at ${m.logTime}`);
    lastTime = m.logTime;
  }
  for (const ci of reader.chunkIndexes) {
    if (bytes[Number(ci.chunkStartOffset)] !== 0x06) throw new Error(`chunk index points at ${ci.chunkStartOffset}, no chunk there`);
    for (const [, offset] of ci.messageIndexOffsets)
      if (bytes[Number(offset)] !== 0x07) throw new Error(`message index offset ${offset} points at no message index`);
  }
  const stats = reader.statistics;
  if (!stats) throw new Error("no statistics record");
  if (stats.messageCount !== BigInt(messages)) throw new Error(`statistics count ${stats.messageCount} messages, read ${messages}`);
  if (stats.chunkCount !== reader.chunkIndexes.length) throw new Error(`statistics count ${stats.chunkCount} chunks, index has ${reader.chunkIndexes.length}`);
  return { messages, topics, chunks: reader.chunkIndexes.length, schemas: [...reader.schemasById.values()].map((s) => [s.name, s.encoding]),
           encodings: [...new Set([...reader.channelsById.values()].map((c) => c.messageEncoding))] };
}

async function check(path, allowTruncated) {
  const handle = await open(path, "r");
  try {
    const { size } = await handle.stat();
    const bytes = new Uint8Array(size);
    await handle.read(bytes, 0, size, 0);
    const stream = await streamCount(bytes);
    if (!stream.footer) {
      if (!allowTruncated) throw new Error(`no footer (truncated?): ${stream.error ?? "file ends early"}`);
      return { file: path, truncated: true, messages: stream.messages, topics: stream.topics, stream_error: stream.error };
    }
    if (stream.error) throw new Error(`stream reader: ${stream.error}`);
    const indexed = await indexedCount(handle, size, bytes);
    if (indexed.messages !== stream.messages) throw new Error(`indexed reader read ${indexed.messages} messages, stream reader ${stream.messages}`);
    return { file: path, truncated: false, ...indexed };
  } finally {
    await handle.close();
  }
}

const args = process.argv.slice(2);
const allowTruncated = args.includes("--allow-truncated");
const files = args.filter((a) => a !== "--allow-truncated");
if (files.length === 0) {
  console.error("usage: node check.mjs [--allow-truncated] FILE...");
  process.exit(2);
}
let failed = false;
for (const file of files) {
  try {
    console.log(JSON.stringify(await check(file, allowTruncated)));
  } catch (e) {
    failed = true;
    console.log(JSON.stringify({ file, error: String(e.message ?? e) }));
  }
}
process.exit(failed ? 1 : 0);
