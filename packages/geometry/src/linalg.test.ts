import { describe, expect, it } from 'vitest';
import { eigenSymmetric, mul3, solveLinear, svd3, transpose3 } from './linalg.ts';

describe('linear algebra', () => {
  it('eigenSymmetric: A·v = λ·v, descending, orthonormal (6×6)', () => {
    const n = 6;
    const A: number[] = [];
    for (let i = 0; i < n; i++) for (let j = 0; j < n; j++) A.push(1 / (1 + i + j) + (i === j ? i : 0));
    const { values, vectors } = eigenSymmetric(A, n);
    for (let k = 0; k < n; k++) {
      if (k > 0) expect(values[k]).toBeLessThanOrEqual(values[k - 1]);
      for (let i = 0; i < n; i++) {
        let av = 0;
        for (let j = 0; j < n; j++) av += A[i * n + j] * vectors[j * n + k];
        expect(Math.abs(av - values[k] * vectors[i * n + k])).toBeLessThan(1e-13);
      }
      for (let l = 0; l < n; l++) {
        let d = 0;
        for (let i = 0; i < n; i++) d += vectors[i * n + k] * vectors[i * n + l];
        expect(d).toBeCloseTo(k === l ? 1 : 0, 13);
      }
    }
  });

  it('svd3 reconstructs a matrix, including a rank-deficient one', () => {
    for (const M of [
      [2, -1, 0.5, 0.3, 4, 1, -2, 0.1, 3],
      [1, 2, 3, 2, 4, 6, 1, 1, 1],
      [1, 0, 0, 0, 0, 0, 0, 0, 0],
    ]) {
      const { U, S, V } = svd3(M);
      const R = mul3(mul3(U, [S[0], 0, 0, 0, S[1], 0, 0, 0, S[2]]), transpose3(V));
      for (let i = 0; i < 9; i++) expect(R[i]).toBeCloseTo(M[i], 7);
      const I = mul3(transpose3(U), U);
      for (let i = 0; i < 9; i++) expect(I[i]).toBeCloseTo(i % 4 === 0 ? 1 : 0, 10);
    }
  });

  it('solveLinear with pivoting (zero leading entry) and singular detection', () => {
    const x = solveLinear([0, 2, 1, 1, 1, 1, 2, 1, 0], [7, 6, 4], 3);
    expect(x[0]).toBeCloseTo(1, 13);
    expect(x[1]).toBeCloseTo(2, 13);
    expect(x[2]).toBeCloseTo(3, 13);
    expect(() => solveLinear([1, 2, 2, 4], [1, 2], 2)).toThrow(/singular/);
  });
});
