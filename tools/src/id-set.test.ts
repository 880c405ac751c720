import { mkdtempSync, readdirSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { idTable, parseIdSetArgs, writeIdSheets } from './id-set.ts';

describe('id-set CLI', () => {
  it('lists the set and writes labelled ID sheets', () => {
    const t = idTable(8, 1);
    expect(t[0]).toBe('30 IDs at 8 bits, minimum Hamming distance 1');
    expect(t[1]).toBe('   0  00000001  BwwBwBwBwBwBwBwB');
    const out = mkdtempSync(join(tmpdir(), 'roundel-ids-'));
    const files = writeIdSheets(parseIdSetArgs(['--hamming', '2', '--ids', '3,4', '--outer', '0.061', '--inner', '0.025', '--out', out]));
    expect(readdirSync(out).sort()).toEqual(['ids-8b2h-a4.pdf', 'ids-8b2h-a4.svg']);
    expect(files.length).toBe(2);
    const svg = readFileSync(join(out, 'ids-8b2h-a4.svg'), 'utf8');
    expect(svg).toContain('>ID 3</text>');
    expect(svg).toContain('>ID 4</text>');
    expect(() => parseIdSetArgs(['--bits', 'x'])).toThrow(/--bits: expected a number/);
  });
});
