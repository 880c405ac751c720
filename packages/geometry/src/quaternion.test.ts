import { describe, expect, it } from 'vitest';
import { quaternionFromMatrix, quaternionToMatrix, rotationFromAxisAngle } from './index.ts';

describe('quaternionFromMatrix', () => {
  it('inverts quaternionToMatrix for rotations of every size, including 180°', () => {
    for (const [axis, angle] of [
      [[0, 0, 1], 0.3],
      [[1, 0, 0], Math.PI],
      [[0, 1, 0], Math.PI - 1e-6],
      [[1, 2, -3], 2.5],
      [[0, 0, 1], 0],
    ] as const) {
      const R = rotationFromAxisAngle([axis[0], axis[1], axis[2]], angle);
      const back = quaternionToMatrix(quaternionFromMatrix(R));
      for (let i = 0; i < 9; i++) expect(back[i]).toBeCloseTo(R[i], 9);
    }
    expect(quaternionFromMatrix([1, 0, 0, 0, 1, 0, 0, 0, 1])).toEqual([1, 0, 0, 0]);
  });
});
