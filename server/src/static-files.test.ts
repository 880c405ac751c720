import { mkdirSync, mkdtempSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { contentType, resolveInside } from './static-files.ts';

const base = mkdtempSync(join(tmpdir(), 'roundel-static-'));
const root = join(base, 'root');
mkdirSync(join(root, 'sub'), { recursive: true });
writeFileSync(join(root, 'sub', 'a.txt'), 'a');
writeFileSync(join(base, 'outside.txt'), 'x');
symlinkSync(join(base, 'outside.txt'), join(root, 'escape.txt'));
afterAll(() => rmSync(base, { recursive: true, force: true }));

describe('resolveInside', () => {
  it('maps paths below the root', () => {
    expect(resolveInside(root, '/sub/a.txt')).toBe(join(root, 'sub', 'a.txt'));
    expect(resolveInside(root, '/sub/./a.txt')).toBe(join(root, 'sub', 'a.txt'));
    expect(resolveInside(root, '/')).toBe(root);
    expect(resolveInside(root, '/sub%2fa.txt')).toBe(join(root, 'sub', 'a.txt'));
  });

  it('refuses every way out of the root', () => {
    for (const p of [
      '/../outside.txt',
      '/sub/../../outside.txt',
      '/%2e%2e/outside.txt',
      '/..%2foutside.txt',
      '/..%5coutside.txt',
      '/sub\\..\\..\\outside.txt',
      '/a%00.txt',
      '/%E0%A4%A',
      '/escape.txt',
    ]) {
      expect(resolveInside(root, p), p).toBeNull();
    }
  });
});

describe('contentType', () => {
  it('knows the types the apps need', () => {
    expect(contentType('x/detector.wasm')).toBe('application/wasm');
    expect(contentType('index.html')).toBe('text/html; charset=utf-8');
    expect(contentType('a.JS')).toBe('text/javascript; charset=utf-8');
    expect(contentType('manifest.webmanifest')).toBe('application/manifest+json');
    expect(contentType('ca.crt')).toBe('application/x-x509-ca-cert');
    expect(contentType('blob')).toBe('application/octet-stream');
  });
});
