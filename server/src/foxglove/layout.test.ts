// docs/foxglove-layout.json opens a live session (/foxglove) and a recording alike: every topic it names is one the hub
// advertises and records, every field path exists in that topic's schema, and its panel tree names only its panels.
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { fixedChannels } from './channels.ts';

const layout = JSON.parse(readFileSync(new URL('../../../docs/foxglove-layout.json', import.meta.url), 'utf8')) as {
  configById: Record<string, { topics?: Record<string, unknown>; paths?: { value: string }[]; topicPath?: string }>;
  layout: unknown;
};

/** Walks a JSON Schema along `a.b[:].c`; true when every field exists. */
function hasPath(schema: Record<string, unknown>, fields: string[]): boolean {
  let s: Record<string, unknown> | undefined = schema;
  for (const f of fields) {
    const name = f.replace(/\[[^\]]*\]$/, '');
    const props = s?.properties as Record<string, Record<string, unknown>> | undefined;
    s = props?.[name];
    if (!s) return false;
    if (f.endsWith(']')) s = s.items as Record<string, unknown> | undefined;
  }
  return true;
}

describe('the Foxglove layout in docs/', () => {
  const channels = new Map(fixedChannels().map((c) => [c.topic, JSON.parse(c.schema) as Record<string, unknown>]));

  it('names only topics and fields the hub serves', () => {
    const refs: string[] = [];
    for (const panel of Object.values(layout.configById)) {
      refs.push(...Object.keys(panel.topics ?? {}));
      for (const p of panel.paths ?? []) refs.push(p.value);
      if (panel.topicPath) refs.push(panel.topicPath);
    }
    expect(refs.length).toBeGreaterThan(6);
    for (const ref of refs) {
      const topic = [...channels.keys()].filter((t) => ref === t || ref.startsWith(`${t}.`)).sort((a, b) => b.length - a.length)[0];
      expect(topic, ref).toBeDefined();
      const fields = ref
        .slice(topic.length + 1)
        .split('.')
        .filter(Boolean);
      expect(hasPath(channels.get(topic)!, fields), ref).toBe(true);
    }
  });

  it('lays out exactly its panels', () => {
    const leaves: string[] = [];
    const walk = (n: unknown) => {
      if (typeof n === 'string') leaves.push(n);
      else if (n && typeof n === 'object') {
        walk((n as { first: unknown }).first);
        walk((n as { second: unknown }).second);
      }
    };
    walk(layout.layout);
    expect(leaves.sort()).toEqual(Object.keys(layout.configById).sort());
  });
});
