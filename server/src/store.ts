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
    try {
      fsyncSync(dfd);
    } finally {
      closeSync(dfd);
    }
  } catch {
    // Directory fsync is not supported everywhere (e.g. Windows); the rename is still atomic.
  }
}

/** Reads a value back or throws when it is not what the file should hold. */
export type Validate<T> = (raw: unknown) => T;

/** A data file found corrupt (or missing beside its backup) at load time. */
export interface CorruptFile {
  name: string;
  /** Where the corrupt file was moved (empty when it was missing). */
  movedTo: string;
  reason: string;
  /** The backup it was restored from; absent when it started from defaults. */
  restoredFrom?: string;
}

/**
 * JSON files in the data directory, one per concern (grid.json, slots.json, …), each written twice: `<name>` and
 * `<name>.bak` with the same content, one atomic write after the other. A file that does not parse or does not
 * validate is reported on stderr and renamed to `<name>.corrupt-<timestamp>` (never overwritten in place); it is
 * restored from its backup when that one is good, else that file alone starts from its defaults.
 */
export class JsonStore {
  /** Files found corrupt at load time, with the path each was moved to and whether the backup replaced it. */
  readonly corrupt: CorruptFile[] = [];

  constructor(
    readonly dir: string,
    private readonly log: Logger,
  ) {
    mkdirSync(dir, { recursive: true, mode: 0o700 });
  }

  path(name: string): string {
    return join(this.dir, name);
  }

  /** True when the last load of `name` found it corrupt and had no good backup (it started from defaults). */
  lostToCorruption(name: string): boolean {
    return this.corrupt.some((c) => c.name === name && c.restoredFrom === undefined);
  }

  private moveAside(p: string): string {
    const movedTo = `${p}.corrupt-${new Date().toISOString().replace(/[:.]/g, '-')}`;
    renameSync(p, movedTo);
    return movedTo;
  }

  load<T>(name: string, validate: Validate<T>, defaults: () => T): T {
    const p = this.path(name);
    const bak = `${p}.bak`;
    const read = (file: string): { ok: true; value: T; text: string } | { ok: false; reason: string } => {
      try {
        const text = readFileSync(file, 'utf8');
        return { ok: true, value: validate(JSON.parse(text)), text };
      } catch (err) {
        return { ok: false, reason: err instanceof Error ? err.message.split('\n')[0] : String(err) };
      }
    };
    let problem: { movedTo: string; reason: string } | null = null;
    if (existsSync(p)) {
      const main = read(p);
      if (main.ok) {
        // A data directory from before backups existed gets one now.
        if (!existsSync(bak)) writeFileAtomic(bak, main.text);
        return main.value;
      }
      problem = { movedTo: this.moveAside(p), reason: main.reason };
    }
    if (!existsSync(bak)) {
      if (problem === null) return defaults();
      this.corrupt.push({ name, ...problem });
      // Reported even with --log-level silent: losing configuration must never go unnoticed.
      process.stderr.write(
        `[roundel error] ${p} is corrupt (${problem.reason}); kept it as ${problem.movedTo}, no backup ${bak}: started with defaults for ${name}\n`,
      );
      return defaults();
    }
    const backup = read(bak);
    const what = problem ? `${p} is corrupt (${problem.reason}); kept it as ${problem.movedTo}` : `${p} is missing`;
    if (backup.ok) {
      writeFileAtomic(p, backup.text);
      this.corrupt.push({ name, movedTo: problem?.movedTo ?? '', reason: problem?.reason ?? 'missing', restoredFrom: bak });
      process.stderr.write(`[roundel error] ${what}; restored it from its backup ${bak}\n`);
      return backup.value;
    }
    const bakMovedTo = this.moveAside(bak);
    this.corrupt.push({
      name,
      movedTo: problem?.movedTo ?? bakMovedTo,
      reason: `${problem?.reason ?? 'missing'}; backup: ${backup.reason}`,
    });
    process.stderr.write(
      `[roundel error] ${what}, and its backup is corrupt too (${backup.reason}; kept it as ${bakMovedTo}): started with defaults for ${name}\n`,
    );
    this.log.debug(`corrupt file ${name} moved aside`);
    return defaults();
  }

  /** Writes `<name>` and then `<name>.bak`, each atomically, with the same content. */
  save(name: string, value: unknown): void {
    const text = JSON.stringify(value, null, 2) + '\n';
    writeFileAtomic(this.path(name), text);
    writeFileAtomic(`${this.path(name)}.bak`, text);
  }
}
