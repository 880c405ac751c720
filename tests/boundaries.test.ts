// Keeps the architecture of DESIGN.md true: arrows point into packages/, pure packages see no Node and no DOM,
// and nobody deep-imports another workspace (the import rule excalidraw enforces with no-restricted-imports).
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { join, relative } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, test } from 'vitest';

const root = fileURLToPath(new URL('..', import.meta.url));

/** Workspaces a folder may import, by package name; anything else from @roundel/ is a violation. */
const allowed: Record<string, string[]> = {
  'packages/protocol': [],
  'packages/geometry': [],
  'packages/detector': [],
  'packages/sheets': [],
  'packages/scene': [],
  'packages/client': ['@roundel/protocol'],
  'packages/calibration': ['@roundel/detector', '@roundel/geometry'],
  server: ['@roundel/protocol', '@roundel/geometry', '@roundel/sheets', '@roundel/client', '@roundel/detector', '@roundel/scene', '@roundel/calibration'],
  'apps/camera': ['@roundel/protocol', '@roundel/client', '@roundel/geometry', '@roundel/detector', '@roundel/calibration', '@roundel/sheets'],
  'apps/dashboard': ['@roundel/protocol', '@roundel/client', '@roundel/geometry', '@roundel/sheets'],
};

/** Folders whose shipped code runs in a phone's worker as well as in Node: no node: modules, no Node globals. */
const pure = ['packages/protocol', 'packages/geometry', 'packages/detector', 'packages/client', 'packages/calibration', 'packages/sheets'];

function sources(dir: string): string[] {
  const out: string[] = [];
  let entries: string[];
  try {
    entries = readdirSync(dir);
  } catch {
    return out;
  }
  for (const name of entries) {
    if (name === 'node_modules' || name === 'build' || name === 'dist') continue;
    const path = join(dir, name);
    if (statSync(path).isDirectory()) out.push(...sources(path));
    else if (/\.(ts|tsx|mts|js|mjs)$/.test(name) && !name.endsWith('.d.ts')) out.push(path);
  }
  return out;
}

function importsOf(text: string): string[] {
  const specs: string[] = [];
  const re = /(?:import|export)\s[^'"]*?from\s+['"]([^'"]+)['"]|import\(\s*['"]([^'"]+)['"]\s*\)|^\s*import\s+['"]([^'"]+)['"]/gm;
  for (let m = re.exec(text); m; m = re.exec(text)) specs.push(m[1] ?? m[2] ?? m[3]);
  return specs;
}

/** Tests, benchmarks and test helpers (src/testing/, test-utils.ts) run only in Node and may use it. */
const isTestOnly = (file: string) => /\.test\.ts$|[/\\]bench(\.ts|[/\\])|\.bench\.ts$|[/\\]testing[/\\]|test-utils\.ts$/.test(file);

describe('package boundaries', () => {
  for (const [folder, may] of Object.entries(allowed)) {
    test(`${folder} imports only what DESIGN.md allows`, () => {
      const bad: string[] = [];
      for (const file of sources(join(root, folder, 'src'))) {
        const rel = relative(root, file);
        for (const spec of importsOf(readFileSync(file, 'utf8'))) {
          if (spec.startsWith('@roundel/')) {
            const name = spec.split('/').slice(0, 2).join('/');
            if (spec !== name) bad.push(`${rel}: deep import ${spec}`);
            else if (!may.includes(name) && !isTestOnly(file)) bad.push(`${rel}: imports ${name}`);
          }
          if (spec.startsWith('.') && relative(join(root, folder), join(file, '..', spec)).startsWith('..')) {
            bad.push(`${rel}: reaches outside its workspace with ${spec}`);
          }
          if (pure.includes(folder) && !isTestOnly(file) && (spec.startsWith('node:') || ['fs', 'path', 'os', 'crypto'].includes(spec))) {
            bad.push(`${rel}: pure package imports Node module ${spec}`);
          }
        }
      }
      expect(bad).toEqual([]);
    });
  }

  test('the boundary check sees imports (it is not vacuous)', () => {
    expect(importsOf(`import { a } from '@roundel/x';\nexport * from './y';\nconst m = await import('node:fs');`)).toEqual([
      '@roundel/x',
      './y',
      'node:fs',
    ]);
  });
});
