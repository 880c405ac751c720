// Small dense linear algebra: row-major arrays, no allocation tricks, double precision.
import type { Vec3 } from './types.ts';

/** 3x3 matrix, row-major: [m00, m01, m02, m10, ..., m22]. */
export type Mat3 = number[];

export function dot3(a: Vec3, b: Vec3): number {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

export function cross3(a: Vec3, b: Vec3): Vec3 {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}

export function add3(a: Vec3, b: Vec3): Vec3 {
  return [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
}

export function sub3(a: Vec3, b: Vec3): Vec3 {
  return [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
}

export function scale3(a: Vec3, s: number): Vec3 {
  return [a[0] * s, a[1] * s, a[2] * s];
}

export function norm3(a: Vec3): number {
  return Math.hypot(a[0], a[1], a[2]);
}

export function normalize3(a: Vec3): Vec3 {
  const n = norm3(a);
  if (!(n > 0)) throw new Error('normalize3: zero-length vector');
  return [a[0] / n, a[1] / n, a[2] / n];
}

export function identity3(): Mat3 {
  return [1, 0, 0, 0, 1, 0, 0, 0, 1];
}

export function transpose3(m: Mat3): Mat3 {
  return [m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8]];
}

export function mul3(a: Mat3, b: Mat3): Mat3 {
  const r = new Array<number>(9);
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) {
      r[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
    }
  }
  return r;
}

export function mulVec3(m: Mat3, v: Vec3): Vec3 {
  return [m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2], m[6] * v[0] + m[7] * v[1] + m[8] * v[2]];
}

export function det3(m: Mat3): number {
  return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

/** Adjugate (transpose of the cofactor matrix): adj(M) = det(M)·M⁻¹, defined even for singular M. */
export function adjugate3(m: Mat3): Mat3 {
  return [
    m[4] * m[8] - m[5] * m[7],
    m[2] * m[7] - m[1] * m[8],
    m[1] * m[5] - m[2] * m[4],
    m[5] * m[6] - m[3] * m[8],
    m[0] * m[8] - m[2] * m[6],
    m[2] * m[3] - m[0] * m[5],
    m[3] * m[7] - m[4] * m[6],
    m[1] * m[6] - m[0] * m[7],
    m[0] * m[4] - m[1] * m[3],
  ];
}

/** Inverse of a 3x3 matrix (row-major); throws if it is singular to working precision. */
export function invert3(m: Mat3): Mat3 {
  if (!Array.isArray(m) || m.length !== 9) throw new Error('invert3: expected a 3x3 row-major array of 9 numbers');
  const adj = adjugate3(m);
  const det = m[0] * adj[0] + m[1] * adj[3] + m[2] * adj[6];
  // Hadamard bound: |det| <= product of the row norms, so this test does not depend on how each row is scaled.
  const bound = Math.hypot(m[0], m[1], m[2]) * Math.hypot(m[3], m[4], m[5]) * Math.hypot(m[6], m[7], m[8]);
  if (!(Math.abs(det) > 1e-14 * bound)) throw new Error('invert3: matrix is singular');
  return adj.map((x) => x / det);
}

/**
 * Eigen-decomposition of a symmetric n×n matrix (row-major) by cyclic Jacobi rotations.
 * Returns eigenvalues in descending order and the eigenvectors as the COLUMNS of `vectors` (row-major n×n).
 */
export function eigenSymmetric(matrix: number[], n: number): { values: number[]; vectors: number[] } {
  if (matrix.length !== n * n) throw new Error(`eigenSymmetric: expected ${n * n} entries, got ${matrix.length}`);
  const a = matrix.slice();
  const v = new Array<number>(n * n).fill(0);
  for (let i = 0; i < n; i++) v[i * n + i] = 1;
  let total = 0;
  for (const x of a) total += x * x;
  for (let sweep = 0; sweep < 100; sweep++) {
    let off = 0;
    for (let p = 0; p < n; p++) for (let q = p + 1; q < n; q++) off += a[p * n + q] * a[p * n + q];
    if (off <= 1e-34 * total || off === 0) break;
    for (let p = 0; p < n; p++) {
      for (let q = p + 1; q < n; q++) {
        const apq = a[p * n + q];
        if (apq === 0) continue;
        const theta = (a[q * n + q] - a[p * n + p]) / (2 * apq);
        const t = (theta >= 0 ? 1 : -1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
        const c = 1 / Math.sqrt(t * t + 1);
        const s = t * c;
        for (let k = 0; k < n; k++) {
          const akp = a[k * n + p];
          const akq = a[k * n + q];
          a[k * n + p] = c * akp - s * akq;
          a[k * n + q] = s * akp + c * akq;
        }
        for (let k = 0; k < n; k++) {
          const apk = a[p * n + k];
          const aqk = a[q * n + k];
          a[p * n + k] = c * apk - s * aqk;
          a[q * n + k] = s * apk + c * aqk;
        }
        a[p * n + q] = 0;
        a[q * n + p] = 0;
        for (let k = 0; k < n; k++) {
          const vkp = v[k * n + p];
          const vkq = v[k * n + q];
          v[k * n + p] = c * vkp - s * vkq;
          v[k * n + q] = s * vkp + c * vkq;
        }
      }
    }
  }
  const order = Array.from({ length: n }, (_, i) => i).sort((i, j) => a[j * n + j] - a[i * n + i]);
  const values = order.map((i) => a[i * n + i]);
  const vectors = new Array<number>(n * n);
  for (let r = 0; r < n; r++) for (let c = 0; c < n; c++) vectors[r * n + c] = v[r * n + order[c]];
  return { values, vectors };
}

/** Column j of a row-major n×n matrix. */
export function column(m: number[], n: number, j: number): number[] {
  const out = new Array<number>(n);
  for (let i = 0; i < n; i++) out[i] = m[i * n + j];
  return out;
}

/**
 * Singular value decomposition of a 3x3 matrix: A = U·diag(S)·Vᵀ with S descending, U and V orthogonal.
 * Computed from the eigen-decomposition of AᵀA, so singular values below ~1e-8·S[0] carry only ~8 digits.
 */
export function svd3(m: Mat3): { U: Mat3; S: Vec3; V: Mat3 } {
  const ata = mul3(transpose3(m), m);
  const { values, vectors: V } = eigenSymmetric(ata, 3);
  const S: Vec3 = [Math.sqrt(Math.max(values[0], 0)), Math.sqrt(Math.max(values[1], 0)), Math.sqrt(Math.max(values[2], 0))];
  const cols: Vec3[] = [];
  // Singular values below ~1e-7·S[0] are rounding noise here (they come from AᵀA), so their vectors are completed instead.
  const tol = 1e-7 * S[0];
  for (let j = 0; j < 2; j++) {
    const vj: Vec3 = [V[j], V[3 + j], V[6 + j]];
    let w = mulVec3(m, vj);
    if (S[j] > tol && S[j] > 0) {
      for (const c of cols) w = sub3(w, scale3(c, dot3(w, c)));
      cols.push(normalize3(w));
    } else {
      // Rank-deficient: any unit vector orthogonal to the columns so far.
      let best: Vec3 = [1, 0, 0];
      let bestN = -1;
      for (const e of [
        [1, 0, 0],
        [0, 1, 0],
        [0, 0, 1],
      ] as Vec3[]) {
        let x = e;
        for (const c of cols) x = sub3(x, scale3(c, dot3(x, c)));
        const nx = norm3(x);
        if (nx > bestN) {
          bestN = nx;
          best = x;
        }
      }
      cols.push(normalize3(best));
    }
  }
  let u3 = cross3(cols[0], cols[1]);
  if (dot3(u3, mulVec3(m, [V[2], V[5], V[8]])) < 0) u3 = scale3(u3, -1);
  cols.push(u3);
  const U: Mat3 = [cols[0][0], cols[1][0], cols[2][0], cols[0][1], cols[1][1], cols[2][1], cols[0][2], cols[1][2], cols[2][2]];
  return { U, S, V };
}

/** Solves A·x = b for a square n×n row-major A by Gaussian elimination with partial pivoting; throws if A is singular. */
export function solveLinear(A: number[], b: number[], n: number): number[] {
  if (A.length !== n * n || b.length !== n) throw new Error(`solveLinear: expected a ${n}x${n} matrix and ${n} right-hand values`);
  const m = A.slice();
  const x = b.slice();
  let scale = 0;
  for (const v of m) scale = Math.max(scale, Math.abs(v));
  if (!(scale > 0)) throw new Error('solveLinear: matrix is zero');
  for (let col = 0; col < n; col++) {
    let piv = col;
    for (let r = col + 1; r < n; r++) if (Math.abs(m[r * n + col]) > Math.abs(m[piv * n + col])) piv = r;
    if (!(Math.abs(m[piv * n + col]) > 1e-14 * scale)) throw new Error('solveLinear: matrix is singular to working precision');
    if (piv !== col) {
      for (let c = 0; c < n; c++) {
        const t = m[col * n + c];
        m[col * n + c] = m[piv * n + c];
        m[piv * n + c] = t;
      }
      const t = x[col];
      x[col] = x[piv];
      x[piv] = t;
    }
    const d = m[col * n + col];
    for (let r = col + 1; r < n; r++) {
      const f = m[r * n + col] / d;
      if (f === 0) continue;
      for (let c = col; c < n; c++) m[r * n + c] -= f * m[col * n + c];
      x[r] -= f * x[col];
    }
  }
  for (let r = n - 1; r >= 0; r--) {
    let s = x[r];
    for (let c = r + 1; c < n; c++) s -= m[r * n + c] * x[c];
    x[r] = s / m[r * n + r];
  }
  return x;
}
