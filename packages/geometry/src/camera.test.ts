import { describe, expect, it } from 'vitest';
import type { CameraModel } from './types.ts';
import { distortNormalized, projectPoint, undistortPixel, undistortPixelToPixel, validateCamera } from './camera.ts';

const base: CameraModel = { width: 1280, height: 720, fx: 1000, fy: 1000, cx: 639.5, cy: 359.5, k1: 0, k2: 0, p1: 0, p2: 0, k3: 0 };
const strong: CameraModel = { ...base, k1: -0.3, k2: 0.1, p1: 0.001, p2: -0.0015, k3: 0 };

/** Max over a grid covering the whole frame (and its border pixels) of |distort(undistort(u, v)) − (u, v)| in px. */
function maxRoundTripPx(cam: CameraModel, step: number): number {
  let worst = 0;
  for (let v = -0.5; v <= cam.height - 0.5; v += step) {
    for (let u = -0.5; u <= cam.width - 0.5; u += step) {
      const [x, y] = undistortPixel(cam, u, v);
      const [xd, yd] = distortNormalized(cam, x, y);
      worst = Math.max(worst, Math.hypot(cam.fx * xd + cam.cx - u, cam.fy * yd + cam.cy - v));
    }
  }
  return worst;
}

describe('camera model', () => {
  it('projects on the principal point and follows the OpenCV pixel convention', () => {
    expect(projectPoint(base, [0, 0, 2])).toEqual([639.5, 359.5]);
    const [u, v] = projectPoint(base, [0.1, -0.05, 1]);
    expect(u).toBeCloseTo(739.5, 12);
    expect(v).toBeCloseTo(309.5, 12);
  });

  it('applies the OpenCV distortion formula', () => {
    const c = { ...base, k1: 0.1, k2: 0.01, p1: 0.002, p2: 0.003, k3: 0.001 };
    const x = 0.3;
    const y = -0.2;
    const r2 = x * x + y * y;
    const radial = 1 + 0.1 * r2 + 0.01 * r2 * r2 + 0.001 * r2 * r2 * r2;
    const [xd, yd] = distortNormalized(c, x, y);
    expect(xd).toBeCloseTo(x * radial + 2 * 0.002 * x * y + 0.003 * (r2 + 2 * x * x), 15);
    expect(yd).toBeCloseTo(y * radial + 0.002 * (r2 + 2 * y * y) + 2 * 0.003 * x * y, 15);
  });

  it('undistort round trip ≤ 1e-6 px over the whole 1280×720 frame with strong distortion (k1=-0.3, k2=0.1)', () => {
    const err = maxRoundTripPx(strong, 8);
    expect(err).toBeLessThan(1e-6);
    const err2 = maxRoundTripPx({ ...base, k1: 0.25, k2: -0.05, k3: 0.02, p1: -0.002, p2: 0.001 }, 16);
    expect(err2).toBeLessThan(1e-6);
  });

  it('undistortPixel inverts projectPoint (ray recovered to < 1e-9)', () => {
    for (const p of [
      [0.6, 0.35, 1],
      [-0.62, -0.34, 1],
      [0.1, 0.2, 1],
      [0, 0, 1],
    ] as [number, number, number][]) {
      const [u, v] = projectPoint(strong, p);
      const [x, y] = undistortPixel(strong, u, v);
      expect(Math.hypot(x - p[0], y - p[1])).toBeLessThan(1e-9);
      const [uu, vv] = undistortPixelToPixel(strong, u, v);
      expect(Math.hypot(uu - (1000 * p[0] + 639.5), vv - (1000 * p[1] + 359.5))).toBeLessThan(1e-6);
    }
  });

  it('returns NaN where the distortion folds over (k1 = -0.5 has no preimage in the frame corners)', () => {
    const folded = { ...base, k1: -0.5 };
    const [x, y] = undistortPixel(folded, 0, 0);
    expect(Number.isNaN(x) && Number.isNaN(y)).toBe(true);
    const [cx, cy] = undistortPixel(folded, 700, 400);
    expect(Number.isFinite(cx) && Number.isFinite(cy)).toBe(true);
  });

  it('undistortion is the identity without distortion', () => {
    expect(undistortPixelToPixel(base, 12.25, 700.75)).toEqual([12.25, 700.75]);
  });

  it('validateCamera accepts a good camera and names the bad field', () => {
    expect(validateCamera(strong)).toBe(strong);
    expect(() => validateCamera({ ...base, fx: -1 })).toThrow(/camera\.fx must be > 0/);
    expect(() => validateCamera({ ...base, fy: 0 })).toThrow(/camera\.fy/);
    expect(() => validateCamera({ ...base, k2: NaN })).toThrow(/camera\.k2 must be a finite number/);
    expect(() => validateCamera({ ...base, width: 0 })).toThrow(/camera\.width must be an integer >= 1/);
    expect(() => validateCamera({ ...base, height: 7.5 })).toThrow(/camera\.height/);
    expect(() => validateCamera({ ...base, cx: 1e6 })).toThrow(/camera\.cx/);
    const { p1: _omit, ...missing } = base;
    expect(() => validateCamera(missing as CameraModel)).toThrow(/camera\.p1 must be a finite number \(got undefined\)/);
    expect(() => validateCamera(null as unknown as CameraModel)).toThrow(/camera must be an object/);
  });

  it('projectPoint rejects points behind the camera', () => {
    expect(() => projectPoint(base, [0, 0, -1])).toThrow(/z > 0/);
  });
});
