// Noisy, blurred edges on small tilted rings (issue 12's combined degradations: Gaussian blur σ 1–2.5 px, read noise
// σ 4–10 plus shot noise, JPEG 60–90). The inner edge's roundness (1 − b/a of the inner ellipse seen in the outer one's
// unit-circle frame) scatters with the edge points: it is twice the amplitude of the edge's cos 2θ term over r, and
// that amplitude, fitted from the same points as the radius, scatters √2 times as much as the radius does. Before
// the inner-similarity test allowed for that (2√2 × the ratio test's fit noise), 5 of these 24 rings failed it (16).
// What is not a marker must stay rejected under the same noise and blur.
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, test } from 'vitest';
import { createDetector, detectorWasmUrl, type Detector } from '@roundel/detector';
import { facingCamera, makeCamera, renderPhoto, type ScenePlanar, type Vec3 } from '@roundel/scene';

const OUTER = 0.122,
  INNER = 0.05;
const cam = makeCamera(320, 240, { fx: 400, fy: 400, cx: 160.3, cy: 119.7 });
const at = (u: number, v: number, z: number): Vec3 => [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z];
/** An object of outer radius ≈ radiusPx at the frame's centre, tilted by 45° about an axis at angle axis. */
function placed(radiusPx: number, axis: number, obj: Partial<ScenePlanar> = {}): ScenePlanar {
  const p = at(160.3, 119.7, (cam.fx * OUTER) / 2 / radiusPx);
  return {
    kind: 'roundel',
    position: p,
    R: facingCamera(p, Math.PI / 4, axis, 0.2),
    outerDiameterM: OUTER,
    innerDiameterM: INNER,
    ...obj,
  } as ScenePlanar;
}
const degrade = { background: 150, supersample: 3, blurSigmaPx: 1.8, noiseSigma: 9, shotNoise: 1, jpegQuality: 70 };

let det: Detector;
beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
});

describe('small tilted rings under blur σ 1.8 px, noise σ 9 and JPEG 70', () => {
  test('radius 12–14 px, tilt 45° about 24 axes: at least 23 of 24 found, none false', () => {
    let found = 0,
      falses = 0;
    const why: string[] = [];
    for (let s = 0; s < 24; s++) {
      const frame = renderPhoto({ camera: cam, objects: [placed(12 + (s % 3), s * 0.7)], seed: 500 + s, ...degrade });
      det.reset();
      const res = det.detect(frame.luma, frame.width, frame.height);
      const tr = frame.truth[0];
      const hit = res.targets.some((t) => Math.hypot(t.outer.cx - tr.centrePx[0], t.outer.cy - tr.centrePx[1]) < 0.3 * tr.outerRadiusPx);
      if (hit) found++;
      else {
        const e = det.explain(frame.luma, frame.width, frame.height, [{ u: tr.centrePx[0], v: tr.centrePx[1], rPx: tr.outerRadiusPx }]);
        why.push(`ring ${s}: ${e[0].reason}`);
      }
      falses += res.targets.length - (hit ? 1 : 0);
    }
    console.log(`noisy small rings: ${found}/24 found, ${falses} false; ${why.join(', ')}`);
    expect(found, why.join(', ')).toBeGreaterThanOrEqual(23);
    expect(falses).toBe(0);
  });

  test('wrong-ratio rings (0.30, 0.60), a round letter "O" and a holed square, 12–14 px, under the same: no detection', () => {
    const objs = (r: number, axis: number): ScenePlanar[] => [
      placed(r, axis, { kind: 'ring', outerDiameterM: OUTER, innerDiameterM: OUTER * 0.3, paperM: 0.16 } as Partial<ScenePlanar>),
      placed(r, axis, { kind: 'ring', outerDiameterM: OUTER, innerDiameterM: OUTER * 0.6, paperM: 0.16 } as Partial<ScenePlanar>),
      placed(r, axis, { kind: 'strokes', text: 'O', letterHeightM: OUTER, paperM: 0.03 } as Partial<ScenePlanar>),
      placed(r, axis, {
        kind: 'holedSquare',
        sideM: OUTER,
        holeShape: 'round',
        holeSizeM: OUTER * 0.41,
        paperM: 0.16,
      } as Partial<ScenePlanar>),
    ];
    for (let s = 0; s < 6; s++)
      for (const [i, obj] of objs(12 + (s % 3), s * 1.1).entries()) {
        const frame = renderPhoto({ camera: cam, objects: [obj], seed: 700 + 10 * s + i, ...degrade });
        det.reset();
        const res = det.detect(frame.luma, frame.width, frame.height);
        expect(res.targets.length, `${obj.kind} ${i} at axis ${s}`).toBe(0);
      }
  });
});
