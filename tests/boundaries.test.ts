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
  'packages/scene': ['@roundel/geometry'],
  'packages/client': ['@roundel/protocol'],
  'packages/calibration': ['@roundel/detector', '@roundel/geometry'],
  server: ['@roundel/protocol', '@roundel/geometry', '@roundel/sheets', '@roundel/client', '@roundel/detector', '@roundel/calibration'],
  'apps/camera': ['@roundel/protocol', '@roundel/geometry', '@roundel/detector', '@roundel/calibration', '@roundel/client'],
  'apps/dashboard': ['@roundel/protocol', '@roundel/geometry', '@roundel/client'],
};

/** Imports that must be type-only (erased at build) except for the names listed: the scene takes geometry's types
 * and its seeded PRNG, never its projection or undistortion, so those stay an independent check of geometry's. */
const typeOnly: Record<string, { from: string; values: string[] }> = {
  'packages/scene': { from: '@roundel/geometry', values: ['mulberry32'] },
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

  for (const [folder, { from, values }] of Object.entries(typeOnly)) {
    test(`${folder} imports only types (and ${values.join(', ')}) from ${from}`, () => {
      const bad: string[] = [];
      for (const file of sources(join(root, folder, 'src'))) {
        for (const m of readFileSync(file, 'utf8').matchAll(/^\s*(import|export)\s+(type\s+)?\{([^}]*)\}\s*from\s+['"]([^'"]+)['"]/gm)) {
          if (m[4] !== from || m[2]) continue;
          const names = m[3]
            .split(',')
            .map((n) => n.trim())
            .filter((n) => n && !n.startsWith('type '));
          for (const n of names) if (!values.includes(n)) bad.push(`${relative(root, file)}: ${m[1]}s ${n} from ${from}`);
        }
      }
      expect(bad).toEqual([]);
    });
  }

  for (const folder of Object.keys(allowed)) {
    test(`${folder} declares every workspace it imports in its package.json`, () => {
      const pkg = JSON.parse(readFileSync(join(root, folder, 'package.json'), 'utf8')) as Record<
        string,
        Record<string, string> | undefined
      >;
      const deps = new Set(Object.keys(pkg.dependencies ?? {}));
      const devDeps = new Set(Object.keys(pkg.devDependencies ?? {}));
      const missing = new Set<string>();
      for (const file of sources(join(root, folder, 'src'))) {
        for (const spec of importsOf(readFileSync(file, 'utf8'))) {
          if (!spec.startsWith('@roundel/')) continue;
          const name = spec.split('/').slice(0, 2).join('/');
          const declared = deps.has(name) || (isTestOnly(file) && devDeps.has(name));
          if (!declared)
            missing.add(`${name} (${isTestOnly(file) ? 'devDependencies' : 'dependencies'}, imported by ${relative(root, file)})`);
        }
      }
      expect([...missing]).toEqual([]);
    });
  }

  for (const folder of [...Object.keys(allowed), 'tools', 'tests']) {
    test(`${folder}/README.md says what it is, what it may import (as this table does) and how to test it`, () => {
      const text = readFileSync(join(root, folder, 'README.md'), 'utf8');
      for (const field of ['What it is', 'May import', 'How to test'])
        expect(text, `${folder}/README.md: **${field}:**`).toContain(`**${field}:**`);
      if (!(folder in allowed)) return;
      const line = /\*\*May import:\*\*([\s\S]*?)(?=\*\*How to test:\*\*|\n\n)/.exec(text)?.[1] ?? '';
      // Names in parentheses are what tests alone may import; the rest must be exactly the allowed list.
      const said = [...line.replace(/\([^)]*\)/g, '').matchAll(/@roundel\/[a-z-]+/g)].map((m) => m[0]).sort();
      expect(said, `${folder}/README.md: ${line}`).toEqual([...allowed[folder]].sort());
    });
  }

  test('no source file in server/ and apps/ is over 400 lines (tests excepted): small files named after what they hold', () => {
    const long: string[] = [];
    for (const folder of ['server', 'apps/camera', 'apps/dashboard']) {
      for (const file of sources(join(root, folder, 'src'))) {
        if (/\.test\.ts$/.test(file)) continue;
        const lines = readFileSync(file, 'utf8').split('\n').length - 1;
        if (lines > 400) long.push(`${relative(root, file)}: ${lines} lines`);
      }
    }
    expect(long).toEqual([]);
  });

  test('the boundary check sees imports (it is not vacuous)', () => {
    expect(importsOf(`import { a } from '@roundel/x';\nexport * from './y';\nconst m = await import('node:fs');`)).toEqual([
      '@roundel/x',
      './y',
      'node:fs',
    ]);
  });
});
