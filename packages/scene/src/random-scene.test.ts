import { describe, expect, it } from 'vitest';
import { randomMarkerScene } from './random-scene.ts';
import { renderScene } from './render.ts';
import { makeCamera } from './camera.ts';

describe('randomMarkerScene', () => {
  for (const [w, h, count] of [
    [640, 480, 0],
    [640, 480, 20],
    [1280, 720, 1],
    [1920, 1080, 50],
  ] as const) {
    it(`places ${count} visible, non-overlapping markers at ${w}x${h} with distractors`, () => {
      const camera = { ...makeCamera(w, h, { hfovDeg: 65 }), k1: -0.08, k2: 0.01 };
      const scene = randomMarkerScene({ camera, count, distractors: 10, seed: 11 });
      expect(scene.markerIndices.length).toBe(count);
      expect(scene.objects.length).toBeGreaterThan(count);
      const f = renderScene({ ...scene, supersample: 1 }); // truth does not depend on sampling
      expect(f.truth.length).toBe(count);
      expect(f.truth.every((t) => t.visible)).toBe(true);
      const tr = f.truth;
      for (let a = 0; a < tr.length; a++)
        for (let b = a + 1; b < tr.length; b++) {
          const d = Math.hypot(tr[a].centrePx[0] - tr[b].centrePx[0], tr[a].centrePx[1] - tr[b].centrePx[1]);
          expect(d).toBeGreaterThan(tr[a].outerRadiusPx + tr[b].outerRadiusPx);
        }
      // Markers are big enough to detect.
      for (const t of tr) expect(t.outerRadiusPx).toBeGreaterThan(6);
    });
  }

  it('is deterministic for a seed', () => {
    const camera = makeCamera(640, 480);
    const a = randomMarkerScene({ camera, count: 5, distractors: 5, seed: 3 });
    const b = randomMarkerScene({ camera, count: 5, distractors: 5, seed: 3 });
    const c = randomMarkerScene({ camera, count: 5, distractors: 5, seed: 4 });
    expect(a).toEqual(b);
    expect(a).not.toEqual(c);
  });

  it('occluders hide the markers they cover', () => {
    const camera = makeCamera(640, 480);
    const scene = randomMarkerScene({ camera, count: 6, occluders: 2, seed: 5 });
    const f = renderScene({ ...scene, supersample: 2 });
    expect(f.truth.filter((t) => !t.visible).length).toBe(2);
  });

  it('fails with a clear message when the markers cannot fit', () => {
    expect(() => randomMarkerScene({ camera: makeCamera(640, 480), count: 50, distanceRangeM: [0.3, 0.3], maxAttempts: 20 })).toThrow(
      /could not place marker/,
    );
    expect(() => randomMarkerScene({ camera: makeCamera(640, 480), count: -1 })).toThrow(/count/);
  });
});
