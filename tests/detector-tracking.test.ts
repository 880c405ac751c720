// The tracked fast path (no fills, refined from last frame's ellipses) against exact truth, and the zero-copy frame plane.
import { readFileSync } from 'node:fs';
import { describe, expect, test } from 'vitest';
import { createDetector, detectorWasmUrl, type Target } from '@roundel/detector';
import { ellipseToPose, type CameraModel, type Vec3 } from '@roundel/geometry';
import { createRng, facingCamera, makeCamera, renderScene, type RenderedFrame, type ScenePlanar } from '@roundel/scene';

const OUTER = 0.122,
  INNER = 0.05,
  deg = Math.PI / 180;
const cam: CameraModel = makeCamera(1280, 720, {
  fx: 1000,
  fy: 1000,
  cx: 641.3,
  cy: 358.2,
  k1: -0.12,
  k2: 0.06,
  p1: 0.0006,
  p2: -0.0004,
  k3: 0,
});
const wasm = readFileSync(detectorWasmUrl);
const median = (xs: number[]) => {
  const s = [...xs].sort((a, b) => a - b);
  return s[s.length >> 1];
};
const at = (u: number, v: number, z: number): Vec3 => [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z];

/** Centre (px) and 3D (fraction of distance) errors of each truth marker's nearest detection. */
function errors(frame: RenderedFrame, targets: Target[]): { centre: number[]; rel: number[]; misses: number } {
  const centre: number[] = [],
    rel: number[] = [];
  let misses = 0;
  for (const tr of frame.truth) {
    let best: { d: number; p: Vec3 } | null = null;
    for (const t of targets) {
      const pose = ellipseToPose(cam, t.outer, OUTER, { inner: t.inner, innerDiameterM: INNER });
      const d = Math.hypot(pose.centrePx[0] - tr.centrePx[0], pose.centrePx[1] - tr.centrePx[1]);
      if (!best || d < best.d) best = { d, p: pose.position };
    }
    if (!best || best.d > 0.5 * tr.outerRadiusPx) {
      misses++;
      continue;
    }
    centre.push(best.d);
    rel.push(Math.hypot(best.p[0] - tr.position[0], best.p[1] - tr.position[1], best.p[2] - tr.position[2]) / tr.distanceM);
  }
  return { centre, rel, misses };
}

/** Short sequences: markers at 0.5–4 m, tilted 0–60°, drifting up to 1.5 px per frame, light blur and noise. */
function sequences(): RenderedFrame[][] {
  const rng = createRng(11);
  const out: RenderedFrame[][] = [];
  let seed = 1;
  for (const [z, count] of [
    [0.5, 1],
    [1.5, 3],
    [3, 6],
    [4, 6],
  ] as const) {
    for (const tiltDeg of [0, 30, 60]) {
      const specs = Array.from({ length: count }, (_, k) => ({
        u: count === 1 ? cam.cx : 200 + (((k % 3) + 0.5) / 3) * 880,
        v: count === 1 ? cam.cy : 90 + ((Math.floor(k / 3) + 0.5) / Math.ceil(count / 3)) * 540,
        a: rng() * Math.PI,
        b: rng() * Math.PI,
        du: (rng() - 0.5) * 3,
        dv: (rng() - 0.5) * 3,
      }));
      out.push(
        Array.from({ length: 4 }, (_, f) =>
          renderScene({
            camera: cam,
            supersample: 4,
            noiseSigma: 1.5,
            blurSigmaPx: 0.6,
            seed: seed++,
            objects: specs.map((s): ScenePlanar => {
              const p = at(s.u + s.du * f, s.v + s.dv * f, z);
              return {
                kind: 'roundel',
                position: p,
                R: facingCamera(p, tiltDeg * deg, s.a, s.b),
                outerDiameterM: OUTER,
                innerDiameterM: INNER,
              };
            }),
          }),
        ),
      );
    }
  }
  return out;
}

describe('tracked fast path', () => {
  test('stays as precise as the cold pass: centre ≤ 0.05 px, 3D ≤ 0.1 % of distance (medians), and never falls back on moving markers', async () => {
    const seqs = sequences();
    const cold = await createDetector(wasm, { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
    const det = await createDetector(wasm, { outerDiameterM: OUTER, innerDiameterM: INNER, track: true, fullScanEvery: 1e9 });
    const c = { centre: [] as number[], rel: [] as number[], misses: 0 },
      t = { centre: [] as number[], rel: [] as number[], misses: 0 };
    let fullScans = 0;
    for (const seq of seqs) {
      det.reset();
      seq.forEach((frame, k) => {
        const r = det.detect(frame.luma, frame.width, frame.height);
        if (k === 0) return;
        if (r.stats.fullScan) fullScans++;
        const e = errors(frame, r.targets),
          ec = errors(frame, cold.detect(frame.luma, frame.width, frame.height).targets);
        t.centre.push(...e.centre);
        t.rel.push(...e.rel);
        t.misses += e.misses;
        c.centre.push(...ec.centre);
        c.rel.push(...ec.rel);
        c.misses += ec.misses;
      });
    }
    const summary = {
      markers: t.centre.length,
      tracked: { centrePx: median(t.centre), relPct: 100 * median(t.rel) },
      cold: { centrePx: median(c.centre), relPct: 100 * median(c.rel) },
      fullScans,
    };
    console.log('tracked vs cold', JSON.stringify(summary));
    expect(t.misses).toBe(0);
    expect(fullScans).toBe(0);
    expect(median(t.centre)).toBeLessThanOrEqual(0.05);
    expect(median(t.rel)).toBeLessThanOrEqual(0.001);
    // within 2.5× of the cold pass's own error
    expect(median(t.rel)).toBeLessThanOrEqual(2.5 * median(c.rel) + 1e-4);
  });
});

describe('frameBuffer (zero-copy input)', () => {
  test('detecting on the plane gives the same targets as detecting a copy, and a new size gives a new plane', async () => {
    const frame = renderScene({
      camera: cam,
      supersample: 2,
      noiseSigma: 1,
      seed: 3,
      objects: [0, 1, 2].map((k): ScenePlanar => {
        const p = at(300 + 300 * k, 360, 1.5);
        return { kind: 'roundel', position: p, R: facingCamera(p, 0.3, k, 0) };
      }),
    });
    const a = await createDetector(wasm, { track: false });
    const b = await createDetector(wasm, { track: false });
    const plane = b.frameBuffer(frame.width, frame.height);
    // room for a whole I420 frame (luma first, stride = width), e.g. VideoFrame.copyTo straight into it
    expect(plane.length).toBeGreaterThanOrEqual(frame.width * frame.height + 2 * Math.ceil(frame.width / 2) * Math.ceil(frame.height / 2));
    plane.set(frame.luma);
    const ra = a.detect(frame.luma, frame.width, frame.height),
      rb = b.detect(plane, frame.width, frame.height);
    expect(rb.targets.length).toBe(3);
    expect(rb.targets.map((t) => t.outer)).toEqual(ra.targets.map((t) => t.outer));
    expect(plane.subarray(0, frame.width * frame.height)).toEqual(frame.luma); // detect() leaves the plane as it was
    const small = b.frameBuffer(640, 480);
    expect(small.length).toBeGreaterThanOrEqual((640 * 480 * 3) / 2);
    expect(() => b.frameBuffer(0, 10)).toThrow(/width/);
  });
});
