// Motion blur longer than a small ring's paper margin (issue 12, the hard set's "no segment" misses): a roundel of
// 11–14 px radius on its sheet (a margin of 0.3 of its radius) on a dark floor, under a 9–12 px linear blur. Along the
// motion the blur greys the margin and the ring's ink runs through it into the floor; across the motion the ring is too
// thin to hold by itself at any threshold that lighter one merges it at. No dark segment is the ring alone, but its white
// disc is a hole of the merged segment: the detector tries such holes as discs (method 4b) when the frame's other rings
// show the blur (here a second, larger marker, found as usual). Holes of a dark floor and of the clutter on it must not
// become markers.
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, test } from 'vitest';
import { createDetector, detectorWasmUrl, type Detector } from '@roundel/detector';
import { ellipseToPose } from '@roundel/geometry';
import { renderPhoto, type ScenePlanar } from '@roundel/scene';
import { blur, cam, INNER, OUTER, placed } from './detector-blur-scene.ts';

/** An object of outer radius ≈ radiusPx (for a roundel) at pixel (u, v), tilted by 12°. */
const placedAt = (u: number, v: number, radiusPx: number, obj: Partial<ScenePlanar> = {}): ScenePlanar =>
  placed(u, v, radiusPx, 0.2, 0.3, obj);

let det: Detector;
beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
});

describe('a small ring on its sheet on a dark floor, blurred through its margin', () => {
  // (rings of 9–10 px under blurs of 10 px and more, and of 11–13 px under 11–12 px, are still missed at some angles)
  const cases: [number, number][] = [
    [11, 9],
    [12, 10],
    [14, 11],
    [14, 12],
  ];
  for (const [r, len] of cases)
    test(`radius ${r} px, blur ${len} px at 0°, 35°, 80° and 125°: found, centre within 0.5 px`, () => {
      for (const angle of [0, 35, 80, 125]) {
        const frame = renderPhoto({
          camera: cam,
          objects: [placedAt(62, 62, 26), placedAt(160.3, 119.7, r)],
          background: 60,
          floorTexture: true,
          supersample: 3,
          noiseSigma: 1.5,
          seed: r * 100 + angle,
          lineBlur: blur(len, angle),
        });
        det.reset();
        const res = det.detect(frame.luma, frame.width, frame.height);
        const tr = frame.truth[1];
        const why = `r ${r} blur ${len} at ${angle}°: ${res.targets.length} targets, rejections ${JSON.stringify(res.stats.rejections)}`;
        expect(res.targets.length, why).toBe(2);
        const t = res.targets.find((q) => Math.hypot(q.outer.cx - tr.centrePx[0], q.outer.cy - tr.centrePx[1]) < 0.3 * r);
        expect(t, why).toBeDefined();
        if (!t) return;
        const c = ellipseToPose(cam, t.outer, OUTER, { inner: t.inner, innerDiameterM: INNER }).centrePx;
        expect(Math.hypot(c[0] - tr.centrePx[0], c[1] - tr.centrePx[1]), why).toBeLessThan(0.5);
      }
    });

  test('wrong-ratio rings, an "8", discs and holed squares on the same sheets and floor under the same blur: nothing found there', () => {
    const others: Partial<ScenePlanar>[] = [
      { kind: 'ring', innerDiameterM: OUTER * 0.3, paperM: 1.3 * OUTER },
      { kind: 'ring', innerDiameterM: OUTER * 0.6, paperM: 1.3 * OUTER },
      { kind: 'strokes', text: '8o', letterHeightM: 0.1, paperM: 0 } as Partial<ScenePlanar>,
      { kind: 'disc', outerDiameterM: 0.06, paperM: 1.3 * OUTER },
      { kind: 'holedSquare', sideM: 0.1, holeShape: 'round', holeSizeM: 0.045, paperM: 0.14 } as Partial<ScenePlanar>,
    ];
    let found = 0;
    const seen: string[] = [];
    for (const angle of [0, 60, 120])
      for (const [i, o] of others.entries()) {
        const frame = renderPhoto({
          camera: cam,
          objects: [placedAt(62, 62, 26), placedAt(160.3, 119.7, 12, o)],
          background: 60,
          floorTexture: true,
          supersample: 3,
          noiseSigma: 1.5,
          seed: 7 + i * 10 + angle,
          lineBlur: blur(11, angle),
        });
        det.reset();
        const n = det
          .detect(frame.luma, frame.width, frame.height)
          .targets.filter((t) => Math.hypot(t.outer.cx - 160.3, t.outer.cy - 119.7) < 20).length;
        found += n;
        if (n) seen.push(`${o.kind} ${i} at ${angle}°`);
      }
    expect(found, seen.join(', ')).toBe(0);
  });
});
