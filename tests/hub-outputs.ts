// Reading what the hub put out: every number of a JSON value, and every message of an MCAP file (stock @mcap/core reader).
import { readFileSync } from 'node:fs';
import type { McapIndexedReader } from '@mcap/core';
import { parse } from '@foxglove/rosmsg';
import { MessageReader } from '@foxglove/rosmsg2-serialization';

/**
 * Every number anywhere in a JSON value. null counts as NaN (a number that did not survive JSON) unless nullIsUnknown:
 * camera states and events use null for "not known" (no lag measured yet, no pose), which is not a number gone bad.
 */
export function numbersOf(v: unknown, out: number[] = [], nullIsUnknown = false): number[] {
  if (typeof v === 'number') out.push(v);
  else if (v === null) {
    if (!nullIsUnknown) out.push(NaN);
  } else if (Array.isArray(v)) for (const x of v) numbersOf(x, out, nullIsUnknown);
  else if (typeof v === 'object') for (const x of Object.values(v as object)) numbersOf(x, out, nullIsUnknown);
  return out;
}

/** Recording topics of camera states and events, where null means "not known" (see numbersOf). */
export const STATE_TOPICS: ReadonlySet<string> = new Set(['/roundel/cameras', '/roundel/events']);

export interface McapMessage {
  topic: string;
  logTime: bigint;
  json: string;
}

/** JSON text of a decoded CDR message (ROS 2 time fields as numbers). */
const cdrJson = (v: unknown): string => JSON.stringify(v, (_k, x) => (typeof x === 'bigint' ? Number(x) : x));

/**
 * Every message of an MCAP file through @mcap/core's indexed reader (which needs a valid summary and footer), as JSON
 * text: JSON channels as written, ros2msg/CDR channels decoded with the ROS 2 deserializer.
 */
export async function mcapMessages(path: string, Reader: typeof McapIndexedReader): Promise<McapMessage[]> {
  const reader = await openMcap(path, Reader);
  const topics = new Map([...reader.channelsById.values()].map((c) => [c.id, c.topic]));
  const dec = new TextDecoder();
  const cdr = new Map<number, MessageReader>();
  for (const c of reader.channelsById.values()) {
    const schema = reader.schemasById.get(c.schemaId);
    if (c.messageEncoding === 'cdr' && schema) cdr.set(c.id, new MessageReader(parse(dec.decode(schema.data), { ros2: true })));
  }
  const out: McapMessage[] = [];
  for await (const m of reader.readMessages()) {
    const r = cdr.get(m.channelId);
    out.push({ topic: topics.get(m.channelId) ?? '?', logTime: m.logTime, json: r ? cdrJson(r.readMessage(m.data)) : dec.decode(m.data) });
  }
  return out;
}

/** An MCAP file read whole into memory, opened with @mcap/core's indexed reader (which needs a valid summary and footer). */
export async function openMcap(path: string, Reader: typeof McapIndexedReader): Promise<McapIndexedReader> {
  const data = readFileSync(path);
  return Reader.Initialize({
    readable: {
      size: async () => BigInt(data.byteLength),
      read: async (offset: bigint, size: bigint) => data.subarray(Number(offset), Number(offset + size)),
    },
  });
}

/** The chunk indexes of an MCAP file: their time spans, ns. */
export async function mcapChunkSpans(path: string, Reader: typeof McapIndexedReader): Promise<bigint[]> {
  const reader = await openMcap(path, Reader);
  return reader.chunkIndexes.map((c) => c.messageEndTime - c.messageStartTime);
}
