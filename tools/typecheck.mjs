// Type-checks every workspace with its own tsconfig (detector and geometry get no DOM and no Node types).
import { execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { createRequire } from 'node:module';

const tsc = createRequire(import.meta.url).resolve('typescript/bin/tsc');
const projects = [
  'packages/protocol',
  'packages/geometry',
  'packages/detector',
  'packages/scene',
  'packages/client',
  'packages/calibration',
  'packages/sheets',
  'server',
  'tools',
  'tests',
  'apps/camera',
  'apps/dashboard',
];
const extra = ['tsconfig.tests.json', 'packages/calibration/tsconfig.test.json'];
let failed = 0;
for (const p of [...projects, ...extra]) {
  const file = p.endsWith('.json') ? p : `${p}/tsconfig.json`;
  if (!existsSync(file)) continue;
  try {
    execFileSync(process.execPath, [tsc, '-p', file], { stdio: 'inherit' });
    console.log(`ok  ${p}`);
  } catch {
    console.log(`FAIL ${p}`);
    failed++;
  }
}
process.exit(failed ? 1 : 0);
