// The documentation is self-contained: every link in a README or docs/ file points at a file (and heading) inside the
// repository, never at ../shared or another path outside it. Web URLs (public specifications) are allowed.
import { execFileSync } from 'node:child_process';
import { existsSync, readFileSync, statSync } from 'node:fs';
import { dirname, join, relative, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, test } from 'vitest';

const root = fileURLToPath(new URL('..', import.meta.url));

/** Every Markdown file in the repository that git knows or would add (no node_modules, no build output). */
function markdownFiles(): string[] {
  const out = execFileSync('git', ['ls-files', '--cached', '--others', '--exclude-standard', '*.md'], { cwd: root, encoding: 'utf8' });
  return out.split('\n').filter((f) => f && existsSync(join(root, f)));
}

/** GitHub's heading anchors: lower case, punctuation dropped, spaces to hyphens. */
function anchors(markdown: string): Set<string> {
  const out = new Set<string>();
  for (const m of markdown.replace(/```[\s\S]*?```/g, '').matchAll(/^#{1,6}\s+(.+)$/gm)) {
    out.add(
      m[1]
        .trim()
        .toLowerCase()
        .replace(/[^\p{L}\p{N}\s_-]/gu, '')
        .replace(/\s/g, '-'),
    );
  }
  return out;
}

function links(markdown: string): string[] {
  const text = markdown.replace(/```[\s\S]*?```/g, '').replace(/`[^`\n]*`/g, '');
  return [...text.matchAll(/\]\(\s*<?([^)\s>]+)>?(?:\s+"[^"]*")?\s*\)/g)].map((m) => m[1]);
}

/** Problems with the links of one file's text (`file` relative to the root). */
function linkProblems(file: string, markdown: string): string[] {
  const problems: string[] = [];
  for (const target of links(markdown)) {
    if (/^(https?:|mailto:)/i.test(target)) continue;
    if (/^[a-z][a-z0-9+.-]*:/i.test(target)) {
      problems.push(`${file}: ${target} is not a repository path`);
      continue;
    }
    const [path, hash] = target.split('#') as [string, string | undefined];
    const abs =
      path === '' ? join(root, file) : path.startsWith('/') ? join(root, path) : resolve(root, dirname(file), decodeURIComponent(path));
    const rel = relative(root, abs);
    if (rel.startsWith('..') || rel.startsWith('/')) {
      problems.push(`${file}: ${target} points outside the repository`);
      continue;
    }
    if (!existsSync(abs)) {
      problems.push(`${file}: ${target} does not exist`);
      continue;
    }
    if (hash && statSync(abs).isFile() && abs.endsWith('.md') && !anchors(readFileSync(abs, 'utf8')).has(hash.toLowerCase())) {
      problems.push(`${file}: ${target} names no heading of ${rel}`);
    }
  }
  return problems;
}

describe('documentation links', () => {
  test('the checker catches a link outside the repository, a missing file and a missing heading', () => {
    expect(
      linkProblems(
        'README.md',
        'See [DESIGN](../shared/DESIGN.md), [x](docs/nope.md), [y](docs/DESIGN.md#no-such-heading), [z](https://example.org).',
      ),
    ).toEqual([
      'README.md: ../shared/DESIGN.md points outside the repository',
      'README.md: docs/nope.md does not exist',
      'README.md: docs/DESIGN.md#no-such-heading names no heading of docs/DESIGN.md',
    ]);
  });

  test('every README and doc links only inside the repository, to files and headings that exist', () => {
    const files = markdownFiles();
    expect(files).toEqual(expect.arrayContaining(['README.md', 'docs/DESIGN.md', 'server/README.md']));
    const problems = files.flatMap((f) => linkProblems(f, readFileSync(join(root, f), 'utf8')));
    expect(problems).toEqual([]);
  });

  test('the README links the design documents in docs/', () => {
    expect(links(readFileSync(join(root, 'README.md'), 'utf8'))).toContain('docs/DESIGN.md');
  });
});
