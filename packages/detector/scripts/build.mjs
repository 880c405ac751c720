// Compiles assembly/index.ts (and the files it imports) to one module, build/detector.wasm, with AssemblyScript; skips the work when the wasm is newer than every source.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readdirSync, statSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';

const root = join(dirname(fileURLToPath(import.meta.url)), '..');
const out = join(root, 'build', 'detector.wasm');
// assembly/*.ts and the record layout they import (src/layout.ts, shared with the TS wrapper)
const sources = [
  ...readdirSync(join(root, 'assembly'))
    .filter((f) => f.endsWith('.ts'))
    .map((f) => join(root, 'assembly', f)),
  join(root, 'src', 'layout.ts'),
];
const newest = Math.max(...sources.map((f) => statSync(f).mtimeMs), statSync(fileURLToPath(import.meta.url)).mtimeMs);
if (existsSync(out) && statSync(out).mtimeMs >= newest && !process.argv.includes('--force')) process.exit(0);
mkdirSync(dirname(out), { recursive: true });
const asc = join(dirname(createRequire(import.meta.url).resolve('assemblyscript/package.json')), 'bin', 'asc.js');
execFileSync(
  process.execPath,
  [
    asc,
    join(root, 'assembly', 'index.ts'),
    '-o',
    out,
    '-O3',
    '--runtime',
    'stub',
    '--noAssert',
    '--enable',
    'simd',
    '--initialMemory',
    '1',
  ],
  { stdio: ['ignore', 2, 2] },
);
process.stderr.write(`built ${out}\n`);
