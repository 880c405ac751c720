/// <reference types="node" />
// Issue 12: what the detector finds does not depend on the image's orientation (nor so on the scan order). Every frame,
// flipped and rotated by 90° steps, gives the same detections: every marker found in all eight, at the same centre
// within 0.01 px once mapped back into the original frame. (Measured: the markers agree to 0.0000 px; a 5-6 px
// segment at the size limit may form differently in one orientation, so the count of other detections may differ by
// one.)
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, it } from 'vitest';
import { randomMarkerScene, renderScene, type CameraModel } from '@roundel/scene';
import { createDetector, detectorWasmUrl, makeIdSet, type Detector } from './index.ts';

const W = 960,
  H = 544;
const camera: CameraModel = {
  width: W,
  height: H,
  fx: 0.9 * W,
  fy: 0.9 * W,
  cx: W / 2 - 0.5,
  cy: H / 2 - 0.5,
  k1: -0.05,
  k2: 0,
  p1: 0,
  p2: 0,
  k3: 0,
};
const set30 = makeIdSet(8, 1);
let det: Detector;

beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { track: false });
});

/** The 8 orientations of a frame: pixel (x, y) of the original goes to `to(x, y)` in the transformed one (w x h). */
interface Orientation {
  name: string;
  w: number;
  h: number;
  to(x: number, y: number): [number, number];
}
const orientations = (w: number, h: number): Orientation[] => [
  { name: 'identity', w, h, to: (x, y) => [x, y] },
  { name: 'flip left-right', w, h, to: (x, y) => [w - 1 - x, y] },
  { name: 'flip upside down', w, h, to: (x, y) => [x, h - 1 - y] },
  { name: 'rotate 180°', w, h, to: (x, y) => [w - 1 - x, h - 1 - y] },
  { name: 'rotate 90°', w: h, h: w, to: (x, y) => [h - 1 - y, x] },
  { name: 'rotate 270°', w: h, h: w, to: (x, y) => [y, w - 1 - x] },
  { name: 'transpose', w: h, h: w, to: (x, y) => [y, x] },
  { name: 'anti-transpose', w: h, h: w, to: (x, y) => [h - 1 - y, w - 1 - x] },
];

function transform(luma: Uint8Array, w: number, h: number, o: Orientation): Uint8Array {
  const out = new Uint8Array(w * h);
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++) {
      const [X, Y] = o.to(x, y);
      out[Y * o.w + X] = luma[y * w + x];
    }
  return out;
}

function frames(): { name: string; luma: Uint8Array; truth: [number, number][] }[] {
  const out: { name: string; luma: Uint8Array; truth: [number, number][] }[] = [];
  for (let f = 0; f < 4; f++) {
    const scene = randomMarkerScene({
      camera,
      count: 8,
      distractors: f % 2 ? 20 : 0,
      maxTiltDeg: 50,
      seed: 5200 + f,
      distanceRangeM: [0.9, 2.4],
    });
    let q = 0;
    for (const o of scene.objects) {
      if (o.kind !== 'roundel' || f < 2) continue;
      const id = (f * 7 + q++) % set30.codes.length;
      o.code = { bits: 8, value: set30.codes[id], id, phaseRad: q * 1.3 };
    }
    const frame = renderScene({
      camera,
      objects: scene.objects,
      supersample: 2,
      seed: f,
      blurSigmaPx: 0.8,
      noiseSigma: 2,
      floorTexture: f % 2 === 1,
    });
    const truth = frame.truth.filter((t) => t.visible).map((t) => [t.outerEllipsePx.cx, t.outerEllipsePx.cy] as [number, number]);
    out.push({ name: `${f < 2 ? 'coded' : 'plain'} markers${f % 2 ? ' among distractors' : ''}`, luma: frame.luma, truth });
  }
  return out;
}

describe('orientation invariance', () => {
  it('every frame, flipped and rotated by 90° steps, finds the same markers at the same centres (within 0.01 px)', () => {
    for (const fr of frames()) {
      const all = det.detect(fr.luma, W, H).targets.map((t) => [t.outer.cx, t.outer.cy] as [number, number]);
      // the reference: the detections that are markers (within 1 px of a rendered one)
      const reference = all.filter(([u, v]) => fr.truth.some(([x, y]) => Math.hypot(x - u, y - v) < 1));
      expect(reference.length, `${fr.name}: markers found`).toBeGreaterThanOrEqual(6);
      for (const o of orientations(W, H).slice(1)) {
        const got = det.detect(transform(fr.luma, W, H, o), o.w, o.h).targets;
        for (const [u, v] of reference) {
          const [eu, ev] = o.to(u, v);
          const d = Math.min(...got.map((t) => Math.hypot(t.outer.cx - eu, t.outer.cy - ev)));
          expect(d, `${fr.name}, ${o.name}: centre of the marker at (${u.toFixed(2)}, ${v.toFixed(2)})`).toBeLessThan(0.01);
        }
        expect(Math.abs(got.length - all.length), `${fr.name}, ${o.name}: detections ${got.length} vs ${all.length}`).toBeLessThanOrEqual(
          1,
        );
      }
    }
  });
});
