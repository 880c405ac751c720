import { mulberry32 } from '@roundel/geometry';
import { describe, expect, it } from 'vitest';
import { FAST_DETECTIONS_ENABLED, fastParseDetections } from './fast-detections.ts';
import { CameraToHub, Detections } from './messages.ts';
import { parseMessage } from './parse.ts';

// Deterministic PRNG so a failure reproduces.
const rng = mulberry32;

function validMessage(r: () => number): Record<string, unknown> {
  const n = Math.floor(r() * 4);
  const targets = Array.from({ length: n }, () => {
    const b = 1 + r() * 50;
    const t: Record<string, unknown> = {
      ellipse: { cx: r() * 640, cy: r() * 480, a: b * (1 + r()), b, angle: (r() - 0.5) * Math.PI },
      u: r() * 640,
      v: r() * 480,
      positionCam: r() < 0.2 ? null : [r() - 0.5, r() - 0.5, 1 + r()],
      normalCam: r() < 0.2 ? null : [0, 0, -1],
      stdM: r() < 0.2 ? null : [r() * 0.01, r() * 0.01, r() * 0.1],
      edgeDistances: { left: r() * 100 - 10, right: r() * 100, top: r() * 100, bottom: r() * 100 },
      score: r(),
    };
    if (r() < 0.3) t.id = Math.floor(r() * 1000);
    if (r() < 0.3) t.idConfidence = r();
    if (r() < 0.3) t.yaw = (r() - 0.5) * 7;
    return t;
  });
  return {
    type: 'detections',
    frameId: Math.floor(r() * 1e6),
    captureTimeMs: 1.7e12 + r() * 1e6,
    frameWidth: 640,
    frameHeight: 480,
    processingMs: r() * 30,
    targets,
  };
}

/** Every path (as key lists) to a leaf or container in a JSON value. */
function paths(v: unknown, prefix: (string | number)[] = []): (string | number)[][] {
  const out: (string | number)[][] = [prefix];
  if (Array.isArray(v)) v.forEach((x, i) => out.push(...paths(x, [...prefix, i])));
  else if (v && typeof v === 'object') for (const [k, x] of Object.entries(v)) out.push(...paths(x, [...prefix, k]));
  return out;
}

const REPLACEMENTS: unknown[] = [
  null,
  true,
  'x',
  '1',
  [],
  {},
  [1, 2, 3],
  [1, 2, 3, 4],
  [1, 2],
  0,
  -0,
  -1,
  1,
  0.5,
  1.5,
  -1e-12,
  1 + 1e-12,
  2 ** 53,
  2 ** 53 - 1,
  1e300,
  -1e300,
  16384,
  16385,
  1000001,
  Math.PI / 2,
  Math.PI / 2 + 2e-9,
  -Math.PI / 2 - 2e-9,
  '__delete__',
  '__extra__',
];

function mutate(msg: unknown, path: (string | number)[], rep: unknown): unknown {
  const copy = structuredClone(msg) as Record<string | number, unknown>;
  if (path.length === 0) return rep === '__delete__' ? undefined : rep;
  let at: Record<string | number, unknown> = copy;
  for (const k of path.slice(0, -1)) at = at[k] as Record<string | number, unknown>;
  const last = path[path.length - 1];
  if (rep === '__delete__') {
    if (Array.isArray(at)) at.splice(last as number, 1);
    else delete at[last];
  } else if (rep === '__extra__') {
    const cur = at[last];
    if (Array.isArray(cur)) cur.push(1);
    else if (cur && typeof cur === 'object') (cur as Record<string, unknown>).extra = 1;
    else at[last] = [cur];
  } else at[last] = rep;
  return copy;
}

/** The fast path agrees with Zod: accepts only what Zod accepts, with identical output (keys and their order). */
function expectAgrees(value: unknown): 'accepted' | 'declined' {
  const fast = fastParseDetections(value);
  const zod = Detections.safeParse(value);
  const viaUnion = CameraToHub.safeParse(value);
  if (fast === undefined) return 'declined';
  expect(zod.success).toBe(true);
  expect(viaUnion.success).toBe(true);
  expect(JSON.stringify(fast)).toBe(JSON.stringify(zod.data));
  expect(fast).toStrictEqual(zod.data);
  return 'accepted';
}

describe('fastParseDetections', () => {
  it('knows every field of the current schemas (else it hands every message to Zod)', () => {
    expect(FAST_DETECTIONS_ENABLED).toBe(true);
  });

  it('accepts every valid message with exactly the output of Zod', () => {
    const r = rng(1);
    for (let k = 0; k < 500; k++) {
      const m = validMessage(r);
      expect(expectAgrees(m)).toBe('accepted');
      expect(expectAgrees(JSON.parse(JSON.stringify({ ...m, unknownField: 1 })))).toBe('accepted');
    }
  });

  it('never accepts a mutated message Zod rejects (every field × wrong types, limits, missing and extra items)', () => {
    const r = rng(2);
    let declined = 0,
      accepted = 0;
    for (let k = 0; k < 4; k++) {
      const m = validMessage(r);
      for (const p of paths(m)) {
        for (const rep of REPLACEMENTS) {
          const mutated = mutate(m, p, rep);
          if (expectAgrees(mutated) === 'accepted') accepted++;
          else {
            declined++;
            // Whatever the fast path declines, Zod alone decides: parseMessage must match it exactly.
            const z = Detections.safeParse(mutated);
            const pm = parseMessage('cameraToHub', JSON.stringify(mutated) ?? 'null');
            if (mutated && typeof mutated === 'object' && !Array.isArray(mutated) && (mutated as { type?: unknown }).type === 'detections')
              expect(pm.ok).toBe(z.success);
          }
        }
      }
    }
    expect(declined).toBeGreaterThan(250);
    expect(accepted).toBeGreaterThan(25);
  });

  it('rejects numbers that JSON turns into Infinity, like Zod', () => {
    const m = validMessage(rng(3));
    const raw = JSON.stringify(m).replace(/"captureTimeMs":[^,]+/, '"captureTimeMs":1e400');
    const r = parseMessage('cameraToHub', raw);
    expect(r.ok).toBe(false);
    expect(fastParseDetections(JSON.parse(raw))).toBeUndefined();
  });

  it('parseMessage gives the same results as before for valid and broken detections', () => {
    const m = validMessage(rng(4));
    const ok = parseMessage('cameraToHub', JSON.stringify(m));
    expect(ok).toEqual({ ok: true, message: Detections.parse(m) });
    const bad = parseMessage('cameraToHub', JSON.stringify({ ...m, targets: [{ ...((m.targets as object[])[0] ?? {}), score: 'high' }] }));
    expect(bad.ok).toBe(false);
    if (!bad.ok) expect(bad.code).toBe('badMessage');
  });
});
