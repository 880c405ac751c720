/// <reference types="node" />
// Issue 8 "Must show", through detect() itself (ID decoding on by default) on rendered frames: coded roundels at
// ≥ 20 px radius, tilts ≤ 50°, optical blur σ 0.5–1.2, motion blur, noise σ 1–4, a third with lens distortion.
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, it } from 'vitest';
import {
  projectPoint,
  randomMarkerScene,
  renderScene,
  rotationFromTiltYaw,
  undistortPixel,
  type CameraModel,
  type ScenePlanar,
} from '@roundel/scene';
import { ellipseToPose } from '@roundel/geometry';
import { createDetector, detectorWasmUrl, makeIdSet, resolvePoseByCode, type Detector, type Target } from './index.ts';

const W = 960,
  H = 540;
const pinhole: CameraModel = {
  width: W,
  height: H,
  fx: 0.9 * W,
  fy: 0.9 * W,
  cx: W / 2 - 0.5,
  cy: H / 2 - 0.5,
  k1: 0,
  k2: 0,
  p1: 0,
  p2: 0,
  k3: 0,
};
const distorted: CameraModel = { ...pinhole, k1: -0.1, k2: 0.02 };
const set30 = makeIdSet(8, 1);
let det: Detector;

beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { track: false });
});

const angleDiff = (a: number, b: number): number => Math.abs(((a - b + 3 * Math.PI) % (2 * Math.PI)) - Math.PI);
const normalErrDeg = (n: ArrayLike<number>, m: ArrayLike<number>): number =>
  (Math.acos(Math.min(1, n[0] * m[0] + n[1] * m[1] + n[2] * m[2])) * 180) / Math.PI;

describe('marker IDs in detect()', () => {
  it('≥ 99.9 % of ≥ 20 px coded markers read right (30 IDs), yaw median ≤ 2°, the code picks a pose with normal error ≤ 3° in ≥ 99 %', () => {
    let total = 0,
      detected = 0,
      correct = 0,
      wrong = 0,
      unknown = 0,
      poseN = 0,
      poseOk = 0,
      poseGeometryOk = 0;
    const seen = new Set<number>(),
      yawErrDeg: number[] = [];
    const ranges: [number, number][] = [
      [0.9, 1.5],
      [1.4, 2.0],
      [1.9, 2.6],
    ];
    for (let f = 0; f < 62; f++) {
      const camera = f % 3 === 2 ? distorted : pinhole;
      const scene = randomMarkerScene({ camera, count: 18, maxTiltDeg: 50, seed: 3100 + f, distanceRangeM: ranges[f % 3] });
      let q = 0;
      for (const [i, o] of scene.objects.entries()) {
        if (o.kind !== 'roundel') continue;
        const id = (f * 11 + q++) % set30.codes.length;
        o.code = { bits: 8, value: set30.codes[id], id, phaseRad: (i * 2.399 + f * 0.37) % (2 * Math.PI) };
      }
      const frame = renderScene({
        camera,
        objects: scene.objects,
        supersample: 2,
        seed: f,
        blurSigmaPx: [0.5, 0.8, 1.0, 1.2][f % 4],
        noiseSigma: [1, 2, 3, 4][(f >> 2) % 4],
        motionBlur: f % 3 === 1 ? { velocityMps: [0.3 * Math.cos(f), 0.3 * Math.sin(f), 0], exposureMs: 16, steps: 4 } : undefined,
      });
      const r = det.detect(frame.luma, W, H);
      expect(r.stats.timingsMs.ids).toBeGreaterThanOrEqual(0);
      const cam = {
        project: (p: [number, number, number]) => projectPoint(camera, p) as [number, number],
        unproject: (u: number, v: number) => undistortPixel(camera, u, v) as [number, number],
      };
      for (const t of frame.truth) {
        if (!t.visible || t.outerRadiusPx < 20) continue;
        total++;
        const g = r.targets.find((x) => Math.hypot(x.outer.cx - t.outerEllipsePx.cx, x.outer.cy - t.outerEllipsePx.cy) < 3);
        if (!g) continue;
        detected++;
        if (g.id === null || g.id === undefined) {
          unknown++;
          continue;
        }
        if (g.id !== t.id) {
          wrong++;
          continue;
        }
        correct++;
        seen.add(g.id);
        expect(g.idReason).toBe('ok');
        expect(g.idConfidence).toBeGreaterThanOrEqual(0.5);
        const pz = ellipseToPose(camera, g.outer, 0.122, { inner: g.inner, innerDiameterM: 0.05 });
        const c = resolvePoseByCode(g, pz, pz.alternative, cam, { discriminationPx: pz.discriminationPx });
        poseN++;
        if (normalErrDeg(c.normal, t.normal) <= 3) poseOk++;
        if (normalErrDeg(pz.normal, t.normal) <= 3) poseGeometryOk++;
        yawErrDeg.push((angleDiff(c.yawRad!, t.yawRad!) * 180) / Math.PI);
      }
    }
    yawErrDeg.sort((a, b) => a - b);
    const med = yawErrDeg[yawErrDeg.length >> 1];
    console.log(
      `detect() IDs: ${total} coded markers ≥ 20 px, detected ${detected}, correct ${correct}, unknown ${unknown}, wrong ${wrong}, ${seen.size} IDs; ` +
        `yaw error (chosen pose) median ${med.toFixed(2)}°, p95 ${yawErrDeg[Math.floor(0.95 * yawErrDeg.length)].toFixed(2)}°; ` +
        `normal ≤ 3°: code + inner ellipse ${poseOk}/${poseN} (${((100 * poseOk) / poseN).toFixed(1)} %), ellipseToPose alone ${poseGeometryOk}/${poseN}`,
    );
    expect(total).toBeGreaterThanOrEqual(1000);
    expect(detected / total).toBeGreaterThanOrEqual(0.95);
    expect(wrong).toBe(0);
    expect(correct / detected).toBeGreaterThanOrEqual(0.999);
    expect(seen.size).toBe(30);
    expect(med).toBeLessThanOrEqual(2);
    expect(poseOk / poseN).toBeGreaterThanOrEqual(0.99);
    expect(poseOk).toBeGreaterThan(poseGeometryOk);
  }, 120_000);

  it('options: off gives no ID fields, a Hamming-2 set reads its own IDs, plain roundels are unknown (lowContrast), bad options throw', async () => {
    const set16 = makeIdSet(8, 2);
    const objects: ScenePlanar[] = [
      {
        kind: 'roundel',
        position: [-0.15, 0, 0.9],
        R: rotationFromTiltYaw(0.5, 0.2, 0.3),
        code: { bits: 8, value: set16.codes[11], id: 11 },
      },
      { kind: 'roundel', position: [0.15, 0.02, 0.9], R: rotationFromTiltYaw(0.3, 1.2, 0) },
    ];
    const frame = renderScene({ camera: pinhole, objects, supersample: 2, blurSigmaPx: 0.8, noiseSigma: 2 });
    const d2 = await createDetector(readFileSync(detectorWasmUrl), { track: false, ids: { minHamming: 2 } });
    const byX = (ts: Target[]) => [...ts].sort((a, b) => a.outer.cx - b.outer.cx);
    const [coded, plain] = byX(d2.detect(frame.luma, W, H).targets);
    expect(coded.id).toBe(11);
    expect(coded.yaw).toBeTypeOf('number');
    expect(coded.code?.transitionK.length).toBeGreaterThanOrEqual(4);
    expect(plain.id).toBeNull();
    expect(plain.idReason).toBe('lowContrast');
    expect(plain.yaw).toBeUndefined();
    d2.setOptions({ ids: { enabled: false } });
    expect(d2.options.ids).toEqual({ enabled: false, bits: 8, minHamming: 2, minRadiusPx: 20, minConfidence: 0.5 });
    const off = d2.detect(frame.luma, W, H);
    expect(off.targets.every((t) => t.id === undefined && t.idConfidence === undefined)).toBe(true);
    expect(off.stats.timingsMs.ids).toBe(0);
    expect(() => d2.setOptions({ ids: { bits: 2 } })).toThrow('detector option ids.bits must be an integer in [3, 16], got 2');
    expect(() => d2.setOptions({ ids: { minConfidence: 1.5 } })).toThrow(
      'detector option ids.minConfidence must be a number in [0, 1], got 1.5',
    );
    expect(() => d2.setOptions({ ids: { enabled: true, bits: 8, minHamming: 5 } })).toThrow(
      'detector option ids: 8 bits at Hamming distance 5 give no IDs; lower ids.minHamming or raise ids.bits',
    );
    expect(() => d2.setOptions({ ids: { size: 3 } as never })).toThrow(/unknown detector option "ids.size"/);
    expect(() => d2.setOptions({ ids: 5 as never })).toThrow(/detector option ids must be an object/);
    expect(d2.options.ids.enabled).toBe(false); // a rejected patch changes nothing
  });
});
