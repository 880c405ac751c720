/// <reference types="node" />
// Identity decoding on rendered frames: @roundel/scene coded roundels → the real detector → decodeTarget.
import { readFileSync } from 'node:fs';
import { beforeAll, describe, expect, it } from 'vitest';
import {
  randomMarkerScene,
  renderScene,
  rotationFromTiltYaw,
  undistortPixel,
  type CameraModel,
  type RenderedFrame,
  type ScenePlanar,
} from '@roundel/scene';
import { ellipseToPose } from '@roundel/geometry';
import { createDetector, detectorWasmUrl, type Detector, type Target } from './index.ts';
import { makeIdSet } from './idcode.ts';
import { decodeTarget, planeYaw } from './decode.ts';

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
const set = makeIdSet(8, 1);
let det: Detector;

beforeAll(async () => {
  det = await createDetector(readFileSync(detectorWasmUrl), { track: false });
});

const angleDiff = (a: number, b: number): number => Math.abs(((a - b + 3 * Math.PI) % (2 * Math.PI)) - Math.PI);
const match = (targets: Target[], cx: number, cy: number): Target | undefined =>
  targets.find((g) => Math.hypot(g.outer.cx - cx, g.outer.cy - cy) < 2);

/** Puts codes on every roundel: IDs cycle through the set, random phase. */
function codeScene(objects: ScenePlanar[], first: number, seed: number): void {
  let q = 0;
  objects.forEach((o, i) => {
    if (o.kind !== 'roundel') return;
    const id = (first + q++) % set.codes.length;
    o.code = { bits: 8, value: set.codes[id], id, phaseRad: (i * 2.399 + seed * 0.7) % (2 * Math.PI) };
  });
}

describe('decodeTarget on rendered frames', () => {
  it('≥ 99.9 % correct IDs at ≥ 20 px radius, tilts ≤ 50°, blur σ ≤ 1, noise σ ≤ 3; yaw median ≤ 2°', () => {
    let total = 0,
      detected = 0,
      correct = 0,
      wrong = 0,
      unknown = 0;
    const yawErrDeg: number[] = [],
      imageYawErrDeg: number[] = [],
      seen = new Set<number>();
    let poseN = 0,
      poseGeometryOk = 0,
      poseCodeOk = 0;
    const normalErrDeg = (n: ArrayLike<number>, m: ArrayLike<number>): number =>
      (Math.acos(Math.min(1, n[0] * m[0] + n[1] * m[1] + n[2] * m[2])) * 180) / Math.PI;
    const ranges: [number, number][] = [
      [0.9, 1.5],
      [1.4, 2.0],
      [1.9, 2.6],
    ];
    for (let f = 0; f < 21; f++) {
      const camera = f % 3 === 2 ? distorted : pinhole;
      const scene = randomMarkerScene({ camera, count: 14, maxTiltDeg: 50, seed: 500 + f, distanceRangeM: ranges[f % 3] });
      codeScene(scene.objects, f * 14, f);
      const frame: RenderedFrame = renderScene({
        camera,
        objects: scene.objects,
        supersample: 2,
        seed: f,
        blurSigmaPx: [0.5, 0.8, 1.0][f % 3 === 0 ? 2 : (f >> 1) % 3],
        noiseSigma: [1, 2, 3][(f >> 2) % 3],
      });
      const r = det.detect(frame.luma, W, H);
      for (const t of frame.truth) {
        if (!t.visible || t.outerRadiusPx < 20) continue;
        total++;
        const g = match(r.targets, t.outerEllipsePx.cx, t.outerEllipsePx.cy);
        if (!g) continue;
        detected++;
        const d = decodeTarget(frame.luma, W, H, g, {
          pose: { position: t.position, normal: t.normal },
          unproject: (u, v) => undistortPixel(camera, u, v),
        });
        if (d.id === null) {
          unknown++;
          continue;
        }
        if (d.id !== t.id) {
          wrong++;
          continue;
        }
        correct++;
        seen.add(d.id);
        if (camera === pinhole) {
          // the two pose solutions; the code's transitions pick one
          const pz = ellipseToPose(camera, g.outer, 0.122, { inner: g.inner, innerDiameterM: 0.05 });
          const c = decodeTarget(frame.luma, W, H, g, { poseCandidates: [pz, pz.alternative], camera });
          poseN++;
          if (normalErrDeg(pz.normal, t.normal) <= 3) poseGeometryOk++;
          if (normalErrDeg((c.poseIndex === 1 ? pz.alternative : pz).normal, t.normal) <= 3) poseCodeOk++;
        }
        yawErrDeg.push((angleDiff(d.yawRad!, t.yawRad!) * 180) / Math.PI);
        imageYawErrDeg.push((angleDiff(d.imageYawRad!, t.imageYawRad!) * 180) / Math.PI);
      }
    }
    yawErrDeg.sort((a, b) => a - b);
    imageYawErrDeg.sort((a, b) => a - b);
    const med = yawErrDeg[yawErrDeg.length >> 1],
      p95 = yawErrDeg[Math.floor(0.95 * yawErrDeg.length)];
    console.log(
      `coded markers ≥ 20 px: ${total}, detected ${detected}, correct ${correct}, unknown ${unknown}, wrong ${wrong}; ` +
        `yaw error median ${med.toFixed(2)}°, p95 ${p95.toFixed(2)}°, max ${yawErrDeg.at(-1)!.toFixed(2)}°; image yaw median ${imageYawErrDeg[imageYawErrDeg.length >> 1].toFixed(2)}°; ` +
        `pose normal ≤ 3°: ellipseToPose ${poseGeometryOk}/${poseN}, chosen by the code ${poseCodeOk}/${poseN}`,
    );
    expect(total).toBeGreaterThanOrEqual(250);
    expect(detected / total).toBeGreaterThanOrEqual(0.95); // the code band must not break detection
    expect(wrong).toBe(0);
    expect(correct / detected).toBeGreaterThanOrEqual(0.999);
    expect(seen.size).toBe(30);
    expect(med).toBeLessThanOrEqual(2);
    expect(poseCodeOk).toBeGreaterThanOrEqual(poseGeometryOk);
    expect(poseCodeOk / poseN).toBeGreaterThanOrEqual(0.95);
  }, 60_000);

  it('below 20 px: unknown, never a wrong ID', () => {
    let wrong = 0,
      decoded = 0,
      total = 0,
      visible = 0,
      wrongUngated = 0,
      rightUngated = 0;
    for (let f = 0; f < 4; f++) {
      const scene = randomMarkerScene({ camera: pinhole, count: 16, maxTiltDeg: 50, seed: 700 + f, distanceRangeM: [2.7, 3.6] });
      codeScene(scene.objects, f * 16, f);
      const frame = renderScene({ camera: pinhole, objects: scene.objects, supersample: 2, blurSigmaPx: 1, noiseSigma: 3, seed: f });
      const r = det.detect(frame.luma, W, H);
      for (const t of frame.truth) {
        if (!t.visible) continue;
        if (t.outerRadiusPx < 20) visible++;
        const g = match(r.targets, t.outerEllipsePx.cx, t.outerEllipsePx.cy);
        if (!g || Math.sqrt(g.outer.a * g.outer.b) >= 20) continue;
        total++;
        const d = decodeTarget(frame.luma, W, H, g);
        expect(d.reason).toBe('small');
        if (d.id !== null) {
          decoded++;
          if (d.id !== t.id) wrong++;
        }
        const u = decodeTarget(frame.luma, W, H, g, { minOuterRadiusPx: 0 });
        if (u.id !== null) {
          if (u.id === t.id) rightUngated++;
          else wrongUngated++;
        }
      }
    }
    console.log(
      `small coded markers: ${visible} visible, ${total} detected; without the 20 px gate: ${rightUngated} right, ${wrongUngated} wrong`,
    );
    expect(total).toBeGreaterThanOrEqual(10);
    expect(decoded).toBe(0);
    expect(wrong).toBe(0);
  }, 30_000);

  it('a plain (uncoded) roundel is unknown, not a guessed ID; bad input throws a clear error', () => {
    const objects: ScenePlanar[] = [{ kind: 'roundel', position: [0, 0, 0.8], R: rotationFromTiltYaw(0.4, 0.3, 0) }];
    const frame = renderScene({ camera: pinhole, objects, supersample: 2, blurSigmaPx: 0.8, noiseSigma: 2 });
    const g = det.detect(frame.luma, W, H).targets[0];
    expect(g).toBeDefined();
    const d = decodeTarget(frame.luma, W, H, g);
    expect(d.id).toBeNull();
    expect(d.reason).toBe('lowContrast');
    expect(() => decodeTarget(frame.luma, W, H, g, { minConfidence: 2 })).toThrow(/minConfidence: expected 0\.\.1/);
    expect(() => decodeTarget(frame.luma.subarray(0, 100), W, H, g)).toThrow(/luma: expected at least/);
  });

  it('yaw follows the marker spin (fronto-parallel and tilted), and matches the image angle when facing the camera', () => {
    for (const tilt of [0, 0.7]) {
      for (const spin of [0, 1, 2.5, -2]) {
        const objects: ScenePlanar[] = [
          {
            kind: 'roundel',
            position: [0.02, -0.01, 0.9],
            R: rotationFromTiltYaw(tilt, 0.5, spin),
            code: { bits: 8, value: set.codes[5], id: 5 },
          },
        ];
        const frame = renderScene({ camera: pinhole, objects, supersample: 2, blurSigmaPx: 0.8, noiseSigma: 2 });
        const t = frame.truth[0];
        const g = det.detect(frame.luma, W, H).targets[0];
        const d = decodeTarget(frame.luma, W, H, g, { pose: { position: t.position, normal: t.normal }, camera: pinhole });
        expect(d.id).toBe(5);
        expect(angleDiff(d.yawRad!, t.yawRad!)).toBeLessThan((2 * Math.PI) / 180);
        if (tilt === 0) expect(angleDiff(t.yawRad!, t.imageYawRad!)).toBeLessThan(0.01);
      }
    }
    expect(planeYaw([0, 1, 0], [0, 0, -1])).toBeCloseTo(Math.PI / 2, 12);
  });

  it('decode cost per target', () => {
    const scene = randomMarkerScene({ camera: pinhole, count: 10, maxTiltDeg: 50, seed: 900, distanceRangeM: [1.2, 2] });
    codeScene(scene.objects, 0, 0);
    const frame = renderScene({ camera: pinhole, objects: scene.objects, supersample: 2, blurSigmaPx: 1, noiseSigma: 3 });
    const targets = det.detect(frame.luma, W, H).targets;
    expect(targets.length).toBeGreaterThan(5);
    let best = Infinity,
      bestCpu = Infinity;
    for (let rep = 0; rep < 5; rep++) {
      const t0 = performance.now(),
        c0 = process.cpuUsage();
      for (let k = 0; k < 50; k++) for (const g of targets) decodeTarget(frame.luma, W, H, g);
      const cpu = process.cpuUsage(c0);
      best = Math.min(best, ((performance.now() - t0) * 1000) / (50 * targets.length));
      bestCpu = Math.min(bestCpu, (cpu.user + cpu.system) / (50 * targets.length));
    }
    console.log(`decodeTarget: ${best.toFixed(1)} µs wall, ${bestCpu.toFixed(1)} µs CPU per target (best of 5, JS)`);
    expect(best).toBeLessThan(2000);
  });
});
