// Ellipses: from pixel moments, and fitted to edge points (a conic with A + C = 1, Sampson reweighting, robust
// rejection of outliers by the residuals' median); the roundness of one ellipse seen through another.

import { S_ED, S_EV, S_EX, S_EY, S_RES, S_TMP, scrP, sf, ssf } from './memory';

// momentsEllipse's output
export let mCx: f64 = 0;
export let mCy: f64 = 0;
export let mA: f64 = 0;
export let mB: f64 = 0;
export let mAng: f64 = 0;

/** Ellipse from pixel moments (sums relative to (rx, ry)): centre, semi-axes 2*sqrt(eigenvalue), angle. */
export function momentsEllipse(n: f64, sx: f64, sy: f64, sxx: f64, syy: f64, sxy: f64, rx: f64, ry: f64): void {
  const mx = sx / n;
  const my = sy / n;
  const cxx = sxx / n - mx * mx;
  const cyy = syy / n - my * my;
  const cxy = sxy / n - mx * my;
  const tr = cxx + cyy;
  const df = Math.sqrt(Math.max(0.0, (cxx - cyy) * (cxx - cyy) + 4 * cxy * cxy));
  const l1 = 0.5 * (tr + df);
  const l2 = Math.max(0.0, 0.5 * (tr - df));
  mCx = rx + mx;
  mCy = ry + my;
  mA = 2 * Math.sqrt(l1);
  mB = 2 * Math.sqrt(l2);
  mAng = normAngle(0.5 * Math.atan2(2 * cxy, cxx - cyy));
}

@inline function normAngle(a: f64): f64 {
  while (a > Math.PI / 2) a -= Math.PI;
  while (a <= -Math.PI / 2) a += Math.PI;
  return a;
}

// fitEllipse's output (pixels; eRms in px, eInl the inlier count)
export let eCx: f64 = 0;
export let eCy: f64 = 0;
export let eA: f64 = 0;
export let eB: f64 = 0;
export let eAng: f64 = 0;
export let eRms: f64 = 0;
export let eInl: i32 = 0;

let sol0: f64 = 0;
let sol1: f64 = 0;
let sol2: f64 = 0;
let sol3: f64 = 0;
let sol4: f64 = 0;

/**
 * Solves the symmetric positive definite 5x5 system A x = b (upper triangle aRC, right side bR) by LDL^T
 * into sol0..sol4; false when a pivot is not positive (degenerate point set).
 */
function solveSym5(a00: f64, a01: f64, a02: f64, a03: f64, a04: f64, a11: f64, a12: f64, a13: f64, a14: f64,
  a22: f64, a23: f64, a24: f64, a33: f64, a34: f64, a44: f64, b0: f64, b1: f64, b2: f64, b3: f64, b4: f64): bool {
  const d0 = a00;
  if (!(d0 > 1e-14)) return false;
  const l10 = a01 / d0, l20 = a02 / d0, l30 = a03 / d0, l40 = a04 / d0;
  const d1 = a11 - l10 * a01;
  if (!(d1 > 1e-14)) return false;
  const e21 = a12 - l20 * a01, e31 = a13 - l30 * a01, e41 = a14 - l40 * a01;
  const l21 = e21 / d1, l31 = e31 / d1, l41 = e41 / d1;
  const d2 = a22 - l20 * a02 - l21 * e21;
  if (!(d2 > 1e-14)) return false;
  const e32 = a23 - l30 * a02 - l31 * e21, e42 = a24 - l40 * a02 - l41 * e21;
  const l32 = e32 / d2, l42 = e42 / d2;
  const d3 = a33 - l30 * a03 - l31 * e31 - l32 * e32;
  if (!(d3 > 1e-14)) return false;
  const e43 = a34 - l40 * a03 - l41 * e31 - l42 * e32;
  const l43 = e43 / d3;
  const d4 = a44 - l40 * a04 - l41 * e41 - l42 * e42 - l43 * e43;
  if (!(d4 > 1e-14)) return false;
  const z0 = b0;
  const z1 = b1 - l10 * z0;
  const z2 = b2 - l20 * z0 - l21 * z1;
  const z3 = b3 - l30 * z0 - l31 * z1 - l32 * z2;
  const z4 = b4 - l40 * z0 - l41 * z1 - l42 * z2 - l43 * z3;
  const x4 = z4 / d4;
  const x3 = z3 / d3 - l43 * x4;
  const x2 = z2 / d2 - l32 * x3 - l42 * x4;
  const x1 = z1 / d1 - l21 * x2 - l31 * x3 - l41 * x4;
  const x0 = z0 / d0 - l10 * x1 - l20 * x2 - l30 * x3 - l40 * x4;
  sol0 = x0;
  sol1 = x1;
  sol2 = x2;
  sol3 = x3;
  sol4 = x4;
  return true;
}

/**
 * k-th smallest of the first n values at S_TMP (quickselect; reorders them). Each pass parts the range about its middle
 * value into the values below it, equal to it and above it without a branch on the data (a swap a value and a compare
 * moved into the count: the values of rays and residuals are as random as the order the branches would guess);
 * ranges of 12 or fewer (or a NaN's) are sorted by insertion.
 */
export function selectTmp(n: i32, k: i32): f64 {
  const a = scrP + <usize>S_TMP;
  let lo = 0;
  let hi = n - 1;
  while (hi - lo >= 12) {
    const pv = load<f64>(a + (<usize>((lo + hi) >> 1) << 3));
    // (a NaN parts nothing: the insertion sort takes the range)
    if (pv != pv) break;
    // [lo, s): below pv
    let s = lo;
    for (let i = lo; i <= hi; i++) {
      const pi = a + (<usize>i << 3), ps = a + (<usize>s << 3);
      const v = load<f64>(pi);
      store<f64>(pi, load<f64>(ps));
      store<f64>(ps, v);
      s += <i32>(v < pv);
    }
    if (k < s) {
      hi = s - 1;
      continue;
    }
    // [s, e): equal to pv (none is below it now)
    let e = s;
    for (let i = s; i <= hi; i++) {
      const pi = a + (<usize>i << 3), pe = a + (<usize>e << 3);
      const v = load<f64>(pi);
      store<f64>(pi, load<f64>(pe));
      store<f64>(pe, v);
      e += <i32>(v <= pv);
    }
    if (k < e) return pv;
    lo = e;
  }
  for (let i = lo + 1; i <= hi; i++) {
    const v = load<f64>(a + (<usize>i << 3));
    let j = i - 1;
    while (j >= lo && load<f64>(a + (<usize>j << 3)) > v) {
      store<f64>(a + (<usize>(j + 1) << 3), load<f64>(a + (<usize>j << 3)));
      j--;
    }
    store<f64>(a + (<usize>(j + 1) << 3), v);
  }
  return load<f64>(a + (<usize>k << 3));
}

/** Median (upper median for even n) of the first n values at S_TMP. */
export function medianTmp(n: i32): f64 {
  if (n == 0) return 0;
  return selectTmp(n, n >> 1);
}

let fitIters = 4; // reweighting iterations (refineFast: 2, starting from an ellipse known to within a pixel)
let fitCutIters = 3; // iterations that recompute the robust cut from the residuals' median

/** Sets fitEllipse's reweighting iterations and how many of them recompute the robust cut (4 and 3 unless a caller changes them). */
@inline export function setFitIterations(iters: i32, cutIters: i32): void {
  fitIters = iters;
  fitCutIters = cutIters;
}

/**
 * Fits an ellipse to the n edge points at S_EX/S_EY whose S_EV flag is non-zero; flags become the inlier
 * set. Outputs eCx..eAng (pixels), eRms (px), eInl. Returns false on a degenerate fit.
 */
export function fitEllipse(n: i32, minResPx: f64): bool {
  let cnt = 0;
  let mx: f64 = 0, my: f64 = 0;
  for (let k = 0; k < n; k++) {
    if (sf(S_EV, k) > 0) {
      mx += sf(S_EX, k);
      my += sf(S_EY, k);
      cnt++;
    }
  }
  if (cnt < 6) return false;
  mx /= <f64>cnt;
  my /= <f64>cnt;
  let ss: f64 = 0;
  for (let k = 0; k < n; k++) {
    if (sf(S_EV, k) > 0) {
      const ux = sf(S_EX, k) - mx;
      const uy = sf(S_EY, k) - my;
      ss += ux * ux + uy * uy;
    }
  }
  const s = Math.sqrt(ss / (2 * <f64>cnt));
  if (!(s > 1e-6)) return false;
  const inv = 1 / s;
  // S_ED holds weights for the current iteration; S_EV holds validity (1 = valid edge point).
  // inlier flags are kept in the sign of S_ED weights: weight 0 = excluded.
  for (let k = 0; k < n; k++) ssf(S_ED, k, sf(S_EV, k) > 0 ? 1.0 : 0.0);
  let A: f64 = 0, B: f64 = 0, C: f64 = 0, D: f64 = 0, E: f64 = 0, F: f64 = 0;
  let inl = 0;
  let rms: f64 = 0;
  let cut: f64 = 1e30;
  let pA: f64 = 0, pB: f64 = 0, pD: f64 = 0, pE: f64 = 0, pF: f64 = 0;
  let pInl = -1;
  for (let iter = 0; iter < fitIters; iter++) {
    let a00: f64 = 0, a01: f64 = 0, a02: f64 = 0, a03: f64 = 0, a04: f64 = 0, a05: f64 = 0;
    let a11: f64 = 0, a12: f64 = 0, a13: f64 = 0, a14: f64 = 0, a15: f64 = 0;
    let a22: f64 = 0, a23: f64 = 0, a24: f64 = 0, a25: f64 = 0;
    let a33: f64 = 0, a34: f64 = 0, a35: f64 = 0;
    let a44: f64 = 0, a45: f64 = 0;
    let used = 0;
    for (let k = 0; k < n; k++) {
      const w = sf(S_ED, k);
      if (w <= 0) continue;
      used++;
      const u = (sf(S_EX, k) - mx) * inv;
      const v = (sf(S_EY, k) - my) * inv;
      const r0 = u * u - v * v, r1 = u * v, r2 = u, r3 = v, rhs = -v * v;
      const w0 = w * r0, w1 = w * r1, w2 = w * r2, w3 = w * r3;
      a00 += w0 * r0; a01 += w0 * r1; a02 += w0 * r2; a03 += w0 * r3; a04 += w0; a05 += w0 * rhs;
      a11 += w1 * r1; a12 += w1 * r2; a13 += w1 * r3; a14 += w1; a15 += w1 * rhs;
      a22 += w2 * r2; a23 += w2 * r3; a24 += w2; a25 += w2 * rhs;
      a33 += w3 * r3; a34 += w3; a35 += w3 * rhs;
      a44 += w; a45 += w * rhs;
    }
    if (used < 6) return false;
    if (!solveSym5(a00, a01, a02, a03, a04, a11, a12, a13, a14, a22, a23, a24, a33, a34, a44, a05, a15, a25, a35, a45)) return false;
    A = sol0;
    B = sol1;
    C = 1 - sol0;
    D = sol2;
    E = sol3;
    F = sol4;
    if (4 * A * C - B * B <= 0) return false;
    // residuals once; robust cut from their median (first iterations only)
    let m = 0;
    for (let k = 0; k < n; k++) {
      if (sf(S_EV, k) <= 0) continue;
      const u = (sf(S_EX, k) - mx) * inv;
      const v = (sf(S_EY, k) - my) * inv;
      const q = A * u * u + B * u * v + C * v * v + D * u + E * v + F;
      const gx = 2 * A * u + B * v + D;
      const gy = B * u + 2 * C * v + E;
      const g2 = gx * gx + gy * gy + 1e-300;
      const d = Math.abs(q) / Math.sqrt(g2) * s;
      ssf(S_RES, k, d);
      ssf(S_ED, k, 1 / g2);
      if (iter < fitCutIters) ssf(S_TMP, m, d);
      m++;
    }
    if (iter < fitCutIters) cut = Math.max(minResPx, 3.5 * 1.4826 * medianTmp(m));
    inl = 0;
    rms = 0;
    for (let k = 0; k < n; k++) {
      if (sf(S_EV, k) <= 0) {
        ssf(S_ED, k, 0);
        continue;
      }
      const d = sf(S_RES, k);
      if (d <= cut) {
        inl++;
        rms += d * d;
      } else {
        ssf(S_ED, k, 0);
      }
    }
    // converged: same inliers and (almost) the same conic, further reweighting changes nothing measurable
    if (iter >= 1 && inl == pInl && Math.abs(A - pA) + Math.abs(B - pB) + Math.abs(D - pD) + Math.abs(E - pE) + Math.abs(F - pF) < 1e-7) break;
    pA = A; pB = B; pD = D; pE = E; pF = F;
    pInl = inl;
  }
  eInl = inl;
  eRms = inl > 0 ? Math.sqrt(rms / <f64>inl) : 1e9;
  // conic -> ellipse (normalized coords)
  const det = 4 * A * C - B * B;
  const xc = (B * E - 2 * C * D) / det;
  const yc = (B * D - 2 * A * E) / det;
  const f0 = A * xc * xc + B * xc * yc + C * yc * yc + D * xc + E * yc + F;
  const tr = A + C;
  const df = Math.sqrt((A - C) * (A - C) + B * B);
  const lmax = 0.5 * (tr + df);
  const lmin = 0.5 * (tr - df);
  if (!(lmin > 0) || !(f0 < 0)) return false;
  eA = Math.sqrt(-f0 / lmin) * s;
  eB = Math.sqrt(-f0 / lmax) * s;
  eAng = normAngle(0.5 * Math.atan2(B, A - C) + Math.PI / 2);
  eCx = mx + xc * s;
  eCy = my + yc * s;
  return true;
}

/** b'/a' of the inner ellipse mapped by the affine map that turns the outer ellipse into a unit circle. */
export function innerRoundness(oa: f64, ob: f64, oang: f64, ia: f64, ib: f64, iang: f64): f64 {
  // M_i = R_i diag(1/ia^2, 1/ib^2) R_i^T ; N = D R_o^T M_i R_o D with D = diag(oa, ob)
  const d = iang - oang;
  const c = Math.cos(d);
  const s = Math.sin(d);
  const p = 1 / (ia * ia);
  const q = 1 / (ib * ib);
  // R_o^T M_i R_o = R(d) diag(p, q) R(d)^T
  const m00 = c * c * p + s * s * q;
  const m01 = c * s * (p - q);
  const m11 = s * s * p + c * c * q;
  const n00 = oa * oa * m00;
  const n01 = oa * ob * m01;
  const n11 = ob * ob * m11;
  const tr = n00 + n11;
  const df = Math.sqrt((n00 - n11) * (n00 - n11) + 4 * n01 * n01);
  const lmax = 0.5 * (tr + df);
  const lmin = 0.5 * (tr - df);
  if (!(lmin > 0)) return 0;
  return Math.sqrt(lmin / lmax);
}
