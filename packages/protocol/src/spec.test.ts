import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { z } from 'zod';
import * as protocol from './index.ts';

const spec = readFileSync(new URL('../SPEC.md', import.meta.url), 'utf8');

/** SPEC.md split into sections at each heading, with the schemas named on `Schema:` lines and the ```json blocks. */
function sections(): { heading: string; schemas: string[]; examples: string[] }[] {
  const out: { heading: string; schemas: string[]; examples: string[] }[] = [];
  for (const part of spec.split(/^(?=#{2,4} )/m)) {
    const heading = part.split('\n', 1)[0];
    const schemas = [...part.matchAll(/^Schema: `(\w+)`$/gm)].map((m) => m[1]);
    const examples = [...part.matchAll(/^```json\n([\s\S]*?)^```$/gm)].map((m) => m[1]);
    out.push({ heading, schemas, examples });
  }
  return out;
}

const exportedSchemas = Object.entries(protocol)
  .filter(([, v]) => v instanceof z.ZodType)
  .map(([name]) => name);

describe('SPEC.md', () => {
  it('has an entry for every exported schema', () => {
    const named = new Set(sections().flatMap((s) => s.schemas));
    expect(exportedSchemas.length).toBeGreaterThan(50);
    expect(exportedSchemas.filter((n) => !named.has(n))).toEqual([]);
  });

  it('names only schemas that exist', () => {
    const named = sections().flatMap((s) => s.schemas);
    expect(named.filter((n) => !exportedSchemas.includes(n))).toEqual([]);
  });

  it('every json example parses with its section schema', () => {
    let checked = 0;
    for (const s of sections()) {
      for (const text of s.examples) {
        expect(s.schemas.length, `example under "${s.heading}" has no Schema line`).toBeGreaterThan(0);
        const value = JSON.parse(text);
        const errors = s.schemas.map((name) => {
          const r = (protocol as unknown as Record<string, z.ZodType>)[name].safeParse(value);
          return r.success ? null : `${name}: ${protocol.formatIssue(r.error.issues)}`;
        });
        expect(
          errors.some((e) => e === null),
          `${s.heading}: ${errors.join('; ')}`,
        ).toBe(true);
        checked++;
      }
    }
    expect(checked).toBeGreaterThan(40);
  });

  it('has an example for every message type, and it parses through parseMessage in its direction', () => {
    const byType = new Map<string, unknown[]>();
    for (const s of sections())
      for (const e of s.examples) {
        const v = JSON.parse(e);
        if (v && typeof v === 'object' && typeof v.type === 'string') byType.set(v.type, [...(byType.get(v.type) ?? []), v]);
      }
    for (const type of Object.keys(protocol.MESSAGE_SCHEMAS)) {
      expect(byType.get(type)?.length ?? 0, `no example for ${type}`).toBeGreaterThan(0);
      for (const v of byType.get(type)!) {
        const directions = (Object.keys(protocol.DIRECTIONS) as protocol.Direction[]).filter(
          (d) => d !== 'clientToHub' && protocol.DIRECTIONS[d].options.some((o) => o.shape.type.value === type),
        );
        expect(directions.length).toBeGreaterThan(0);
        for (const d of directions) expect(protocol.parseMessage(d, JSON.stringify(v))).toMatchObject({ ok: true });
      }
    }
  });

  it('lists the messages in the same order as MESSAGE_SCHEMAS', () => {
    const headings = [...spec.matchAll(/^### (\w+)$/gm)].map((m) => m[1]).filter((h) => h in protocol.MESSAGE_SCHEMAS);
    expect(headings).toEqual(Object.keys(protocol.MESSAGE_SCHEMAS));
  });

  it('lists every error code with its meaning', () => {
    for (const code of protocol.ERROR_CODES) {
      const table = spec.split('## Errors and error codes')[1].split('\n## ')[0];
      const row = table.split('\n').find((l) => l.startsWith(`| \`${code}\` |`));
      expect(row, code).toBeDefined();
      const plain = protocol.ERROR_CODE_DESCRIPTIONS[code].replace(/"/g, '`');
      expect(row!.replace(/"/g, '`'), code).toContain(plain.slice(0, 40));
    }
  });
});
