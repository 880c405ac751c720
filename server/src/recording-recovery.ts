// Recordings a crash interrupted (an MCAP file without its closing magic): on the next start the complete chunks are
// written to a new, valid MCAP under the same name, the CSV is rewritten from the same poses so both agree, and the
// interrupted originals are kept beside them as `<file>.interrupted` (never deleted, not listed for download).
import { closeSync, existsSync, openSync, readdirSync, readSync, renameSync, statSync } from 'node:fs';
import { open } from 'node:fs/promises';
import { join } from 'node:path';
import { MCAP_MAGIC, McapStreamReader, type IWritable, type McapTypes } from '@mcap/core';
import type { Pose } from '@roundel/protocol';
import { CSV_HEADER, MCAP_CHUNK_MS, MCAP_POSES_TOPIC, poseToCsvRow } from './coord/recorder.ts';
import { TimedMcapWriter } from './coord/mcap-timed-writer.ts';
import type { Logger } from './log.ts';

export interface RecoveredRecording {
  /** File name without extension. */
  name: string;
  /** Messages kept in the repaired MCAP. */
  messages: number;
  /** Rows of the rewritten CSV (null: the recording had no CSV). */
  csvRows: number | null;
}

function endsWithMagic(path: string): boolean {
  const size = statSync(path).size;
  if (size < MCAP_MAGIC.length * 2) return false;
  const fd = openSync(path, 'r');
  try {
    const tail = Buffer.alloc(MCAP_MAGIC.length);
    readSync(fd, tail, 0, tail.length, size - tail.length);
    return MCAP_MAGIC.every((b, i) => tail[i] === b);
  } finally {
    closeSync(fd);
  }
}

/** Every complete record of a (possibly truncated) MCAP file, read until the first incomplete or bad one. */
async function readComplete(
  path: string,
): Promise<{ schemas: McapTypes.Schema[]; channels: McapTypes.Channel[]; messages: McapTypes.Message[] }> {
  const reader = new McapStreamReader({ validateCrcs: true });
  const out = { schemas: [] as McapTypes.Schema[], channels: [] as McapTypes.Channel[], messages: [] as McapTypes.Message[] };
  const fh = await open(path, 'r');
  try {
    const buf = Buffer.alloc(1 << 20);
    for (;;) {
      const { bytesRead } = await fh.read(buf, 0, buf.length, null);
      if (bytesRead === 0) break;
      reader.append(buf.subarray(0, bytesRead).slice());
      try {
        for (let r; (r = reader.nextRecord());) {
          if (r.type === 'Schema') out.schemas.push(r);
          else if (r.type === 'Channel') out.channels.push(r);
          else if (r.type === 'Message') out.messages.push(r);
        }
      } catch {
        break; // a damaged record: keep what came before it
      }
    }
  } finally {
    await fh.close();
  }
  return out;
}

class FileOut implements IWritable {
  private pos = 0n;
  constructor(private readonly fh: import('node:fs/promises').FileHandle) {}
  async write(b: Uint8Array): Promise<unknown> {
    await this.fh.write(b);
    this.pos += BigInt(b.byteLength);
    return undefined;
  }
  position(): bigint {
    return this.pos;
  }
}

async function repair(dir: string, name: string): Promise<RecoveredRecording> {
  const mcapPath = join(dir, `${name}.mcap`);
  const csvPath = join(dir, `${name}.csv`);
  const { schemas, channels, messages } = await readComplete(mcapPath);
  const tmp = `${mcapPath}.recovering`;
  const fh = await open(tmp, 'w', 0o600);
  const w = new TimedMcapWriter(new FileOut(fh));
  await w.start({ profile: '', library: 'roundel hub (recovered)' });
  const schemaIds = new Map<number, number>();
  for (const s of schemas) schemaIds.set(s.id, w.registerSchema({ name: s.name, encoding: s.encoding, data: s.data }));
  const channelIds = new Map<number, number>();
  const posesChannels = new Set<number>();
  for (const c of channels) {
    channelIds.set(
      c.id,
      w.registerChannel({
        schemaId: schemaIds.get(c.schemaId) ?? 0,
        topic: c.topic,
        messageEncoding: c.messageEncoding,
        metadata: c.metadata,
      }),
    );
    if (c.topic === MCAP_POSES_TOPIC) posesChannels.add(c.id);
  }
  let chunkFirst = -1n;
  const rows: string[] = [];
  const dec = new TextDecoder();
  for (const m of messages) {
    const ch = channelIds.get(m.channelId);
    if (ch === undefined) continue;
    if (w.pending > 0 && m.logTime - chunkFirst >= BigInt(MCAP_CHUNK_MS) * 1_000_000n) await w.flushChunk();
    if (w.pending === 0) chunkFirst = m.logTime;
    w.addMessage({ ...m, channelId: ch });
    if (posesChannels.has(m.channelId)) {
      const msg = JSON.parse(dec.decode(m.data)) as { timeMs: number; targets: Pose[] };
      for (const p of msg.targets) rows.push(poseToCsvRow(p, msg.timeMs));
    }
  }
  await w.end();
  await fh.sync();
  await fh.close();
  renameSync(mcapPath, `${mcapPath}.interrupted`);
  renameSync(tmp, mcapPath);
  let csvRows: number | null = null;
  if (existsSync(csvPath)) {
    renameSync(csvPath, `${csvPath}.interrupted`);
    const csv = await open(csvPath, 'w', 0o600);
    await csv.write(CSV_HEADER + '\n' + rows.map((r) => r + '\n').join(''));
    await csv.sync();
    await csv.close();
    csvRows = rows.length;
  }
  return { name, messages: messages.length, csvRows };
}

/** Repairs every interrupted MCAP recording in `dir` (see the top of this file); reported on stderr. */
export async function recoverRecordings(dir: string, log: Logger): Promise<RecoveredRecording[]> {
  let names: string[];
  try {
    names = readdirSync(dir).filter((n) => n.endsWith('.mcap'));
  } catch {
    return [];
  }
  const out: RecoveredRecording[] = [];
  for (const n of names) {
    const path = join(dir, n);
    try {
      if (!statSync(path).isFile() || endsWithMagic(path)) continue;
      const r = await repair(dir, n.slice(0, -'.mcap'.length));
      out.push(r);
      process.stderr.write(
        `[roundel error] recording ${n} was interrupted (the hub stopped without closing it): repaired it with ${r.messages} messages` +
          `${r.csvRows !== null ? `, and rewrote its CSV with the same ${r.csvRows} poses` : ''}; the interrupted files are kept as *.interrupted\n`,
      );
    } catch (err) {
      log.error(`could not repair the interrupted recording ${n}: ${err instanceof Error ? err.message : String(err)}`);
    }
  }
  return out;
}
