import { describe, expect, it } from 'vitest';
import type { Vec3 } from './types.ts';
import {
  composePose,
  fuseGaussian,
  rotateVariance,
  invertPose,
  rotationAngleBetween,
  rotationFromAxisAngle,
  rotationFromYawPitchRoll,
  transformPoint,
  yawPitchRollFromRotation,
} from './frames.ts';
import { det3, mul3, transpose3 } from './linalg.ts';

const close3 = (a: Vec3, b: Vec3, tol = 1e-12) => expect(Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2])).toBeLessThan(tol);

describe('poses', () => {
  it('yaw rotates +x toward +y (REP 103, z up); yaw/pitch/roll round trip', () => {
    const Rz = rotationFromYawPitchRoll(Math.PI / 2, 0, 0);
    close3(transformPoint({ R: Rz, t: [0, 0, 0] }, [1, 0, 0]), [0, 1, 0]);
    const R = rotationFromYawPitchRoll(0.7, -0.4, 1.2);
    const e = yawPitchRollFromRotation(R);
    expect(e.yaw).toBeCloseTo(0.7, 12);
    expect(e.pitch).toBeCloseTo(-0.4, 12);
    expect(e.roll).toBeCloseTo(1.2, 12);
    expect(det3(R)).toBeCloseTo(1, 12);
  });

  it('axis-angle matches yaw for the z axis and is orthonormal', () => {
    expect(rotationAngleBetween(rotationFromAxisAngle([0, 0, 2], 0.9), rotationFromYawPitchRoll(0.9, 0, 0))).toBeLessThan(1e-12);
    const R = rotationFromAxisAngle([1, -2, 0.5], 1.3);
    const I = mul3(R, transpose3(R));
    for (let i = 0; i < 9; i++) expect(I[i]).toBeCloseTo(i % 4 === 0 ? 1 : 0, 12);
    expect(rotationAngleBetween(R, rotationFromAxisAngle([1, -2, 0.5], 0))).toBeCloseTo(1.3, 12);
  });

  it('compose applies the right pose first; invert undoes it', () => {
    const a = { R: rotationFromYawPitchRoll(0.3, 0.1, -0.2), t: [1, 2, 3] as Vec3 };
    const b = { R: rotationFromAxisAngle([0, 1, 0], 0.5), t: [-0.5, 0, 2] as Vec3 };
    const p: Vec3 = [0.25, -1, 4];
    close3(transformPoint(composePose(a, b), p), transformPoint(a, transformPoint(b, p)));
    close3(transformPoint(invertPose(a), transformPoint(a, p)), p);
    const id = composePose(a, invertPose(a));
    close3(id.t, [0, 0, 0]);
  });
});

describe('rotateVariance', () => {
  it('swaps the x and y variances under a 90° yaw and keeps z; mixes them equally at 45°', () => {
    expect(rotateVariance([0, -1, 0, 1, 0, 0, 0, 0, 1], [4, 1, 9])).toEqual([1, 4, 9]);
    const c = Math.SQRT1_2;
    const v = rotateVariance([c, -c, 0, c, c, 0, 0, 0, 1], [4, 2, 1]);
    expect(v[0]).toBeCloseTo(3, 12);
    expect(v[1]).toBeCloseTo(3, 12);
    expect(v[2]).toBe(1);
  });
});

describe('fuseGaussian', () => {
  it('inverse-variance weights per axis', () => {
    const f = fuseGaussian(
      [
        [0, 0, 0],
        [1, 2, 3],
      ],
      [
        [1, 1, 4],
        [1, 3, 4],
      ],
    );
    close3(f.mean, [0.5, 0.5, 1.5]);
    close3(f.variance, [0.5, 0.75, 2]);
    const one = fuseGaussian([[1, 2, 3]], [[0.1, 0.2, 0.3]]);
    close3(one.mean, [1, 2, 3]);
  });

  it('rejects empty, mismatched and non-positive variances', () => {
    expect(() => fuseGaussian([], [])).toThrow(/at least one/);
    expect(() => fuseGaussian([[0, 0, 0]], [])).toThrow(/same length/);
    expect(() => fuseGaussian([[0, 0, 0]], [[1, 0, 1]])).toThrow(/variances\[0\]\[1\] must be a finite number > 0/);
  });
});
