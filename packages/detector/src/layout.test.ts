/// <reference types="node" />
// The record layout is defined once (src/layout.ts): the wasm core is built from it and exports it, the wrapper
// reads with it, and a module built from another layout is refused at load, naming each field that differs.
import { readdirSync, readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import * as L from './layout.ts';
import { createDetector, detectorWasmUrl, rejectionReasons } from './index.ts';
import { exportedLayout, layoutMismatches, wrapperLayout } from './wasm.ts';

const bytes = () => new Uint8Array(readFileSync(detectorWasmUrl));

async function builtLayout(wasm: Uint8Array) {
  const module = await WebAssembly.compile(wasm as Uint8Array<ArrayBuffer>);
  const instance = await WebAssembly.instantiate(module, {
    env: {
      abort: () => {
        throw new Error('abort');
      },
    },
  });
  return exportedLayout(instance.exports);
}

function leb(b: Uint8Array, at: number): [value: number, next: number] {
  let v = 0,
    shift = 0,
    p = at;
  for (;;) {
    const x = b[p++];
    v |= (x & 0x7f) << shift;
    shift += 7;
    if (!(x & 0x80)) return [v, p];
  }
}

/** A copy of the module whose exported i32 global `name` (a one-byte i32.const) holds `value` instead. */
function withGlobal(wasm: Uint8Array, name: string, value: number): Uint8Array {
  const out = wasm.slice();
  const sections = new Map<number, number>();
  for (let p = 8; p < out.length;) {
    const id = out[p];
    const [size, body] = leb(out, p + 1);
    sections.set(id, body);
    p = body + size;
  }
  // export section (7): the global's index
  let [n, p] = leb(out, sections.get(7)!);
  let index = -1;
  for (let k = 0; k < n; k++) {
    const [len, s] = leb(out, p);
    const exportName = new TextDecoder().decode(out.subarray(s, s + len));
    const kind = out[s + len];
    const [idx, next] = leb(out, s + len + 1);
    if (exportName === name && kind === 3) index = idx;
    p = next;
  }
  expect(index).toBeGreaterThanOrEqual(0);
  // global section (6): entries of valtype, mutability, init expression (i32.const v, end); no imported globals
  [n, p] = leb(out, sections.get(6)!);
  for (let k = 0; k < n; k++) {
    const valtype = out[p],
      op = out[p + 2];
    if (k === index) {
      expect([valtype, op, out[p + 4]]).toEqual([0x7f, 0x41, 0x0b]); // i32, i32.const <one byte>, end
      expect(value).toBeLessThan(64);
      out[p + 3] = value;
      return out;
    }
    // skip this entry's init expression: opcode, immediate, end
    if (op === 0x41 || op === 0x42) p = leb(out, p + 3)[1] + 1;
    else if (op === 0x44) p += 3 + 8 + 1;
    else if (op === 0x43) p += 3 + 4 + 1;
    else throw new Error(`global ${k}: init opcode 0x${op.toString(16)}`);
  }
  throw new Error(`global ${name} not found`);
}

describe('record layout (src/layout.ts)', () => {
  it('the built detector.wasm exports every layout constant with its value, and no other global', async () => {
    const built = await builtLayout(bytes());
    // src/layout.ts holds integer constants only (both compilers read it)
    expect(Object.keys(wrapperLayout).sort()).toEqual(Object.keys(L).sort());
    for (const v of Object.values(wrapperLayout)) expect(Number.isInteger(v)).toBe(true);
    expect(built).toEqual(wrapperLayout);
    expect(layoutMismatches(built)).toEqual([]);
  });

  it('refuses a module built from another layout, naming every field that differs, is missing or is extra', async () => {
    const built = await builtLayout(bytes());
    const { R_SCORE, ...withoutScore } = built;
    expect(R_SCORE).toBe(L.R_SCORE);
    expect(layoutMismatches({ ...built, B_MEAN: 7, PR_CODE: 5 })).toEqual([
      'B_MEAN is 7 in detector.wasm, 6 in src/layout.ts',
      'PR_CODE is 5 in detector.wasm, 4 in src/layout.ts',
    ]);
    expect(layoutMismatches(withoutScore)).toEqual(['R_SCORE missing from detector.wasm']);
    expect(layoutMismatches({ ...built, R_EXTRA: 31 })).toEqual(['R_EXTRA in detector.wasm is not in src/layout.ts']);
    // a real module whose target record is one field longer
    const patched = withGlobal(bytes(), 'RF', L.RF + 1);
    expect((await builtLayout(patched)).RF).toBe(L.RF + 1);
    await expect(createDetector(patched)).rejects.toThrow(/RF is 33 in detector\.wasm, 32 in src\/layout\.ts.*rebuild it/);
    await expect(createDetector(bytes())).resolves.toBeDefined();
  });

  it('fields are distinct and inside their record; stats and parameter slots fit their regions', () => {
    const group = (prefix: RegExp) =>
      Object.entries(wrapperLayout)
        .filter(([k]) => prefix.test(k))
        .map(([, v]) => v);
    for (const [prefix, size] of [
      [/^R_/, L.RF],
      [/^B_/, L.BF],
      [/^PR_/, L.PRF],
      [/^P_/, L.PARAM_SLOTS],
      [/^ST_(?!REJ0)/, L.ST_REJ0],
    ] as const) {
      const fields = group(prefix);
      expect(fields.length).toBeGreaterThan(0);
      expect(new Set(fields).size).toBe(fields.length);
      for (const f of fields) {
        expect(Number.isInteger(f)).toBe(true);
        expect(f).toBeGreaterThanOrEqual(0);
        expect(f).toBeLessThan(size);
      }
    }
    expect(L.ST_REJ0 + L.REJECT_CODES).toBeLessThanOrEqual(L.STATS_SLOTS);
    // every rejection code has its words (and only those codes do), besides "accepted"
    expect(
      Object.keys(rejectionReasons)
        .map(Number)
        .sort((a, b) => a - b),
    ).toEqual([L.PROBE_ACCEPTED, ...Array.from({ length: L.REJECT_CODES }, (_, k) => k)]);
  });

  it('the wasm core reads and writes records only through the layout constants (no literal f64 offsets)', () => {
    const dir = new URL('../assembly/', import.meta.url);
    const files = readdirSync(dir).filter((f) => f.endsWith('.ts'));
    expect(files.length).toBeGreaterThan(10);
    for (const f of files) {
      const src = readFileSync(new URL(f, dir), 'utf8');
      expect(src.match(/(?:load|store)<f64>\([^;]*,\s*\d+\)/g) ?? [], f).toEqual([]);
      expect(src.match(/^\s*(?:export\s+)?const\s+(?:RF|BF|PRF|P_|ST_|R_|B_|PR_)\w*\s*[:=]/gm) ?? [], f).toEqual([]);
    }
  });
});
