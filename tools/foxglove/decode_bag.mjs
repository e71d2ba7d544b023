// Decode a rosbag2 MCAP bag with the libraries Foxglove uses to open it, topic by topic.
//
// Usage: node tools/foxglove/decode_bag.mjs BAG_DIR_OR_MCAP [--values N|all] [--topic T ...]
//
// Opens the .mcap with @mcap/nodejs FileHandleReadable + @mcap/core McapIndexedReader
// (decompression handlers from @mcap/support), parses each channel's schema with
// @foxglove/rosmsg parse(text, {ros2: true}), decodes every message with
// @foxglove/rosmsg2-serialization MessageReader, chunk CRCs validated. Prints one JSON
// document: per topic the type, message count, decoded count, the first error and, with
// --values, the first N (or all) decoded messages with their log times (nanoseconds as
// strings). Exit status: 0 every message of every topic decoded, 1 a schema or a message did
// not decode (the JSON names the topic and the error), 2 bad arguments or unreadable file.
import { open, readdir, stat } from "node:fs/promises";
import path from "node:path";

import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";

function usage(message) {
  process.stderr.write(`decode_bag: error: ${message}\n`);
  process.stderr.write("usage: decode_bag.mjs BAG_DIR_OR_MCAP [--values N|all] [--topic T ...]\n");
  process.exit(2);
}

function parseArgs(argv) {
  const options = { bag: undefined, values: 0, topics: [] };
  for (let i = 0; i < argv.length; i++) {
    const arg = argv[i];
    if (arg === "--values") {
      const value = argv[++i];
      if (value === "all") options.values = Infinity;
      else if (/^\d+$/.test(value ?? "")) options.values = Number(value);
      else usage(`--values takes a count or "all", not ${value}`);
    } else if (arg === "--topic") {
      if (argv[i + 1] === undefined) usage("--topic needs a topic name");
      options.topics.push(argv[++i]);
    } else if (arg.startsWith("--")) {
      usage(`unknown option ${arg}`);
    } else if (options.bag === undefined) {
      options.bag = arg;
    } else {
      usage(`unexpected argument ${arg}`);
    }
  }
  if (options.bag === undefined) usage("no bag given");
  return options;
}

async function mcapPath(bag) {
  let info;
  try {
    info = await stat(bag);
  } catch {
    usage(`no bag at ${bag}`);
  }
  if (!info.isDirectory()) return bag;
  const files = (await readdir(bag)).filter((name) => name.endsWith(".mcap")).sort();
  if (files.length !== 1) usage(`${bag} holds ${files.length} .mcap files, expected 1`);
  return path.join(bag, files[0]);
}

// JSON of decoded values: BigInt as string, typed arrays as arrays, non-finite numbers as text.
function jsonValue(_key, value) {
  if (typeof value === "bigint") return value.toString();
  if (ArrayBuffer.isView(value)) return Array.from(value, (x) => jsonValue("", x));
  if (typeof value === "number" && !Number.isFinite(value)) return String(value);
  return value;
}

function topicEntry(channel, schema) {
  return {
    type: schema?.name ?? "",
    schema_encoding: schema?.encoding ?? "",
    message_encoding: channel.messageEncoding,
    count: 0,
    decoded: 0,
    first_log_time: null,
    last_log_time: null,
    error: null,
    values: [],
  };
}

function readerFor(schema) {
  if (schema === undefined) throw new Error("channel has no schema");
  if (schema.encoding !== "ros2msg") throw new Error(`schema encoding ${schema.encoding}`);
  const text = new TextDecoder().decode(schema.data);
  return new MessageReader(parse(text, { ros2: true }));
}

async function decode(file, options) {
  const handle = await open(file, "r");
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle),
      decompressHandlers: await loadDecompressHandlers(),
    });
    const topics = {};
    const readers = new Map();
    for (const [id, channel] of reader.channelsById) {
      if (options.topics.length && !options.topics.includes(channel.topic)) continue;
      const schema = reader.schemasById.get(channel.schemaId);
      const entry = topicEntry(channel, schema);
      topics[channel.topic] = entry;
      try {
        readers.set(id, readerFor(schema));
      } catch (error) {
        entry.error = `schema: ${error.message}`;
      }
    }
    const missing = options.topics.filter((topic) => !(topic in topics));
    if (missing.length) usage(`${file} has no topic ${missing.join(", ")}`);
    const wanted = options.topics.length ? options.topics : undefined;
    for await (const message of reader.readMessages({ topics: wanted, validateCrcs: true })) {
      const channel = reader.channelsById.get(message.channelId);
      const entry = topics[channel.topic];
      entry.count += 1;
      const logTime = message.logTime.toString();
      entry.first_log_time ??= logTime;
      entry.last_log_time = logTime;
      const messageReader = readers.get(message.channelId);
      if (messageReader === undefined) continue;
      try {
        const value = messageReader.readMessage(message.data);
        entry.decoded += 1;
        if (entry.values.length < options.values) {
          entry.values.push({ log_time: logTime, message: value });
        }
      } catch (error) {
        entry.error ??= `message at log time ${logTime}: ${error.message}`;
      }
    }
    const ok = Object.values(topics).every((t) => t.error === null && t.decoded === t.count);
    return { file, crc_validated: true, ok, statistics_message_count:
      reader.statistics?.messageCount?.toString() ?? null, topics };
  } finally {
    await handle.close();
  }
}

const options = parseArgs(process.argv.slice(2));
const file = await mcapPath(options.bag);
let result;
try {
  result = await decode(file, options);
} catch (error) {
  process.stderr.write(`decode_bag: error: ${file}: ${error.message}\n`);
  process.exit(2);
}
process.stdout.write(JSON.stringify(result, jsonValue) + "\n");
process.exitCode = result.ok ? 0 : 1;
