// Conics as symmetric 3x3 matrices Q (row-major): a point (x, y) lies on the conic when [x y 1]·Q·[x y 1]ᵀ = 0.
import type { Ellipse, Vec2 } from './types.ts';
import { type Mat3, solveLinear } from './linalg.ts';

/** Ellipse parameters → conic matrix, scaled so that Q is negative (−1) at the centre... i.e. inside < 0 < outside. */
export function ellipseToConic(e: Ellipse): Mat3 {
  const c = Math.cos(e.angle);
  const s = Math.sin(e.angle);
  const ia = 1 / (e.a * e.a);
  const ib = 1 / (e.b * e.b);
  const A = c * c * ia + s * s * ib;
  const B = 2 * c * s * (ia - ib);
  const C = s * s * ia + c * c * ib;
  const D = -2 * A * e.cx - B * e.cy;
  const E = -B * e.cx - 2 * C * e.cy;
  const F = A * e.cx * e.cx + B * e.cx * e.cy + C * e.cy * e.cy - 1;
  return [A, B / 2, D / 2, B / 2, C, E / 2, D / 2, E / 2, F];
}

/** Conic matrix → ellipse parameters (a >= b, angle in (−π/2, π/2]); throws if the conic is not a real ellipse. */
export function conicToEllipse(Q: Mat3): Ellipse {
  let A = Q[0];
  let B2 = (Q[1] + Q[3]) / 2;
  let C = Q[4];
  let D2 = (Q[2] + Q[6]) / 2;
  let E2 = (Q[5] + Q[7]) / 2;
  let F = Q[8];
  const disc = A * C - B2 * B2;
  if (!(disc > 0)) throw new Error('conicToEllipse: the conic is not an ellipse (4AC − B² <= 0)');
  if (A < 0) {
    A = -A;
    B2 = -B2;
    C = -C;
    D2 = -D2;
    E2 = -E2;
    F = -F;
  }
  const [cx, cy] = solveLinear([A, B2, B2, C], [-D2, -E2], 2);
  const f0 = F + D2 * cx + E2 * cy; // conic value at the centre
  if (!(f0 < 0)) throw new Error('conicToEllipse: the conic is an imaginary or degenerate ellipse');
  // Eigenvalues of [[A, B2], [B2, C]]: the smaller one belongs to the major axis.
  const mean = (A + C) / 2;
  const half = Math.hypot((A - C) / 2, B2);
  const lSmall = mean - half;
  const lBig = mean + half;
  const a = Math.sqrt(-f0 / lSmall);
  const b = Math.sqrt(-f0 / lBig);
  // Major-axis direction: eigenvector of lSmall.
  let angle = half === 0 ? 0 : 0.5 * Math.atan2(-2 * B2, C - A);
  if (angle <= -Math.PI / 2) angle += Math.PI;
  if (angle > Math.PI / 2) angle -= Math.PI;
  return { cx, cy, a, b, angle };
}

/** n points evenly spaced in the ellipse's parameter (not arc length), starting on the +a axis. */
export function sampleEllipse(e: Ellipse, n: number): Vec2[] {
  const c = Math.cos(e.angle);
  const s = Math.sin(e.angle);
  const out: Vec2[] = [];
  for (let i = 0; i < n; i++) {
    const t = (2 * Math.PI * i) / n;
    const p = e.a * Math.cos(t);
    const q = e.b * Math.sin(t);
    out.push([e.cx + p * c - q * s, e.cy + p * s + q * c]);
  }
  return out;
}

/** Real roots of λ³ + b λ² + c λ + d = 0 (one or three). */
function cubicRoots(b: number, c: number, d: number): number[] {
  const p = c - (b * b) / 3;
  const q = (2 * b * b * b) / 27 - (b * c) / 3 + d;
  const shift = -b / 3;
  const disc = (q * q) / 4 + (p * p * p) / 27;
  if (p < 0 && disc <= 0) {
    const m = 2 * Math.sqrt(-p / 3);
    const arg = Math.max(-1, Math.min(1, (3 * q) / (p * m)));
    const th = Math.acos(arg) / 3;
    return [0, 1, 2].map((k) => m * Math.cos(th - (2 * Math.PI * k) / 3) + shift);
  }
  const sq = Math.sqrt(Math.max(disc, 0));
  const r = Math.cbrt(-q / 2 + sq) + Math.cbrt(-q / 2 - sq);
  return [r + shift];
}

/** Null vector of the 3x3 matrix M − λI from the largest cross product of two of its rows. */
function nullVector3(M: number[], lambda: number): [number, number, number] {
  const r0 = [M[0] - lambda, M[1], M[2]];
  const r1 = [M[3], M[4] - lambda, M[5]];
  const r2 = [M[6], M[7], M[8] - lambda];
  const cr = (a: number[], b: number[]): [number, number, number] => [
    a[1] * b[2] - a[2] * b[1],
    a[2] * b[0] - a[0] * b[2],
    a[0] * b[1] - a[1] * b[0],
  ];
  const cands = [cr(r0, r1), cr(r0, r2), cr(r1, r2)];
  let best = cands[0];
  let bestN = -1;
  for (const v of cands) {
    const n = Math.hypot(v[0], v[1], v[2]);
    if (n > bestN) {
      bestN = n;
      best = v;
    }
  }
  return best;
}

/**
 * Least-squares ellipse fit to points (Fitzgibbon's direct ellipse fit, Halíř–Flusser numerically stable form),
 * on points centred and scaled to RMS radius √2 first. Returns the conic matrix with unit Frobenius norm.
 * Needs >= 5 points not on a line; throws when no ellipse fits.
 */
export function fitConic(points: Vec2[]): Mat3 {
  const n = points.length;
  if (n < 5) throw new Error(`fitConic: need at least 5 points (got ${n})`);
  let mx = 0;
  let my = 0;
  for (const [x, y] of points) {
    mx += x;
    my += y;
  }
  mx /= n;
  my /= n;
  let rr = 0;
  for (const [x, y] of points) rr += (x - mx) ** 2 + (y - my) ** 2;
  const s = Math.sqrt((2 * n) / rr);
  if (!Number.isFinite(s)) throw new Error('fitConic: points are all identical');
  // Scatter blocks: D1 = [x², xy, y²], D2 = [x, y, 1].
  const S1 = new Array<number>(9).fill(0);
  const S2 = new Array<number>(9).fill(0);
  const S3 = new Array<number>(9).fill(0);
  // Accumulate the distinct monomials of degree 0..4 once; the scatter blocks are rearrangements of them.
  let x1 = 0,
    y1 = 0,
    x2 = 0,
    xy = 0,
    y2 = 0,
    x3 = 0,
    x2y = 0,
    xy2 = 0,
    y3 = 0,
    x4 = 0,
    x3y = 0,
    x2y2 = 0,
    xy3 = 0,
    y4 = 0;
  for (const [px, py] of points) {
    const x = (px - mx) * s;
    const y = (py - my) * s;
    const xx = x * x;
    const yy = y * y;
    const xyv = x * y;
    x1 += x;
    y1 += y;
    x2 += xx;
    xy += xyv;
    y2 += yy;
    x3 += xx * x;
    x2y += xx * y;
    xy2 += x * yy;
    y3 += yy * y;
    x4 += xx * xx;
    x3y += xx * xyv;
    x2y2 += xx * yy;
    xy3 += xyv * yy;
    y4 += yy * yy;
  }
  S1.splice(0, 9, x4, x3y, x2y2, x3y, x2y2, xy3, x2y2, xy3, y4);
  S2.splice(0, 9, x3, x2y, x2, x2y, xy2, xy, xy2, y3, y2);
  S3.splice(0, 9, x2, xy, x1, xy, y2, y1, x1, y1, n);
  // T = −S3⁻¹ S2ᵀ (columns solved one by one).
  const T = new Array<number>(9);
  for (let j = 0; j < 3; j++) {
    const col = solveLinear(S3, [-S2[j * 3], -S2[j * 3 + 1], -S2[j * 3 + 2]], 3); // column j of T
    for (let i = 0; i < 3; i++) T[i * 3 + j] = col[i];
  }
  // M = S1 + S2·T, then premultiply by C1⁻¹ = [[0,0,1/2],[0,−1,0],[1/2,0,0]].
  const Mr = new Array<number>(9);
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) {
      Mr[i * 3 + j] = S1[i * 3 + j] + S2[i * 3] * T[j] + S2[i * 3 + 1] * T[3 + j] + S2[i * 3 + 2] * T[6 + j];
    }
  }
  const M = [Mr[6] / 2, Mr[7] / 2, Mr[8] / 2, -Mr[3], -Mr[4], -Mr[5], Mr[0] / 2, Mr[1] / 2, Mr[2] / 2];
  const tr = M[0] + M[4] + M[8];
  const minors = M[0] * M[4] - M[1] * M[3] + M[0] * M[8] - M[2] * M[6] + M[4] * M[8] - M[5] * M[7];
  const det = M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
  let best: number[] | null = null;
  let bestScore = 0;
  for (const lambda of cubicRoots(-tr, minors, -det)) {
    const a1 = nullVector3(M, lambda);
    const nn = a1[0] * a1[0] + a1[1] * a1[1] + a1[2] * a1[2];
    if (!(nn > 0)) continue;
    const score = (4 * a1[0] * a1[2] - a1[1] * a1[1]) / nn;
    if (score > bestScore) {
      bestScore = score;
      best = a1;
    }
  }
  if (best === null) throw new Error('fitConic: no ellipse fits these points');
  const a1 = best;
  const a2 = [
    T[0] * a1[0] + T[1] * a1[1] + T[2] * a1[2],
    T[3] * a1[0] + T[4] * a1[1] + T[5] * a1[2],
    T[6] * a1[0] + T[7] * a1[1] + T[8] * a1[2],
  ];
  const [A, B, C, D, E, F] = [a1[0], a1[1], a1[2], a2[0], a2[1], a2[2]];
  // Conic in scaled coordinates p' = K·p, K = [[s,0,−s·mx],[0,s,−s·my],[0,0,1]]; original Q = Kᵀ·Q'·K.
  const Qp = [A, B / 2, D / 2, B / 2, C, E / 2, D / 2, E / 2, F];
  const K = [s, 0, -s * mx, 0, s, -s * my, 0, 0, 1];
  const Q = new Array<number>(9).fill(0);
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) {
      let acc = 0;
      for (let k = 0; k < 3; k++) for (let l = 0; l < 3; l++) acc += K[k * 3 + i] * Qp[k * 3 + l] * K[l * 3 + j];
      Q[i * 3 + j] = acc;
    }
  }
  let fro = 0;
  for (const v of Q) fro += v * v;
  fro = Math.sqrt(fro);
  return Q.map((v) => v / fro);
}

/** Least-squares ellipse through points (see fitConic). */
export function fitEllipse(points: Vec2[]): Ellipse {
  return conicToEllipse(fitConic(points));
}
