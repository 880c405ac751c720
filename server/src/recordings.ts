// Recordings in <dataDir>/recordings: a listing with sizes and durations, and downloads by exact file name only.
import { closeSync, createReadStream, openSync, readdirSync, readSync, statSync } from 'node:fs';
import type { ServerResponse } from 'node:http';
import { basename, join } from 'node:path';

/** A recording file name as the Recorder writes them: no directories, no dot-dot, .csv or .mcap. */
const FILE_NAME = /^[A-Za-z0-9_-][A-Za-z0-9_.-]{0,199}\.(csv|mcap)$/;

export interface RecordingFile {
  format: 'csv' | 'mcap';
  name: string;
  bytes: number;
}
export interface RecordingEntry {
  /** File name without extension, e.g. roundel-2026-12-12T14-52-00-000Z. */
  name: string;
  files: RecordingFile[];
  /** Total bytes of its files. */
  bytes: number;
  /** First to last pose (from the CSV), ms; null without a CSV or rows. */
  durationMs: number | null;
  /** CSV data rows (poses), null without a CSV. */
  rows: number | null;
  /** Hub time of the first file's last change, ms since the epoch. */
  modifiedMs: number;
  /** Still being written. */
  active: boolean;
}

/** First and last time_ms of a recording CSV and its row count, reading the head and the tail only for the times. */
function csvStats(path: string, bytes: number): { durationMs: number | null; rows: number } {
  const fd = openSync(path, 'r');
  try {
    const headLen = Math.min(bytes, 4096);
    const head = Buffer.alloc(headLen);
    readSync(fd, head, 0, headLen, 0);
    const tailLen = Math.min(bytes, 4096);
    const tail = Buffer.alloc(tailLen);
    readSync(fd, tail, 0, tailLen, bytes - tailLen);
    // Rows: count newlines in the whole file, in chunks.
    let lines = 0;
    const chunk = Buffer.alloc(1 << 16);
    for (let pos = 0; pos < bytes;) {
      const n = readSync(fd, chunk, 0, chunk.length, pos);
      if (n <= 0) break;
      for (let i = 0; i < n; i++) if (chunk[i] === 10) lines++;
      pos += n;
    }
    const headLines = head.toString('utf8').split('\n');
    const tailLines = tail.toString('utf8').trim().split('\n');
    const first = Number(headLines[1]?.split(',')[0]);
    const last = Number(tailLines[tailLines.length - 1]?.split(',')[0]);
    const rows = Math.max(0, lines - 1);
    return { durationMs: rows > 0 && Number.isFinite(first) && Number.isFinite(last) ? Math.max(0, last - first) : null, rows };
  } finally {
    closeSync(fd);
  }
}

/** Every recording in `dir`, newest first; `activePath` is the file the hub is writing now (either format). */
export function listRecordings(dir: string, activePath?: string | null): RecordingEntry[] {
  let names: string[];
  try {
    names = readdirSync(dir).filter((n) => FILE_NAME.test(n));
  } catch {
    return [];
  }
  const activeBase = activePath ? basename(activePath).replace(/\.(csv|mcap)$/, '') : null;
  const byBase = new Map<string, RecordingEntry>();
  for (const n of names) {
    let st;
    try {
      st = statSync(join(dir, n));
    } catch {
      continue;
    }
    if (!st.isFile()) continue;
    const format = n.endsWith('.csv') ? 'csv' : 'mcap';
    const base = n.slice(0, -(format.length + 1));
    let e = byBase.get(base);
    if (!e)
      byBase.set(
        base,
        (e = { name: base, files: [], bytes: 0, durationMs: null, rows: null, modifiedMs: st.mtimeMs, active: base === activeBase }),
      );
    e.files.push({ format, name: n, bytes: st.size });
    e.bytes += st.size;
    e.modifiedMs = Math.max(e.modifiedMs, st.mtimeMs);
    if (format === 'csv') {
      try {
        const s = csvStats(join(dir, n), st.size);
        e.durationMs = s.durationMs;
        e.rows = s.rows;
      } catch {
        // unreadable: listed without a duration
      }
    }
  }
  for (const e of byBase.values()) e.files.sort((a, b) => a.format.localeCompare(b.format));
  return [...byBase.values()].sort((a, b) => b.modifiedMs - a.modifiedMs || b.name.localeCompare(a.name));
}

/**
 * Sends one recording file as an attachment. Only exact names from the directory listing are served (no paths,
 * no `..`, no encoded separators); a file still being written is refused with 409.
 */
export function sendRecording(
  res: ServerResponse,
  dir: string,
  rawName: string,
  method: string,
  activePath?: string | null,
): { status: number; message?: string } {
  let name: string;
  try {
    name = decodeURIComponent(rawName);
  } catch {
    return { status: 400, message: 'the file name does not decode' };
  }
  if (!FILE_NAME.test(name) || name.includes('..'))
    return { status: 400, message: 'expected a recording file name like roundel-….csv or roundel-….mcap (no paths)' };
  let listed: string[];
  try {
    listed = readdirSync(dir);
  } catch {
    listed = [];
  }
  if (!listed.includes(name)) return { status: 404, message: `no recording named ${name}` };
  const activeBase = activePath ? basename(activePath).replace(/\.(csv|mcap)$/, '') : null;
  if (activeBase && name.replace(/\.(csv|mcap)$/, '') === activeBase)
    return { status: 409, message: `${name} is still being recorded; stop the recording first` };
  const path = join(dir, name);
  const st = statSync(path);
  if (!st.isFile()) return { status: 404, message: `no recording named ${name}` };
  res.writeHead(200, {
    'Content-Type': name.endsWith('.csv') ? 'text/csv; charset=utf-8' : 'application/octet-stream',
    'Content-Length': st.size,
    'Content-Disposition': `attachment; filename="${name}"`,
    'Cache-Control': 'no-store',
  });
  if (method === 'HEAD') res.end();
  else
    createReadStream(path)
      .on('error', () => res.destroy())
      .pipe(res);
  return { status: 200 };
}
