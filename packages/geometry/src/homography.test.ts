import { describe, expect, it } from 'vitest';
import type { CameraModel, Vec2, Vec3 } from './types.ts';
import { applyHomography, homographyDLT, imageToFloor, invert3, planeFromFourMarkers } from './homography.ts';
import { projectPoint, undistortPixelToPixel } from './camera.ts';
import { mulVec3 } from './linalg.ts';
import { rotationFromYawPitchRoll } from './frames.ts';

const Htrue = [1.2, 0.1, 30, -0.05, 0.9, 12, 1e-4, -2e-4, 1];

function maxEntryDiff(a: number[], b: number[]): number {
  return Math.max(...a.map((x, i) => Math.abs(x - b[i])));
}

let seed = 99;
const rnd = () => (seed = (seed * 16807) % 2147483647) / 2147483647;
const gauss = () => Math.sqrt(-2 * Math.log(rnd())) * Math.cos(2 * Math.PI * rnd());

describe('homographyDLT', () => {
  it('recovers a known homography exactly from 4 points', () => {
    const src: Vec2[] = [
      [0, 0],
      [1000, 20],
      [980, 700],
      [10, 690],
    ];
    const H = homographyDLT(
      src,
      src.map((p) => applyHomography(Htrue, p)),
    );
    expect(maxEntryDiff(H, Htrue)).toBeLessThan(1e-10);
  });

  it('recovers it from 200 noisy points (σ = 0.5 px): within 0.15 px at the centre, 0.5 px at the corners', () => {
    const src: Vec2[] = Array.from({ length: 200 }, () => [rnd() * 1280, rnd() * 720]);
    const dst = src.map((p): Vec2 => {
      const q = applyHomography(Htrue, p);
      return [q[0] + 0.5 * gauss(), q[1] + 0.5 * gauss()];
    });
    const H = homographyDLT(src, dst);
    const err = (p: Vec2) => {
      const a = applyHomography(H, p);
      const b = applyHomography(Htrue, p);
      return Math.hypot(a[0] - b[0], a[1] - b[1]);
    };
    expect(err([640, 360])).toBeLessThan(0.15);
    expect(
      Math.max(
        ...(
          [
            [0, 0],
            [1280, 0],
            [0, 720],
            [1280, 720],
          ] as Vec2[]
        ).map(err),
      ),
    ).toBeLessThan(0.5);
  });

  it('invert3 inverts it', () => {
    const Hi = invert3(Htrue);
    const p = applyHomography(Hi, applyHomography(Htrue, [123, 456]));
    expect(p[0]).toBeCloseTo(123, 9);
    expect(p[1]).toBeCloseTo(456, 9);
    expect(() => invert3([1, 2, 3, 2, 4, 6, 0, 0, 1])).toThrow(/singular/);
  });

  it('rejects too few, mismatched or degenerate points', () => {
    expect(() =>
      homographyDLT(
        [
          [0, 0],
          [1, 0],
          [0, 1],
        ],
        [
          [0, 0],
          [1, 0],
          [0, 1],
        ],
      ),
    ).toThrow(/at least 4 point pairs/);
    expect(() => homographyDLT([[0, 0]], [])).toThrow(/same length/);
    expect(() =>
      homographyDLT(
        [
          [0, 0],
          [1, 0],
          [2, 0],
          [0, 1],
        ],
        [
          [0, 0],
          [1, 0],
          [2, 0],
          [0, 1],
        ],
      ),
    ).toThrow(/degenerate/);
    expect(() =>
      homographyDLT(
        [
          [0, NaN],
          [1, 0],
          [2, 0],
          [0, 1],
        ],
        [
          [0, 0],
          [1, 0],
          [2, 0],
          [0, 1],
        ],
      ),
    ).toThrow(/src\[0\]/);
  });
});

describe('planar mode', () => {
  // A camera 2.5 m above the floor looking down, slightly tilted; floor frame z = 0, y along image −v.
  const cam: CameraModel = {
    width: 1280,
    height: 720,
    fx: 1000,
    fy: 1000,
    cx: 639.5,
    cy: 359.5,
    k1: -0.25,
    k2: 0.08,
    p1: 0.0005,
    p2: -0.0004,
    k3: 0,
  };
  // cameraFromFloor: floor x → image right, floor y → image up (−v), floor z → toward the camera (−optical z).
  const Rbase = [1, 0, 0, 0, -1, 0, 0, 0, -1];
  const R = rotationFromYawPitchRoll(0.1, 0.12, -0.08);
  const Rcf = (() => {
    const out = new Array<number>(9).fill(0);
    for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) out[i * 3 + j] += R[i * 3 + k] * Rbase[k * 3 + j];
    return out;
  })();
  const origin: Vec3 = [-1.1, 0.6, 2.5]; // floor (0,0) in the camera frame
  const floorToCamera = (x: number, y: number): Vec3 => {
    const p = mulVec3(Rcf, [x, y, 0]);
    return [p[0] + origin[0], p[1] + origin[1], p[2] + origin[2]];
  };
  const W = 2.0;
  const Hgt = 1.2;

  it('orders the four outermost markers by the CLI rule and maps image → floor within 1e-9 m', () => {
    const corners: Vec2[] = [
      [0, 0],
      [W, 0],
      [0, Hgt],
      [W, Hgt],
    ];
    const extra: Vec2 = [W / 2, Hgt / 2];
    // Shuffled input with an interior marker that must be ignored.
    const input = [corners[3], extra, corners[0], corners[2], corners[1]].map(([x, y]) => {
      const [u, v] = projectPoint(cam, floorToCamera(x, y));
      return undistortPixelToPixel(cam, u, v);
    });
    const plane = planeFromFourMarkers(input, W, Hgt);
    expect(plane.order).toEqual([2, 4, 3, 0]);
    let worst = 0;
    for (let i = 0; i <= 10; i++) {
      for (let j = 0; j <= 10; j++) {
        const x = (W * i) / 10 + 0.3 * (i % 3) - 0.3;
        const y = (Hgt * j) / 10 - 0.2;
        const [u, v] = projectPoint(cam, floorToCamera(x, y));
        const f = imageToFloor(cam, plane.H, u, v);
        worst = Math.max(worst, Math.hypot(f[0] - x, f[1] - y));
        const g = plane.toFloor(undistortPixelToPixel(cam, u, v));
        worst = Math.max(worst, Math.hypot(g[0] - x, g[1] - y));
      }
    }
    expect(worst).toBeLessThan(1e-9);
  });

  it('without undistortion the same floor mapping is millimetres off in the middle', () => {
    const pts = (
      [
        [0, 0],
        [W, 0],
        [0, Hgt],
        [W, Hgt],
      ] as Vec2[]
    ).map(([x, y]) => projectPoint(cam, floorToCamera(x, y)));
    const plane = planeFromFourMarkers(pts, W, Hgt);
    const [u, v] = projectPoint(cam, floorToCamera(W / 2, Hgt / 2));
    const f = imageToFloor(null, plane.H, u, v);
    expect(Math.hypot(f[0] - W / 2, f[1] - Hgt / 2)).toBeGreaterThan(0.003);
  });

  it('rejects bad input', () => {
    expect(() =>
      planeFromFourMarkers(
        [
          [0, 0],
          [1, 0],
          [0, 1],
        ],
        1,
        1,
      ),
    ).toThrow(/at least 4 markers/);
    expect(() =>
      planeFromFourMarkers(
        [
          [0, 0],
          [1, 0],
          [0, 1],
          [1, 1],
        ],
        0,
        1,
      ),
    ).toThrow(/widthM/);
    expect(() =>
      planeFromFourMarkers(
        [
          [0, 0],
          [0, 0],
          [0, 0],
          [0, 0],
        ],
        1,
        1,
      ),
    ).toThrow(/four distinct corner markers/);
  });
});
