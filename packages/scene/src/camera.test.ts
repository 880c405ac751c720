import { describe, expect, it } from 'vitest';
import { distortNormalized, projectPoint, undistortPixel, undistortionGrid, validateCamera } from './camera.ts';
import { createRng } from './random.ts';
import { rotationFromTiltYaw, facingCamera, column } from './pose.ts';
import type { CameraModel } from './types.ts';

const cam: CameraModel = {
  width: 1280,
  height: 720,
  fx: 900,
  fy: 905,
  cx: 641.2,
  cy: 358.7,
  k1: -0.3,
  k2: 0.11,
  p1: 0.0009,
  p2: -0.0011,
  k3: -0.02,
};

describe('camera model', () => {
  it('undistortPixel inverts the forward model to 1e-6 px over the frame', () => {
    const rng = createRng(3);
    for (let k = 0; k < 2000; k++) {
      const u = rng.uniform(-0.5, 1279.5),
        v = rng.uniform(-0.5, 719.5);
      const [x, y] = undistortPixel(cam, u, v);
      const [xd, yd] = distortNormalized(cam, x, y);
      expect(Math.abs(cam.fx * xd + cam.cx - u) + Math.abs(cam.fy * yd + cam.cy - v)).toBeLessThan(1e-6);
    }
  });

  it('bilinear interpolation of the cached pixel-corner map is within 1e-3 px of the exact inverse', () => {
    const g = undistortionGrid(cam);
    expect(undistortionGrid({ ...cam })).toBe(g); // cached by parameters
    const rng = createRng(4);
    let worst = 0;
    for (let k = 0; k < 2000; k++) {
      const i = rng.int(0, 1279),
        j = rng.int(0, 719),
        fx = rng(),
        fy = rng();
      const at = (di: number, dj: number, c: number): number => g.xy[((j + dj) * g.cols + i + di) * 2 + c];
      const x = (1 - fy) * ((1 - fx) * at(0, 0, 0) + fx * at(1, 0, 0)) + fy * ((1 - fx) * at(0, 1, 0) + fx * at(1, 1, 0));
      const y = (1 - fy) * ((1 - fx) * at(0, 0, 1) + fx * at(1, 0, 1)) + fy * ((1 - fx) * at(0, 1, 1) + fx * at(1, 1, 1));
      const [pu, pv] = projectPoint(cam, [x, y, 1]);
      worst = Math.max(worst, Math.hypot(pu - (i - 0.5 + fx), pv - (j - 0.5 + fy)));
    }
    expect(worst).toBeLessThan(1e-3);
  });

  it('returns NaN behind the camera and validates fields', () => {
    expect(projectPoint(cam, [0, 0, -1])[0]).toBeNaN();
    expect(() => validateCamera({ ...cam, width: 0 })).toThrow(/camera\.width/);
    expect(() => validateCamera({ ...cam, k2: NaN })).toThrow(/camera\.k2/);
  });
});

describe('pose helpers', () => {
  it('rotationFromTiltYaw tilts the normal by the tilt angle about the given image axis', () => {
    expect(rotationFromTiltYaw(0, 0, 0).map((v) => v + 0)).toEqual([1, 0, 0, 0, 1, 0, 0, 0, 1]);
    const R = rotationFromTiltYaw(0.5, Math.PI / 2, 1.2);
    const n = column(R, 2);
    expect(Math.acos(n[2])).toBeCloseTo(0.5, 12);
    expect(n[1]).toBeCloseTo(0, 12); // tilting about the image y axis moves the normal in x
  });

  it('facingCamera points the normal along the line of sight', () => {
    const p: [number, number, number] = [0.4, -0.3, 1.2];
    const n = column(facingCamera(p), 2),
      d = Math.hypot(...p);
    for (let k = 0; k < 3; k++) expect(n[k]).toBeCloseTo(p[k] / d, 12);
  });

  it('the PRNG is deterministic per seed', () => {
    const a = createRng(9),
      b = createRng(9),
      c = createRng(10);
    const sa = [a(), a(), a.gauss()],
      sb = [b(), b(), b.gauss()];
    expect(sa).toEqual(sb);
    expect(c()).not.toBe(sa[0]);
  });
});
