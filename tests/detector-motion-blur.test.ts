// Motion blur on small rings (issue 12): a linear blur of 8–12 px on markers of 10–20 px radius, as long as the
// ring is wide or longer. Its effect is directional (edges across the motion widen and the ring's dark core greys
// out along it, ink smears beyond the ring's edge there; edges along the motion stay sharp), so the detector measures
// the blur per direction. Before that, these rings failed the dirty-margin (24) and inner-similarity (16) tests. The
// wrong-ratio rings and round letters under the same blur must stay rejected.
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, test } from 'vitest';
import { createDetector, detectorWasmUrl, type Detector } from '@roundel/detector';
import { ellipseToPose } from '@roundel/geometry';
import { renderPhoto, type ScenePlanar } from '@roundel/scene';
import { blur, cam, INNER, OUTER, placed } from './detector-blur-scene.ts';

/** A roundel (or another object) of outer radius ≈ radiusPx at the frame's centre, tilted by 9°. */
const placedAtCentre = (radiusPx: number, obj: Partial<ScenePlanar> = {}): ScenePlanar => placed(160.3, 119.7, radiusPx, 0.15, 0.3, obj);

let det: Detector;

/** A ring of radius r px under a `len` px motion blur at 0°, 50° and 110°: found once, centre within 0.3 px, ratio within 10 %. */
function expectFoundUnderBlur(r: number, len: number): void {
  for (const angle of [0, 50, 110]) {
    const frame = renderPhoto({
      camera: cam,
      objects: [placedAtCentre(r)],
      background: 150,
      supersample: 3,
      noiseSigma: 1,
      seed: r * 100 + angle,
      lineBlur: blur(len, angle),
    });
    det.reset();
    const res = det.detect(frame.luma, frame.width, frame.height);
    const tr = frame.truth[0];
    const why = `r ${r} blur ${len} at ${angle}°: ${res.targets.length} targets, rejections ${JSON.stringify(res.stats.rejections)}`;
    expect(res.targets.length, why).toBe(1);
    const t = res.targets[0];
    const c = ellipseToPose(cam, t.outer, OUTER, { inner: t.inner, innerDiameterM: INNER }).centrePx;
    const err = Math.hypot(c[0] - tr.centrePx[0], c[1] - tr.centrePx[1]);
    const ratio = Math.sqrt((t.inner.a * t.inner.b) / (t.outer.a * t.outer.b)) / (INNER / OUTER);
    expect(err, why).toBeLessThan(0.3);
    expect(Math.abs(ratio - 1), why).toBeLessThan(0.1);
  }
}

beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
});

describe('motion blur as long as the ring is wide, on 10–20 px rings', () => {
  const cases: [number, number][] = [
    [10, 8],
    [12, 10],
    [15, 12],
    [20, 12],
  ];
  for (const [r, len] of cases)
    test(`radius ${r} px, blur ${len} px at 0°, 50° and 110°: found, centre within 0.3 px, diameter ratio within 10 %`, () => {
      expectFoundUnderBlur(r, len);
    });
});

describe('motion blur longer than the white disc is wide (2 r_in = 7.4 px and 9 px)', () => {
  // The disc's middle never gets back to white and, along the motion, the ring never gets to black: the straight-edge
  // picture of the blur no longer says where the level crossings are. The model of the blurred ring does (motionfit.ts);
  // before it these rings failed the inner-similarity (16) and inner-inlier (11) tests.
  const cases: [number, number][] = [
    [9, 8],
    [11, 10],
  ];
  for (const [r, len] of cases)
    test(`radius ${r} px, blur ${len} px at 0°, 50° and 110°: found, centre within 0.3 px, diameter ratio within 10 %`, () => {
      expectFoundUnderBlur(r, len);
    });
});

describe('what is not a marker stays rejected under the same blur', () => {
  test('rings of inner/outer 0.30 and 0.60 and a round letter "O", 9–20 px, blur 8–12 px: no detection', () => {
    const objs: ScenePlanar[] = [];
    for (const r of [9, 12, 20]) {
      objs.push(
        placedAtCentre(r, { kind: 'ring', outerDiameterM: OUTER, innerDiameterM: OUTER * 0.3, paperM: 0.16 } as Partial<ScenePlanar>),
      );
      objs.push(
        placedAtCentre(r, { kind: 'ring', outerDiameterM: OUTER, innerDiameterM: OUTER * 0.6, paperM: 0.16 } as Partial<ScenePlanar>),
      );
      objs.push(placedAtCentre(r, { kind: 'strokes', text: 'O', letterHeightM: OUTER, paperM: 0.03 } as Partial<ScenePlanar>));
    }
    for (const [i, obj] of objs.entries())
      for (const [len, angle] of [
        [8, 20],
        [12, 100],
      ]) {
        const frame = renderPhoto({
          camera: cam,
          objects: [obj],
          background: 150,
          supersample: 3,
          noiseSigma: 1,
          seed: i,
          lineBlur: blur(len, angle),
        });
        det.reset();
        const res = det.detect(frame.luma, frame.width, frame.height);
        expect(res.targets.length, `${obj.kind} ${i}, blur ${len} at ${angle}°`).toBe(0);
      }
  });
});
