// Edge points of a ring under a directional (motion) blur, corrected by a model of the blurred ring. A linear blur of
// length L along m turns the print (paper P, ink K on the ring between the outer ellipse E_o and the inner one E_i,
// the disc D inside E_i) into
//   I(p) = P + (K - P) F_o(p) + (D - K) F_i(p),   F_E(p) = the fraction of the segment p + t m, |t| <= L/2, inside E,
// exact for a box blur and an ellipse (in the ellipse's unit-circle frame the segment stays a segment: F is the
// overlap of two intervals). Where the blur is as long as the ring is wide or the disc is across, a ray's level
// crossing no longer lies where the straight-edge picture of motion.ts puts it (the blur reaches the other edge;
// the disc's middle never gets back to white): the crossing of the model's profile along the same ray, at the same
// level, smoothed by the isotropic part of the blur, tells how far from the true edge the measured crossing is.
// Each edge point is moved by that difference and both ellipses are fitted again, a few times over (a fixed point:
// where the model matches the image, the corrected points lie on its ellipses).

import { MAXRAYS, S_COS, S_EV, S_EX, S_EY, S_SIN, sf, ssf } from './memory';
import { rayEllipseCS, sample } from './rays';
import { mClip, mClipGain, mDx, mDy, mLen, mSigma0, ringTrue, discTrue } from './motion';

/** Per ray of the last pass with a directional blur: the measured crossing radii (0: none), the levels they were taken at, the paper level. */
const M_RO = memory.data(MAXRAYS * 8);
const M_RI = memory.data(MAXRAYS * 8);
const M_LO = memory.data(MAXRAYS * 8);
const M_LI = memory.data(MAXRAYS * 8);
const M_P = memory.data(MAXRAYS * 8);
/** Per ray: the radii the outer and inner edge profiles spanned (where a crossing could be measured). */
const M_O0 = memory.data(MAXRAYS * 8);
const M_O1 = memory.data(MAXRAYS * 8);
const M_I0 = memory.data(MAXRAYS * 8);
const M_I1 = memory.data(MAXRAYS * 8);
/** Rays of the last mfPoints on which the model crosses its level inside the ray's profile: where an edge point is to be expected. */
export let mfExpected: i32 = 0;

@inline function ld(p: usize, k: i32): f64 {
  return load<f64>(p + (<usize>k << 3));
}
@inline function st(p: usize, k: i32, v: f64): void {
  store<f64>(p + (<usize>k << 3), v);
}

/** Clears ray k's notes (no crossing, no paper level). */
@inline export function mfClear(k: i32): void {
  st(M_RO, k, 0);
  st(M_RI, k, 0);
  st(M_P, k, -1);
  st(M_O1, k, -1);
  st(M_I1, k, -1);
}

/** Notes the radii ray k's outer (o0..o1) and inner (i0..i1) edge profiles span. */
@inline export function mfWindows(k: i32, o0: f64, o1: f64, i0: f64, i1: f64): void {
  st(M_O0, k, o0);
  st(M_O1, k, o1);
  st(M_I0, k, i0);
  st(M_I1, k, i1);
}

/** Notes ray k's paper level. */
@inline export function mfPaper(k: i32, p: f64): void {
  st(M_P, k, p);
}

/** Notes ray k's outer crossing at radius r, taken at level lv. */
@inline export function mfOuter(k: i32, r: f64, lv: f64): void {
  st(M_RO, k, r);
  st(M_LO, k, lv);
}

/** Notes ray k's inner crossing at radius r, taken at level lv. */
@inline export function mfInner(k: i32, r: f64, lv: f64): void {
  st(M_RI, k, r);
  st(M_LI, k, lv);
}

// the model's ellipses (centre, semi-axes, angle cosine / sine) and the blur in each one's unit-circle frame
let oCx: f64 = 0, oCy: f64 = 0, oA: f64 = 1, oB: f64 = 1, oC: f64 = 1, oS: f64 = 0;
let iCx: f64 = 0, iCy: f64 = 0, iA: f64 = 1, iB: f64 = 1, iC: f64 = 1, iS: f64 = 0;

/** Fraction of the blur segment centred at (x, y) inside the ellipse (centre ex, ey; semi-axes a, b; angle cos c, sin s). */
@inline function segInside(x: f64, y: f64, ex: f64, ey: f64, a: f64, b: f64, c: f64, s: f64): f64 {
  const px = x - ex, py = y - ey;
  const hl = 0.5 * mLen;
  const du = ((mDx * c + mDy * s) / a) * hl, dv = ((-mDx * s + mDy * c) / b) * hl;
  return segFrac((px * c + py * s) / a, (-px * s + py * c) / b, du, dv, du * du + dv * dv);
}

/** Fraction of the segment p + t d, |t| <= 1, inside the unit circle, p = (pu, pv), d = (du, dv), qa = |d|^2. */
@inline function segFrac(pu: f64, pv: f64, du: f64, dv: f64, qa: f64): f64 {
  const qb = pu * du + pv * dv, qc = pu * pu + pv * pv - 1;
  const disc = qb * qb - qa * qc;
  if (disc <= 0) return 0;
  const sq = Math.sqrt(disc);
  const t0 = Math.max(-qa, -qb - sq), t1 = Math.min(qa, -qb + sq);
  return t1 > t0 ? (0.5 * (t1 - t0)) / qa : 0;
}

// per ellipse: the blur's half-segment in its unit-circle frame (du, dv, |.|^2); per ray of modelCross: where the
// ray starts in that frame and its step per px
let oDu: f64 = 0, oDv: f64 = 0, oQa: f64 = 1, iDu: f64 = 0, iDv: f64 = 0, iQa: f64 = 1;
let oU0: f64 = 0, oV0: f64 = 0, oUd: f64 = 0, oVd: f64 = 0, iU0: f64 = 0, iV0: f64 = 0, iUd: f64 = 0, iVd: f64 = 0;

/** The model at radius r of the ray set up by modelCross (unclipped: its levels are mfUnclip's). */
@inline function modelAt(r: f64, paper: f64): f64 {
  const fo = segFrac(oU0 + r * oUd, oV0 + r * oVd, oDu, oDv, oQa);
  const fi = fo > 0 ? segFrac(iU0 + r * iUd, iV0 + r * iVd, iDu, iDv, iQa) : 0;
  return paper + (uK - paper) * fo + (uD - uK) * fi;
}

/**
 * The model's unclipped ink and disc levels for a ray whose paper reads `paper` (returns its unclipped paper level):
 * on a clipped print (motion.ts: mClip) the contrast the blur ramps over is mClipGain times the one seen, above the
 * ink where the paper clipped, below the paper where the ink did; the levels seen are clipped at clipLo .. clipHi.
 */
function mfUnclip(paper: f64): f64 {
  clipLo = -1e9;
  clipHi = 1e9;
  uK = mK;
  uD = mD;
  if (mClip > 0) {
    clipHi = Math.max(paper, mD);
    uD = mK + (mD - mK) * mClipGain;
    return mK + (paper - mK) * mClipGain;
  }
  if (mClip < 0) {
    clipLo = mK;
    uK = paper - (paper - mK) * mClipGain;
  }
  return paper;
}

/** mfUnclip's levels and clip limits. */
let uK: f64 = 0, uD: f64 = 0, clipLo: f64 = -1e9, clipHi: f64 = 1e9;

/** The model's ink and disc levels (mfLevels). */
let mK: f64 = 0, mD: f64 = 0;

/** Mean of 5 bilinear samples from (x, y) along (ux, uy), 0.5 px apart; -1 outside the frame. */
function sample5(x: f64, y: f64, ux: f64, uy: f64): f64 {
  let s: f64 = 0;
  for (let j = -2; j <= 2; j++) {
    const v = sample(x + 0.5 * <f64>j * ux, y + 0.5 * <f64>j * uy);
    if (v < 0) return -1;
    s += v;
  }
  return 0.2 * s;
}

/**
 * The ring's true ink and disc levels. Under a blur longer than the disc is wide the disc's middle never gets back to
 * the paper's white (its level there is the white times the fraction of the blur inside the disc), and under one longer
 * than the ring is wide the ink along the motion never gets to black; both show across the motion, diluted by a known
 * fraction. So the levels come from the image at the inner ellipse's centre and half-way across the ring at right
 * angles to the motion, solving the model there for the two unknowns (paper = pMean); the quantiles of motion.ts where that is ill-posed.
 */
function mfLevels(pMean: f64): void {
  mK = ringTrue;
  // (a printed disc is the paper's own white: under a blur as long as the disc is wide its middle shows less, and
  // a model ellipse stretched along the motion would read the same crossings with that greyer disc; the paper beside
  // the ring, sampled beyond the blur's reach, shows the white. A ring cut out on a darker body keeps its own disc level.)
  mD = Math.max(discTrue, pMean);
  const nx = -mDy, ny = mDx;
  // (on a clipped print the samples are clipped too: the quantiles)
  if (mClip != 0) return;
  const ic = sample5(iCx, iCy, nx, ny);
  // half-way across the ring on both sides, at right angles to the motion
  const ro = rayEllipseCS(oCx, oCy, nx, ny, oCx, oCy, oA, oB, oC, oS), ri = rayEllipseCS(oCx, oCy, nx, ny, iCx, iCy, iA, iB, iC, iS);
  const ro2 = rayEllipseCS(oCx, oCy, -nx, -ny, oCx, oCy, oA, oB, oC, oS), ri2 = rayEllipseCS(oCx, oCy, -nx, -ny, iCx, iCy, iA, iB, iC, iS);
  if (ic < 0 || ro <= 0 || ri <= 0 || ro2 <= 0 || ri2 <= 0) return;
  const ax = oCx + nx * 0.5 * (ro + ri), ay = oCy + ny * 0.5 * (ro + ri);
  const bx = oCx - nx * 0.5 * (ro2 + ri2), by = oCy - ny * 0.5 * (ro2 + ri2);
  const va = sample5(ax, ay, mDx, mDy), vb = sample5(bx, by, mDx, mDy);
  if (va < 0 || vb < 0) return;
  const foC = segInside(iCx, iCy, oCx, oCy, oA, oB, oC, oS), fiC = segInside(iCx, iCy, iCx, iCy, iA, iB, iC, iS);
  const foR = 0.5 * (segInside(ax, ay, oCx, oCy, oA, oB, oC, oS) + segInside(bx, by, oCx, oCy, oA, oB, oC, oS));
  const fiR = 0.5 * (segInside(ax, ay, iCx, iCy, iA, iB, iC, iS) + segInside(bx, by, iCx, iCy, iA, iB, iC, iS));
  const ir = 0.5 * (va + vb);
  // I = P (1 - Fo) + K (Fo - Fi) + D Fi at both points
  const a11 = foC - fiC, a12 = fiC, b1 = ic - pMean * (1 - foC);
  const a21 = foR - fiR, a22 = fiR, b2 = ir - pMean * (1 - foR);
  const det = a11 * a22 - a12 * a21;
  if (!(Math.abs(det) > 0.2) || fiC < 0.3 || foR - fiR < 0.3) return;
  const k = (b1 * a22 - a12 * b2) / det, d = (a11 * b2 - a21 * b1) / det;
  // (the blur only greys: the true levels lie beyond the quantiles)
  if (k < mK) mK = Math.max(0.0, k);
  if (d > mD) mD = Math.min(255.0, d);
}

const MSTEP: f64 = 0.25;
const MP = memory.data(256 * 8);
const GK = memory.data(64 * 8);

/**
 * Radius where the model's profile along ray (dx, dy) from (ox, oy), smoothed by a Gaussian of sg px, crosses level
 * (rising with r or not) nearest rGuess, searched within rGuess +- span; -1 when it does not.
 */
function modelCross(ox: f64, oy: f64, dx: f64, dy: f64, paper: f64, level: f64, rising: bool, rGuess: f64, span: f64, sg: f64): f64 {
  // Gaussian taps (every MSTEP px, out to 2.5 sigma)
  let nk = sg > 0.2 ? <i32>Math.ceil((2.5 * sg) / MSTEP) : 0;
  if (nk > 31) nk = 31;
  let ws: f64 = 0;
  for (let j = -nk; j <= nk; j++) {
    const t = (<f64>j * MSTEP) / Math.max(sg, 1e-3);
    const w = Math.exp(-0.5 * t * t);
    st(GK, j + nk, w);
    ws += w;
  }
  const r0 = Math.max(0.0, rGuess - span) - <f64>nk * MSTEP;
  let m = <i32>((2 * span) / MSTEP) + 1 + 2 * nk;
  if (m > 256) m = 256;
  // the ray in each ellipse's unit-circle frame
  let px = ox - oCx, py = oy - oCy;
  oU0 = (px * oC + py * oS) / oA; oV0 = (-px * oS + py * oC) / oB;
  oUd = (dx * oC + dy * oS) / oA; oVd = (-dx * oS + dy * oC) / oB;
  px = ox - iCx; py = oy - iCy;
  iU0 = (px * iC + py * iS) / iA; iV0 = (-px * iS + py * iC) / iB;
  iUd = (dx * iC + dy * iS) / iA; iVd = (-dx * iS + dy * iC) / iB;
  const up = mfUnclip(paper);
  for (let j = 0; j < m; j++) st(MP, j, modelAt(r0 + <f64>j * MSTEP, up));
  let best: f64 = -1, bestD: f64 = 1e30;
  let fp: f64 = 0;
  for (let j = nk; j < m - nk; j++) {
    let v: f64 = 0;
    for (let q = -nk; q <= nk; q++) v += ld(GK, q + nk) * ld(MP, j + q);
    v = Math.min(clipHi, Math.max(clipLo, v / ws));
    const fv = rising ? v - level : level - v;
    if (j > nk && fp < 0 && fv >= 0) {
      const rc = r0 + MSTEP * (<f64>(j - 1) + fp / (fp - fv));
      const d = Math.abs(rc - rGuess);
      if (d < bestD) {
        bestD = d;
        best = rc;
      }
    }
    fp = fv;
  }
  return best;
}

/** Sets the model's ellipses. */
export function mfSetEllipses(ocx: f64, ocy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64): void {
  oCx = ocx; oCy = ocy; oA = oa; oB = ob; oC = Math.cos(oang); oS = Math.sin(oang);
  iCx = icx; iCy = icy; iA = ia; iB = ib; iC = Math.cos(iang); iS = Math.sin(iang);
  const hl = 0.5 * mLen;
  oDu = ((mDx * oC + mDy * oS) / oA) * hl; oDv = ((-mDx * oS + mDy * oC) / oB) * hl; oQa = oDu * oDu + oDv * oDv;
  iDu = ((mDx * iC + mDy * iS) / iA) * hl; iDv = ((-mDx * iS + mDy * iC) / iB) * hl; iQa = iDu * iDu + iDv * iDv;
}

/**
 * Writes the corrected edge points of one edge (outer = true: E_o) into S_EX / S_EY / S_EV for n rays from (cx, cy):
 * each measured crossing moved by (model crossing - model edge). Returns how many points it wrote.
 */
export function mfPoints(n: i32, cx: f64, cy: f64, outer: bool): i32 {
  let cnt = 0;
  mfExpected = 0;
  const sg = mSigma0;
  let pSum: f64 = 0, pN = 0;
  for (let k = 0; k < n; k++) {
    const p = ld(M_P, k);
    if (p >= 0) {
      pSum += p;
      pN++;
    }
  }
  const pMean = pN > 0 ? pSum / <f64>pN : discTrue;
  mfLevels(pMean);
  for (let k = 0; k < n; k++) {
    ssf(S_EV, k, 0);
    const rm = outer ? ld(M_RO, k) : ld(M_RI, k);
    const dx = sf(S_COS, k), dy = sf(S_SIN, k);
    const rt = outer ? rayEllipseCS(cx, cy, dx, dy, oCx, oCy, oA, oB, oC, oS) : rayEllipseCS(cx, cy, dx, dy, iCx, iCy, iA, iB, iC, iS);
    if (rt <= 0) continue;
    if (rm <= 0) {
      // no crossing measured: is one to be expected? (the model's, at the level the ray would have used, inside its profile)
      const w0 = outer ? ld(M_O0, k) : ld(M_I0, k), w1 = outer ? ld(M_O1, k) : ld(M_I1, k);
      if (w1 <= w0) continue;
      const p1 = ld(M_P, k);
      const pp = p1 >= 0 ? p1 : pMean;
      const lv = outer ? 0.5 * (mK + pp) : 0.5 * (mK + mD);
      const re = modelCross(cx, cy, dx, dy, pp, lv, outer, rt, 0.5 * (w1 - w0) + 1.0, sg / Math.max(0.5, edgeCos(dx, dy, rt, outer)));
      if (re >= w0 && re <= w1) mfExpected++;
      continue;
    }
    // the paper level of the ray (the mean one where it has none)
    const p0 = ld(M_P, k);
    const paper = p0 >= 0 ? p0 : pMean;
    const level = outer ? ld(M_LO, k) : ld(M_LI, k);
    // the isotropic blur along the ray: sigma over the cosine between the ray and the edge's normal (at least 0.5)
    const cn = edgeCos(dx, dy, rt, outer);
    const rc = modelCross(cx, cy, dx, dy, paper, level, outer, rm, 2.0 + 0.5 * mLen, sg / Math.max(0.5, cn));
    if (rc < 0) continue;
    const r = rt + (rm - rc);
    ssf(S_EX, k, cx + dx * r);
    ssf(S_EY, k, cy + dy * r);
    ssf(S_EV, k, 1);
    cnt++;
    mfExpected++;
  }
  return cnt;
}

/** Cosine between ray (dx, dy) and the normal of the model's outer or inner ellipse where the ray meets it at r. */
@inline function edgeCos(dx: f64, dy: f64, r: f64, outer: bool): f64 {
  const a = outer ? oA : iA, b = outer ? oB : iB, c = outer ? oC : iC, s = outer ? oS : iS;
  const u = (dx * c + dy * s) * r, v = (-dx * s + dy * c) * r;
  const gu = u / (a * a), gv = v / (b * b);
  const nx = gu * c - gv * s, ny = gu * s + gv * c;
  const nl = Math.sqrt(nx * nx + ny * ny);
  return nl > 0 ? Math.abs(nx * dx + ny * dy) / nl : 1;
}
