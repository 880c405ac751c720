import { describe, expect, it } from 'vitest';
import type { Vec2, Vec3 } from './types.ts';
import { fitRigid2D, fitRigid3D, fitSimilarity2D } from './fit.ts';
import { rotationAngleBetween, rotationFromAxisAngle } from './frames.ts';
import { mulVec3 } from './linalg.ts';

let seed = 4242;
const rnd = () => (seed = (seed * 16807) % 2147483647) / 2147483647;
const gauss = () => Math.sqrt(-2 * Math.log(rnd())) * Math.cos(2 * Math.PI * rnd());

function rigid2(p: Vec2, theta: number, tx: number, ty: number, s = 1): Vec2 {
  const c = Math.cos(theta) * s;
  const n = Math.sin(theta) * s;
  return [c * p[0] - n * p[1] + tx, n * p[0] + c * p[1] + ty];
}

describe('2D fits', () => {
  const a: Vec2[] = Array.from({ length: 12 }, () => [rnd() * 4 - 2, rnd() * 3]);

  it('fitRigid2D recovers a known transform (also beyond ±90°) with rms ≈ 0', () => {
    for (const theta of [0.3, -2.9, 3.1]) {
      const b = a.map((p) => rigid2(p, theta, 1.5, -0.7));
      const f = fitRigid2D(a, b);
      expect(f.theta).toBeCloseTo(theta, 12);
      expect(f.tx).toBeCloseTo(1.5, 12);
      expect(f.ty).toBeCloseTo(-0.7, 12);
      expect(f.rms).toBeLessThan(1e-12);
    }
  });

  it('fitRigid2D weights: a zero-weight outlier does not move the fit; rms reports noise', () => {
    const b = a.map((p) => rigid2(p, 0.5, 2, 3));
    b[0] = [b[0][0] + 5, b[0][1]];
    const w = a.map((_, i) => (i === 0 ? 0 : 1));
    const f = fitRigid2D(a, b, w);
    expect(f.theta).toBeCloseTo(0.5, 12);
    expect(f.rms).toBeLessThan(1e-12);
    const noisy = a.map((p): Vec2 => {
      const q = rigid2(p, 0.5, 2, 3);
      return [q[0] + 0.01 * gauss(), q[1] + 0.01 * gauss()];
    });
    const g = fitRigid2D(a, noisy);
    expect(g.rms).toBeGreaterThan(0.004);
    expect(g.rms).toBeLessThan(0.02);
    expect(Math.abs(g.theta - 0.5)).toBeLessThan(0.01);
  });

  it('fitSimilarity2D recovers scale, rotation and translation', () => {
    const b = a.map((p) => rigid2(p, -1.1, -4, 0.25, 2.5));
    const f = fitSimilarity2D(a, b);
    expect(f.scale).toBeCloseTo(2.5, 12);
    expect(f.theta).toBeCloseTo(-1.1, 12);
    expect(f.tx).toBeCloseTo(-4, 11);
    expect(f.ty).toBeCloseTo(0.25, 11);
    expect(f.rms).toBeLessThan(1e-11);
  });

  it('rejects bad input', () => {
    expect(() => fitRigid2D([[0, 0]], [[1, 1]])).toThrow(/at least 2 point pairs/);
    expect(() => fitRigid2D(a, a.slice(1))).toThrow(/same length/);
    expect(() =>
      fitSimilarity2D(
        [
          [1, 1],
          [1, 1],
        ],
        [
          [0, 0],
          [1, 1],
        ],
      ),
    ).toThrow(/identical/);
    expect(() =>
      fitRigid2D(
        a,
        a,
        a.map(() => -1),
      ),
    ).toThrow(/w\[0\]/);
  });
});

describe('fitRigid3D', () => {
  const R = rotationFromAxisAngle([0.3, -1, 0.5], 2.4);
  const t: Vec3 = [0.5, -1.25, 3];
  const apply = (p: Vec3): Vec3 => {
    const q = mulVec3(R, p);
    return [q[0] + t[0], q[1] + t[1], q[2] + t[2]];
  };

  it('recovers a known rigid transform from 10 points, and from 3 coplanar points', () => {
    const a: Vec3[] = Array.from({ length: 10 }, () => [rnd() * 4 - 2, rnd() * 4 - 2, rnd() * 2]);
    const f = fitRigid3D(a, a.map(apply));
    expect(rotationAngleBetween(f.R, R)).toBeLessThan(1e-9);
    expect(Math.hypot(f.t[0] - t[0], f.t[1] - t[1], f.t[2] - t[2])).toBeLessThan(1e-9);
    expect(f.rms).toBeLessThan(1e-9);
    const tri: Vec3[] = [
      [0, 0, 0],
      [1, 0, 0],
      [0, 2, 0],
    ];
    const g = fitRigid3D(tri, tri.map(apply));
    expect(rotationAngleBetween(g.R, R)).toBeLessThan(1e-9);
  });

  it('noisy points: rotation within 0.5°, rms near the noise level', () => {
    const a: Vec3[] = Array.from({ length: 50 }, () => [rnd() * 4 - 2, rnd() * 4 - 2, rnd() * 2]);
    const b = a.map((p): Vec3 => {
      const q = apply(p);
      return [q[0] + 0.005 * gauss(), q[1] + 0.005 * gauss(), q[2] + 0.005 * gauss()];
    });
    const f = fitRigid3D(a, b);
    expect(rotationAngleBetween(f.R, R)).toBeLessThan((0.5 * Math.PI) / 180);
    expect(f.rms).toBeGreaterThan(0.005);
    expect(f.rms).toBeLessThan(0.012);
  });

  it('rejects collinear points', () => {
    const line: Vec3[] = [
      [0, 0, 0],
      [1, 1, 1],
      [2, 2, 2],
      [3, 3, 3],
    ];
    expect(() => fitRigid3D(line, line.map(apply))).toThrow(/collinear/);
  });
});
