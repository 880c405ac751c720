// Reading what the hub put out: every number of a JSON value, and every message of an MCAP file (stock @mcap/core reader).
import { readFileSync } from 'node:fs';
import type { McapIndexedReader } from '@mcap/core';

/** Every number anywhere in a JSON value (null counts as NaN: a number that did not survive JSON). */
export function numbersOf(v: unknown, out: number[] = []): number[] {
  if (typeof v === 'number') out.push(v);
  else if (v === null) out.push(NaN);
  else if (Array.isArray(v)) for (const x of v) numbersOf(x, out);
  else if (typeof v === 'object') for (const x of Object.values(v as object)) numbersOf(x, out);
  return out;
}

export interface McapMessage { topic: string; logTime: bigint; json: string }

/** Every message of an MCAP file through @mcap/core's indexed reader (which needs a valid summary and footer). */
export async function mcapMessages(path: string, Reader: typeof McapIndexedReader): Promise<McapMessage[]> {
  const data = readFileSync(path);
  const reader = await Reader.Initialize({
    readable: { size: async () => BigInt(data.byteLength), read: async (offset: bigint, size: bigint) => data.subarray(Number(offset), Number(offset + size)) },
  });
  const topics = new Map([...reader.channelsById.values()].map((c) => [c.id, c.topic]));
  const out: McapMessage[] = [];
  const dec = new TextDecoder();
  for await (const m of reader.readMessages()) out.push({ topic: topics.get(m.channelId) ?? '?', logTime: m.logTime, json: dec.decode(m.data) });
  return out;
}

/** The chunk indexes of an MCAP file: their time spans, ns. */
export async function mcapChunkSpans(path: string, Reader: typeof McapIndexedReader): Promise<bigint[]> {
  const data = readFileSync(path);
  const reader = await Reader.Initialize({
    readable: { size: async () => BigInt(data.byteLength), read: async (offset: bigint, size: bigint) => data.subarray(Number(offset), Number(offset + size)) },
  });
  return reader.chunkIndexes.map((c) => c.messageEndTime - c.messageStartTime);
}
