// Closed-form fits between point sets for camera registration: b ≈ transform(a).
import type { Vec2, Vec3 } from './types.ts';
import { eigenSymmetric, type Mat3 } from './linalg.ts';

function checkPairs(a: unknown[], b: unknown[], w: number[] | undefined, min: number, name: string): void {
  if (!Array.isArray(a) || !Array.isArray(b)) throw new Error(`${name}: a and b must be arrays of points`);
  if (a.length !== b.length) throw new Error(`${name}: a and b must have the same length (got ${a.length} and ${b.length})`);
  if (a.length < min) throw new Error(`${name}: need at least ${min} point pairs (got ${a.length})`);
  if (w !== undefined) {
    if (w.length !== a.length) throw new Error(`${name}: w must have one weight per point (got ${w.length} for ${a.length})`);
    w.forEach((x, i) => {
      if (!(x >= 0) || !Number.isFinite(x)) throw new Error(`${name}: w[${i}] must be a finite number >= 0 (got ${x})`);
    });
    if (!(w.reduce((s, x) => s + x, 0) > 0)) throw new Error(`${name}: the weights sum to 0`);
  }
}

interface Moments2D {
  W: number;
  ma: Vec2;
  mb: Vec2;
  dot: number; // Σ w a'·b'
  crs: number; // Σ w a'×b'
  aa: number; // Σ w |a'|²
}

function moments2D(a: Vec2[], b: Vec2[], w?: number[]): Moments2D {
  let W = 0;
  const ma: Vec2 = [0, 0];
  const mb: Vec2 = [0, 0];
  for (let i = 0; i < a.length; i++) {
    const wi = w ? w[i] : 1;
    W += wi;
    ma[0] += wi * a[i][0];
    ma[1] += wi * a[i][1];
    mb[0] += wi * b[i][0];
    mb[1] += wi * b[i][1];
  }
  ma[0] /= W;
  ma[1] /= W;
  mb[0] /= W;
  mb[1] /= W;
  let dot = 0;
  let crs = 0;
  let aa = 0;
  for (let i = 0; i < a.length; i++) {
    const wi = w ? w[i] : 1;
    const ax = a[i][0] - ma[0];
    const ay = a[i][1] - ma[1];
    const bx = b[i][0] - mb[0];
    const by = b[i][1] - mb[1];
    dot += wi * (ax * bx + ay * by);
    crs += wi * (ax * by - ay * bx);
    aa += wi * (ax * ax + ay * ay);
  }
  return { W, ma, mb, dot, crs, aa };
}

function rms2D(a: Vec2[], b: Vec2[], w: number[] | undefined, s: number, theta: number, tx: number, ty: number): number {
  const c = Math.cos(theta) * s;
  const sn = Math.sin(theta) * s;
  let acc = 0;
  let W = 0;
  for (let i = 0; i < a.length; i++) {
    const wi = w ? w[i] : 1;
    const ex = c * a[i][0] - sn * a[i][1] + tx - b[i][0];
    const ey = sn * a[i][0] + c * a[i][1] + ty - b[i][1];
    acc += wi * (ex * ex + ey * ey);
    W += wi;
  }
  return Math.sqrt(acc / W);
}

/** Weighted least-squares rotation + translation with b ≈ R(theta)·a + t; rms = weighted RMS residual (units of b). */
export function fitRigid2D(a: Vec2[], b: Vec2[], w?: number[]): { theta: number; tx: number; ty: number; rms: number } {
  checkPairs(a, b, w, 2, 'fitRigid2D');
  const m = moments2D(a, b, w);
  if (!(m.aa > 0)) throw new Error('fitRigid2D: the points of a are all identical');
  const theta = Math.atan2(m.crs, m.dot);
  const c = Math.cos(theta);
  const s = Math.sin(theta);
  const tx = m.mb[0] - (c * m.ma[0] - s * m.ma[1]);
  const ty = m.mb[1] - (s * m.ma[0] + c * m.ma[1]);
  return { theta, tx, ty, rms: rms2D(a, b, w, 1, theta, tx, ty) };
}

/** Weighted least-squares similarity b ≈ scale·R(theta)·a + t (Umeyama, scale > 0). */
export function fitSimilarity2D(a: Vec2[], b: Vec2[], w?: number[]): { scale: number; theta: number; tx: number; ty: number; rms: number } {
  checkPairs(a, b, w, 2, 'fitSimilarity2D');
  const m = moments2D(a, b, w);
  if (!(m.aa > 0)) throw new Error('fitSimilarity2D: the points of a are all identical');
  const theta = Math.atan2(m.crs, m.dot);
  const scale = Math.hypot(m.crs, m.dot) / m.aa;
  const c = Math.cos(theta) * scale;
  const s = Math.sin(theta) * scale;
  const tx = m.mb[0] - (c * m.ma[0] - s * m.ma[1]);
  const ty = m.mb[1] - (s * m.ma[0] + c * m.ma[1]);
  return { scale, theta, tx, ty, rms: rms2D(a, b, w, scale, theta, tx, ty) };
}

/** Rotation matrix (row-major) of a unit quaternion (w, x, y, z). */
export function quaternionToMatrix(q: [number, number, number, number]): Mat3 {
  const [w, x, y, z] = q;
  return [
    1 - 2 * (y * y + z * z),
    2 * (x * y - w * z),
    2 * (x * z + w * y),
    2 * (x * y + w * z),
    1 - 2 * (x * x + z * z),
    2 * (y * z - w * x),
    2 * (x * z - w * y),
    2 * (y * z + w * x),
    1 - 2 * (x * x + y * y),
  ];
}

/**
 * Weighted least-squares rigid transform b ≈ R·a + t in 3D (Horn's closed-form unit-quaternion method: eigenvector of
 * the 4x4 matrix N with the largest eigenvalue; never returns a reflection). Needs >= 3 non-collinear points.
 */
export function fitRigid3D(a: Vec3[], b: Vec3[], w?: number[]): { R: Mat3; t: Vec3; rms: number } {
  checkPairs(a, b, w, 3, 'fitRigid3D');
  let W = 0;
  const ma: Vec3 = [0, 0, 0];
  const mb: Vec3 = [0, 0, 0];
  for (let i = 0; i < a.length; i++) {
    const wi = w ? w[i] : 1;
    W += wi;
    for (let k = 0; k < 3; k++) {
      ma[k] += wi * a[i][k];
      mb[k] += wi * b[i][k];
    }
  }
  for (let k = 0; k < 3; k++) {
    ma[k] /= W;
    mb[k] /= W;
  }
  const S = new Array<number>(9).fill(0); // S[i][j] = Σ w a'_i b'_j
  let spread = 0;
  for (let i = 0; i < a.length; i++) {
    const wi = w ? w[i] : 1;
    const pa = [a[i][0] - ma[0], a[i][1] - ma[1], a[i][2] - ma[2]];
    const pb = [b[i][0] - mb[0], b[i][1] - mb[1], b[i][2] - mb[2]];
    spread += wi * (pa[0] ** 2 + pa[1] ** 2 + pa[2] ** 2);
    for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) S[r * 3 + c] += wi * pa[r] * pb[c];
  }
  const [Sxx, Sxy, Sxz, Syx, Syy, Syz, Szx, Szy, Szz] = S;
  const N = [
    Sxx + Syy + Szz,
    Syz - Szy,
    Szx - Sxz,
    Sxy - Syx,
    Syz - Szy,
    Sxx - Syy - Szz,
    Sxy + Syx,
    Szx + Sxz,
    Szx - Sxz,
    Sxy + Syx,
    -Sxx + Syy - Szz,
    Syz + Szy,
    Sxy - Syx,
    Szx + Sxz,
    Syz + Szy,
    -Sxx - Syy + Szz,
  ];
  const { values, vectors } = eigenSymmetric(N, 4);
  if (!(values[0] - values[1] > 1e-9 * Math.max(spread, 1e-300))) {
    throw new Error('fitRigid3D: the rotation is not determined (points collinear or identical)');
  }
  const q: [number, number, number, number] = [vectors[0], vectors[4], vectors[8], vectors[12]];
  const R = quaternionToMatrix(q);
  const t: Vec3 = [
    mb[0] - (R[0] * ma[0] + R[1] * ma[1] + R[2] * ma[2]),
    mb[1] - (R[3] * ma[0] + R[4] * ma[1] + R[5] * ma[2]),
    mb[2] - (R[6] * ma[0] + R[7] * ma[1] + R[8] * ma[2]),
  ];
  let acc = 0;
  for (let i = 0; i < a.length; i++) {
    const wi = w ? w[i] : 1;
    for (let r = 0; r < 3; r++) {
      const e = R[r * 3] * a[i][0] + R[r * 3 + 1] * a[i][1] + R[r * 3 + 2] * a[i][2] + t[r] - b[i][r];
      acc += wi * e * e;
    }
  }
  return { R, t, rms: Math.sqrt(acc / W) };
}
