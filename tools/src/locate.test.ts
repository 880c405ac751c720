// Planar mode on rendered floors: four reference markers span a measured rectangle; every marker gets floor coordinates.
import { readFileSync } from 'node:fs';
import { expect, test } from 'vitest';
import { createDetector, detectorWasmUrl } from '@roundel/detector';
import type { Vec2, Vec3 } from '@roundel/geometry';
import { makeCamera, renderScene, rotationFromTiltYaw, type ScenePlanar } from '@roundel/scene';
import { floorCoordinates, locateTargets } from './locate.ts';

const cam = makeCamera(1280, 720, { fx: 1000, fy: 1000, cx: 638.7, cy: 361.1, k1: -0.1, k2: 0.04, p1: 0.0004, p2: 0.0002, k3: 0 });

test('floor error ≤ 1 mm median at 1–3 m', async () => {
  const det = await createDetector(readFileSync(detectorWasmUrl), { track: false });
  const errors: number[] = [];
  for (const height of [1, 2, 3]) {
    for (const pitchDeg of [0, 15, 30]) {
      // A floor rectangle W × H (scaled with height so it fills the view), seen from `height` with the camera pitched.
      const s = height / 1.6;
      const W = 1.0 * s,
        H = 0.55 * s;
      const R = rotationFromTiltYaw((pitchDeg * Math.PI) / 180, 0, 0.05);
      const centre: Vec3 = [0.02, -0.01, height];
      // Floor (X, Y), X along image u and Y along image −v, → the plane's own axes (x = image right, y = image down).
      const toCam = (X: number, Y: number): Vec3 => {
        const px = X - W / 2,
          py = H / 2 - Y;
        return [centre[0] + R[0] * px + R[1] * py, centre[1] + R[3] * px + R[4] * py, centre[2] + R[6] * px + R[7] * py];
      };
      const floor: Vec2[] = [
        [0, 0],
        [W, 0],
        [0, H],
        [W, H],
        [0.33 * W, 0.5 * H],
        [0.67 * W, 0.5 * H],
      ];
      const objects: ScenePlanar[] = floor.map(([X, Y]) => ({ kind: 'roundel', position: toCam(X, Y), R }));
      const frame = renderScene({ camera: cam, objects, noiseSigma: 1, seed: height * 7 + pitchDeg });
      expect(frame.truth.filter((t) => t.visible)).toHaveLength(floor.length);
      const located = locateTargets(cam, det.detect(frame.luma, frame.width, frame.height).targets, 0.122, 0.05);
      expect(located.length).toBe(floor.length);
      const mapped = floorCoordinates(cam, located, W, H);
      if (typeof mapped === 'string') throw new Error(mapped);
      // Score only the markers that are not references (the references map exactly by construction).
      for (const w of mapped) {
        const d = floor.map((q) => Math.hypot(q[0] - w[0], q[1] - w[1]));
        const k = d.indexOf(Math.min(...d));
        if (k >= 4) errors.push(d[k]);
      }
    }
  }
  errors.sort((a, b) => a - b);
  const median = errors[Math.floor(errors.length / 2)];
  console.log(`planar floor error: median ${(median * 1000).toFixed(3)} mm, max ${(errors[errors.length - 1] * 1000).toFixed(3)} mm`);
  expect(median).toBeLessThanOrEqual(0.001);
});

test('fewer than four markers is a reason, not a crash', async () => {
  expect(floorCoordinates(cam, [], 1, 1)).toMatch(/at least 4 markers/);
});
