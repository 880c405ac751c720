// Motion blur on an over-exposed print (issue 12, the hard set's gain × motion-blur misses): a roundel of 10–20 px
// radius whose paper the sensor clips (gain 1.4–1.8 after the blur), under an 8–11 px linear blur. The blurred edge
// rises at the unclipped contrast over the blur's length and the sensor cuts it off where the paper clips, so the
// contrast over the edge's slope reads the blur short (by the clipped contrast over the unclipped one) and the
// mid-level crossings along the motion lie inside the ring's band. The detector reads the blur's length from how much
// the band narrows along the motion and models the clipped ramp (motion.ts, motionfit.ts); the ring is found and its
// centre and ratio are right. Wrong-ratio rings under the same blur and clipping stay rejected.
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, test } from 'vitest';
import { createDetector, detectorWasmUrl, type Detector } from '@roundel/detector';
import { ellipseToPose } from '@roundel/geometry';
import { renderPhoto, type ScenePlanar } from '@roundel/scene';
import { blur, cam, INNER, OUTER, placed } from './detector-blur-scene.ts';

const placedAt = (u: number, v: number, radiusPx: number, tilt: number, obj: Partial<ScenePlanar> = {}): ScenePlanar =>
  placed(u, v, radiusPx, tilt, 0.7, obj);
const render = (obj: ScenePlanar, gain: number, len: number, angle: number, seed: number) =>
  renderPhoto({
    camera: cam,
    objects: [obj],
    floorTexture: true,
    supersample: 3,
    noiseSigma: 3,
    seed,
    lineBlur: blur(len, angle),
    gain,
  });

let det: Detector;
beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
});

describe('a motion-blurred ring on paper the sensor clips', () => {
  // radius px, tilt rad, gain, blur px
  const cases: [number, number, number, number][] = [
    [13, 0.2, 1.6, 9],
    [16, 0.6, 1.6, 9],
    [20, 0.6, 1.8, 9],
    [20, 0.2, 1.6, 12],
  ];
  for (const [r, tilt, gain, len] of cases)
    test(`radius ${r} px, tilt ${tilt} rad, gain ${gain}, blur ${len} px at 0°, 60° and 120°: found, centre within 0.06 r`, () => {
      for (const angle of [0, 60, 120]) {
        const frame = render(placedAt(160.3, 119.7, r, tilt), gain, len, angle, r * 100 + angle);
        det.reset();
        const res = det.detect(frame.luma, frame.width, frame.height);
        const tr = frame.truth[0];
        const why = `r ${r} gain ${gain} blur ${len} at ${angle}°: ${res.targets.length} targets, rejections ${JSON.stringify(res.stats.rejections)}`;
        const t = res.targets.find((q) => Math.hypot(q.outer.cx - tr.centrePx[0], q.outer.cy - tr.centrePx[1]) < 0.3 * r);
        expect(t, why).toBeDefined();
        if (!t) continue;
        const c = ellipseToPose(cam, t.outer, OUTER, { inner: t.inner, innerDiameterM: INNER }).centrePx;
        expect(Math.hypot(c[0] - tr.centrePx[0], c[1] - tr.centrePx[1]), why).toBeLessThan(0.06 * r);
      }
    });

  test('rings of inner/outer 0.3 and 0.6 under the same blur and clipping: not found', () => {
    const seen: string[] = [];
    for (const angle of [0, 70, 140])
      for (const ratio of [0.3, 0.6])
        for (const [r, gain, len] of [
          [14, 1.4, 6],
          [20, 1.6, 9],
        ]) {
          const frame = render(
            placedAt(160.3, 119.7, r, 0.4, { kind: 'ring', innerDiameterM: OUTER * ratio, paperM: 1.3 * OUTER }),
            gain,
            len,
            angle,
            5 + angle,
          );
          det.reset();
          const n = det.detect(frame.luma, frame.width, frame.height).targets.length;
          if (n) seen.push(`ratio ${ratio} r ${r} at ${angle}°`);
        }
    expect(seen.join(', ')).toBe('');
  });
});
