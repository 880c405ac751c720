/// <reference types="node" />
// The worker's detector target → protocol target step on rendered coded markers: ID, confidence, the code's pose
// choice and the yaw in the marker plane (what the hub turns into a world heading).
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { createDetector, detectorWasmUrl, makeIdSet } from '@roundel/detector';
import { DetectedTarget } from '@roundel/protocol';
import { renderScene, rotationFromTiltYaw, type CameraModel, type ScenePlanar } from '@roundel/scene';
import { locateTargets } from './locate.ts';

const W = 960,
  H = 540;
const cam: CameraModel = { width: W, height: H, fx: 860, fy: 860, cx: W / 2 - 0.5, cy: H / 2 - 0.5, k1: -0.05, k2: 0, p1: 0, p2: 0, k3: 0 };
const angleDiff = (a: number, b: number) => Math.abs(((a - b + 3 * Math.PI) % (2 * Math.PI)) - Math.PI);

describe('locateTargets with coded markers', () => {
  it('sends id, idConfidence and the plane yaw; the normal is the true one; plain markers get no id', async () => {
    const set = makeIdSet(8, 1);
    const objects: ScenePlanar[] = [
      {
        kind: 'roundel',
        position: [-0.25, -0.05, 1.1],
        R: rotationFromTiltYaw(0.6, 0.4, 1.0),
        code: { bits: 8, value: set.codes[17], id: 17, phaseRad: 0.3 },
      },
      {
        kind: 'roundel',
        position: [0.05, 0.08, 1.0],
        R: rotationFromTiltYaw(0.35, 2.0, -2.2),
        code: { bits: 8, value: set.codes[4], id: 4 },
      },
      { kind: 'roundel', position: [0.3, -0.05, 1.2], R: rotationFromTiltYaw(0.3, 1.0, 0) },
    ];
    const frame = renderScene({ camera: cam, objects, supersample: 2, blurSigmaPx: 0.8, noiseSigma: 2 });
    const det = await createDetector(readFileSync(detectorWasmUrl), { track: false });
    const r = det.detect(frame.luma, W, H);
    const out = locateTargets(r.targets, cam, { outerDiameterM: 0.122, innerDiameterM: 0.05, pixelNoisePx: 0.1 }, W, H);
    expect(out).toHaveLength(3);
    for (const t of frame.truth) {
      const d = out.find((x) => Math.hypot(x.u - t.centrePx[0], x.v - t.centrePx[1]) < 1)!;
      expect(d).toBeDefined();
      expect(DetectedTarget.safeParse(d).success).toBe(true);
      const n = d.normalCam!;
      expect((Math.acos(Math.min(1, n[0] * t.normal[0] + n[1] * t.normal[1] + n[2] * t.normal[2])) * 180) / Math.PI).toBeLessThan(3);
      if (t.id === undefined) {
        expect(d.id).toBeUndefined();
        expect(d.yaw).toBeUndefined();
        continue;
      }
      expect(d.id).toBe(t.id);
      expect(d.idConfidence).toBeGreaterThan(0.5);
      expect(angleDiff(d.yaw!, t.yawRad!)).toBeLessThan((2 * Math.PI) / 180);
    }
  });
});
