import { closeSync, existsSync, fsyncSync, mkdirSync, openSync, readFileSync, renameSync, writeSync } from 'node:fs';
import { join } from 'node:path';
import type { Logger } from './log.ts';

/** Writes `data` to `path` atomically: a temp file beside it, fsync, rename over the old one, fsync the directory. */
export function writeFileAtomic(path: string, data: string | Uint8Array, mode = 0o600): void {
  const tmp = `${path}.tmp-${process.pid}-${Date.now()}`;
  const fd = openSync(tmp, 'w', mode);
  try {
    const buf = typeof data === 'string' ? Buffer.from(data, 'utf8') : data;
    let off = 0;
    while (off < buf.length) off += writeSync(fd, buf, off, buf.length - off);
    fsyncSync(fd);
  } finally {
    closeSync(fd);
  }
  renameSync(tmp, path);
  try {
    const dfd = openSync(join(path, '..'), 'r');
    try { fsyncSync(dfd); } finally { closeSync(dfd); }
  } catch {
    // Directory fsync is not supported everywhere (e.g. Windows); the rename is still atomic.
  }
}

/** Reads a value back or throws when it is not what the file should hold. */
export type Validate<T> = (raw: unknown) => T;

/**
 * JSON files in the data directory, one per concern (grid.json, slots.json, …). A file that does not parse or
 * does not validate is reported on stderr, renamed to `<name>.corrupt-<timestamp>` and replaced by defaults
 * for that file only; it is never overwritten in place.
 */
export class JsonStore {
  /** Files found corrupt at load time, with the path each was moved to. */
  readonly corrupt: { name: string; movedTo: string; reason: string }[] = [];

  constructor(readonly dir: string, private readonly log: Logger) {
    mkdirSync(dir, { recursive: true, mode: 0o700 });
  }

  path(name: string): string {
    return join(this.dir, name);
  }

  load<T>(name: string, validate: Validate<T>, defaults: () => T): T {
    const p = this.path(name);
    if (!existsSync(p)) return defaults();
    let reason: string;
    try {
      return validate(JSON.parse(readFileSync(p, 'utf8')));
    } catch (err) {
      reason = err instanceof Error ? err.message.split('\n')[0] : String(err);
    }
    const movedTo = `${p}.corrupt-${new Date().toISOString().replace(/[:.]/g, '-')}`;
    renameSync(p, movedTo);
    this.corrupt.push({ name, movedTo, reason });
    // Reported even with --log-level silent: losing configuration must never go unnoticed.
    process.stderr.write(`[roundel error] ${p} is corrupt (${reason}); kept it as ${movedTo} and started with defaults for ${name}\n`);
    this.log.debug(`corrupt file ${name} moved aside`);
    return defaults();
  }

  save(name: string, value: unknown): void {
    writeFileAtomic(this.path(name), JSON.stringify(value, null, 2) + '\n');
  }
}
