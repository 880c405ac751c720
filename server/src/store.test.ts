import { mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterEach, describe, expect, it, vi } from 'vitest';
import { createLogger } from './log.ts';
import { JsonStore, writeFileAtomic } from './store.ts';

const dirs: string[] = [];
const dir = () => {
  const d = mkdtempSync(join(tmpdir(), 'roundel-store-'));
  dirs.push(d);
  return d;
};
afterEach(() => {
  for (const d of dirs.splice(0)) rmSync(d, { recursive: true, force: true });
  vi.restoreAllMocks();
});
const quiet = createLogger('silent');
const num = (v: unknown) => {
  if (typeof v !== 'object' || v === null || typeof (v as { n?: unknown }).n !== 'number') throw new Error('n must be a number');
  return v as { n: number };
};

describe('JsonStore', () => {
  it('round-trips a value and leaves no temp file', () => {
    const d = dir();
    const s = new JsonStore(d, quiet);
    s.save('a.json', { n: 3 });
    expect(s.load('a.json', num, () => ({ n: 0 }))).toEqual({ n: 3 });
    expect(readdirSync(d).sort()).toEqual(['a.json', 'a.json.bak']);
  });

  it('returns defaults for a missing file without reporting anything', () => {
    const spy = vi.spyOn(process.stderr, 'write').mockImplementation(() => true);
    const s = new JsonStore(dir(), quiet);
    expect(s.load('missing.json', num, () => ({ n: 7 }))).toEqual({ n: 7 });
    expect(spy).not.toHaveBeenCalled();
    expect(s.corrupt).toEqual([]);
  });

  it('moves a corrupt file aside, reports it on stderr, and returns defaults', () => {
    const spy = vi.spyOn(process.stderr, 'write').mockImplementation(() => true);
    const d = dir();
    writeFileSync(join(d, 'a.json'), '{"n": ');
    writeFileSync(join(d, 'b.json'), '{"n": "three"}');
    const s = new JsonStore(d, quiet);
    expect(s.load('a.json', num, () => ({ n: 1 }))).toEqual({ n: 1 });
    expect(s.load('b.json', num, () => ({ n: 2 }))).toEqual({ n: 2 });
    const files = readdirSync(d).sort();
    expect(files).toHaveLength(2);
    expect(files[0]).toMatch(/^a\.json\.corrupt-\d{4}-\d\d-\d\dT/);
    expect(readFileSync(join(d, files[0]), 'utf8')).toBe('{"n": ');
    expect(s.corrupt.map((c) => c.name)).toEqual(['a.json', 'b.json']);
    expect(String(spy.mock.calls[0][0])).toMatch(/a\.json is corrupt .*kept it as .*a\.json\.corrupt-/);
    expect(String(spy.mock.calls[1][0])).toMatch(/n must be a number/);
  });

  it('writeFileAtomic replaces the whole file', () => {
    const p = join(dir(), 'x.txt');
    writeFileAtomic(p, 'a'.repeat(10000));
    writeFileAtomic(p, 'short');
    expect(readFileSync(p, 'utf8')).toBe('short');
  });
});
