import { spawnSync } from 'node:child_process';
import { mkdtempSync, readdirSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { parseSheetsArgs, writeSheets } from './sheets.ts';

const root = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const tsx = join(root, 'node_modules', '.bin', 'tsx');
const cli = join(root, 'tools', 'src', 'sheets.ts');

describe('npm run sheets', () => {
  it('writes marker and calibration sheets as SVG and PDF at the requested sizes', () => {
    const out = mkdtempSync(join(tmpdir(), 'roundel-sheets-'));
    const r = spawnSync(tsx, [cli, '--out', out, '--outer', '0.08', '--inner', '0.03', '--paper', 'letter', '--calib-spacing', '0.015'], {
      cwd: root,
      encoding: 'utf8',
      timeout: 60_000,
    });
    expect(r.status, r.stderr).toBe(0);
    expect(readdirSync(out).sort()).toEqual([
      'calibration-letter.pdf',
      'calibration-letter.svg',
      'markers-letter.pdf',
      'markers-letter.svg',
    ]);
    const svg = readFileSync(join(out, 'markers-letter.svg'), 'utf8');
    expect(svg).toMatch(/width="215\.9mm" height="279\.4mm" viewBox="0 0 215\.9 279\.4"/);
    const radii = [...svg.matchAll(/<circle [^>]*r="([\d.]+)"/g)].map((m) => +m[1]);
    expect(new Set(radii)).toEqual(new Set([40, 15]));
    const pdf = readFileSync(join(out, 'markers-letter.pdf'), 'latin1');
    expect(pdf).toMatch(/\/MediaBox \[0 0 612 792\]/);
    expect(readFileSync(join(out, 'calibration-letter.svg'), 'utf8')).toMatch(/spacing 15 mm \(--spacing 0\.015\)/);
  }, 60_000);

  it('names the bad flag', () => {
    const out = mkdtempSync(join(tmpdir(), 'roundel-sheets-'));
    expect(() => writeSheets(parseSheetsArgs(['--out', out, '--outer', '0.4']))).toThrow(/^--outer: a 400 mm marker .* does not fit on A4/);
    expect(() => writeSheets(parseSheetsArgs(['--out', out, '--inner', '0.2']))).toThrow(/^--inner:/);
    expect(() => writeSheets(parseSheetsArgs(['--out', out, '--calib-spacing', '0.04']))).toThrow(
      /^--calib-spacing: .*use a spacing of at most/,
    );
    expect(() => parseSheetsArgs(['--out', out, '--paper', 'a3'])).toThrow(/--paper: expected a4 or letter/);
    expect(() => parseSheetsArgs([])).toThrow(/--out: required/);
  });
});
