// Ring refinement: rays from the coarse centre across both edges of the ring, sub-pixel level crossings,
// an ellipse fit to each edge, the blur estimate and its correction. refineRing for a candidate of the cold
// scan, refineFast for a tracked target whose ellipses are known to within a pixel or two.

import { P_BLUR_CORR, P_MAX_DIRTY, P_MIN_CONTRAST, P_RAYS, P_TRACK_RAYS } from '../src/layout';
import { MAXRAYS, S_COS, S_ES, S_ES2, S_EV, S_EX, S_EY, S_SIN, S_TMP, par, sf, ssf } from './memory';
import { eA, eAng, eB, eCx, eCy, eInl, eRms, fitEllipse, innerRoundness, medianTmp, setFitIterations } from './ellipse';
import { crossQ, crossR, pqHi, pqLo, profCross, profile, profileQ } from './profiles';
import { ensureRays, rayEllipseCS, rayLastMin, rayMax, rayMin, raysN, rayStride, rsMin, sample } from './rays';
import { mfClear, mfExpected, mfInner, mfOuter, mfPaper, mfPoints, mfSetEllipses, mfWindows } from './motionfit';
import { clearMotion, estimateMotion, mLen, mSigma0, noteLevels, noteSlope, projLen, smearReach, trueDisc, trueRing } from './motion';

/** Set while searching tracked windows: the refinement then uses P_TRACK_RAYS rays. */
let trackMode: bool = false;
/** Most rounds of the blurred-ring model's correction of the edge points under a directional blur (motionfit.ts). */
const MODEL_ROUNDS = 3;

/** Whether the next refinements are of tracked targets (P_TRACK_RAYS rays) or of the cold scan's candidates (P_RAYS). */
/** When >= 0, the margin test's ink is what is darker than this (a darker retry's split, candidate.ts), not what is nearly as dark as the ring. */
let dirtyBelow: f64 = -1;

/** Sets the margin test's ink level (-1: as dark as the ring, relative to the paper). */
@inline export function setDirtyBelow(v: f64): void {
  dirtyBelow = v;
}

/** The shortest directional blur (px) the next refineRing needs to go on past its first pass (0: none; candidate.ts: a hole tried as a disc). */
let minMotion: f64 = 0;

/** The longest directional blur (px) a refineRing measured since resetFrameMotion (candidate.ts: a full scan's). */
export let frameMotion: f64 = 0;

@inline export function resetFrameMotion(): void {
  frameMotion = 0;
}

/** Sets the shortest directional blur the next refineRing needs (0: none). */
@inline export function setMinMotion(v: f64): void {
  minMotion = v;
}

@inline export function setTrackMode(on: bool): void {
  trackMode = on;
}

// the last refinement's output: both ellipses (rO_, rI_: centre, axes, angle, RMS residual, inlier fraction),
// the ring and disc levels, the blur estimate, and what the candidate tests read from it
export let rawSim: f64 = 1;
/** The inner edge's axis ratio above the outer's before the blur correction (a tilted print bent over a robot's top can read so). */
export let rawInnerRounder: bool = false;
export let rRingLevel: f64 = 0; // mean ring / disc levels seen by the rays
export let rDiscLevel: f64 = 0;
/** Of the clipped levels, the ink crushed to black on many rays (edges pushed into the paper: the ring reads thicker). */
export let rInkCrushed: bool = false;
export let rClipped: bool = false; // levels saturated on many rays: edges biased, ratio test relaxed
const INK_NEAR = memory.data(MAXRAYS);
export let rCrowded: bool = false; // ink near the ring (within its radius of it) on two opposite sides: it may be a letter in a word
export let rO_cx: f64 = 0, rO_cy: f64 = 0, rO_a: f64 = 0, rO_b: f64 = 0, rO_ang: f64 = 0, rO_rms: f64 = 0, rO_inl: f64 = 0;
export let rI_cx: f64 = 0, rI_cy: f64 = 0, rI_a: f64 = 0, rI_b: f64 = 0, rI_ang: f64 = 0, rI_rms: f64 = 0, rI_inl: f64 = 0;
/** Edge blur estimate (Gaussian sigma of the 20-80 % edge width), px; 0 with too few edge widths. */
export let eSigma: f64 = 0;

/**
 * Appends to the edge widths (S_ES2, sigN of them so far; returns the new count) the 20-80 % width of the edge whose
 * 50 % crossing is at r50 in the last profile(), from level `from` (ring side of the outer edge, disc side of the
 * inner one) to level `to`.
 */
@inline function edgeWidth(from: f64, to: f64, rising: bool, r50: f64, sigN: i32): i32 {
  if (sigN < MAXRAYS && profCross(from + 0.2 * (to - from), rising, r50)) {
    const r20 = crossR;
    if (profCross(from + 0.8 * (to - from), rising, r50) && crossR > r20) {
      ssf(S_ES2, sigN, crossR - r20);
      return sigN + 1;
    }
  }
  return sigN;
}

/** edgeWidth() on the last profileQ() (16.16 levels lo .. hi, rising). */
@inline function edgeWidthQ(lo: i32, hi: i32, r50: f64, sigN: i32): i32 {
  if (sigN < MAXRAYS && crossQ(lo + <i32>(0.2 * <f64>(hi - lo)), r50)) {
    const r20 = crossR;
    if (crossQ(lo + <i32>(0.8 * <f64>(hi - lo)), r50) && crossR > r20) {
      ssf(S_ES2, sigN, crossR - r20);
      return sigN + 1;
    }
  }
  return sigN;
}

// refineRing's per-ray accumulators (castRay adds to them)
let aOut = 0, aIn = 0, aLvN = 0, aSigN = 0, aDirty = 0, aClipped = 0, aCrushed = 0;
let aRingSum: f64 = 0, aDiscSum: f64 = 0;

/**
 * One ray of refineRing: samples the disc, ring and paper levels and short profiles across the inner and outer
 * edges, finds the level crossings at (ring+paper)/2 and (ring+disc)/2 (edge points into S_EX/S_EY/S_EV and S_ES).
 * First pass (second = false): the ray's own levels, edge widths on every other ray. Second pass (after
 * estimateMotion found a directional blur): where the blur washed the ring or the disc out, their true levels, and the
 * paper beyond the blur's reach (motion.ts).
 */
function castRay(k: i32, cx: f64, cy: f64, oa: f64, ob: f64, oc: f64, os: f64, icx: f64, icy: f64, ia: f64, ib: f64, ic: f64, is: f64,
  minC: f64, checkNear: bool, doSig: bool, second: bool): void {
  const dx = sf(S_COS, k);
  const dy = sf(S_SIN, k);
  ssf(S_EV, k, 0);
  ssf(S_ES, k, 0);
  if (!second) noteLevels(k, -1, -1);
  else mfClear(k);
  const ro = rayEllipseCS(cx, cy, dx, dy, cx, cy, oa, ob, oc, os);
  const ri = rayEllipseCS(cx, cy, dx, dy, icx, icy, ia, ib, ic, is);
  if (ro <= 0 || ri <= 0 || ro - ri < 1.0) return;
  const w = ro - ri;
  let ring = rayMin(cx, cy, dx, dy, ri + 0.3 * w, ri + 0.7 * w, 3);
  if (ring < 0) return;
  let disc = rayMax(cx, cy, dx, dy, ri * 0.2, ri * 0.6, 3);
  // how far the blur reaches along this ray (second pass), px
  let ext: f64 = 0;
  if (second) {
    const lp = projLen(dx, dy);
    ring = trueRing(ring, lp, w);
    disc = trueDisc(disc, lp, ri);
    ext = smearReach(dx, dy, ro, oa, ob, oc, os);
  } else noteLevels(k, ring, disc);
  if (disc >= 0) {
    aRingSum += ring;
    aDiscSum += disc;
    aLvN++;
  }
  const po = Math.max(2.0, 0.4 * w);
  let paper = rayMax(cx, cy, dx, dy, ro + 1 + ext, ro + po + ext, 4);
  // the paper margin just outside the ring must be clear (text next to a bold "o" is not)
  // (its window scales down on small rings, whose printed margin — 0.3 of the radius on our sheets — is only 2 px wide)
  // (not judged where the ring is under 6 px from the centre: its ~2 px margin is then mostly the blur of the ring's own edge and of the paper's)
  // (second pass: beyond the directional blur's reach, ext, which smears the ring's own ink that far out along the
  // motion; not judged where that reach is over 0.15 of the radius: the ring's own smear then covers a printed margin)
  const mg = ro >= 6 && ext <= 0.15 * ro ? rayMax(cx, cy, dx, dy, ro + ext + Math.max(0.9, Math.min(1.2, 0.15 * ro)), ro + ext + Math.max(1.3, 0.2 * ro), 5) : -1;
  // ink there: under 45 % of the way from the ring's level to the paper's (a neighbouring letter's ink is; a coloured
  // robot body, a grey margin, or a floor the blur of a narrow margin runs into is not)
  // (a ring split off what it merged with, candidate.ts: ink darker than the split, not the floor or body it lies on)
  if (mg >= 0 && (dirtyBelow >= 0 ? rayLastMin < dirtyBelow : rayLastMin - ring < 0.45 * (Math.max(paper, disc) - ring))) aDirty++;
  if (checkNear) store<u8>(INK_NEAR + <usize>k, <u8>(inkNear(cx, cy, dx, dy, ro, ring, Math.max(paper, disc)) ? 1 : 0));
  if (paper >= 250 || disc >= 250 || ring <= 3) aClipped++;
  if (ring <= 3) aCrushed++;
  const hw = 2.0 + 0.1 * w;
  if (second) mfWindows(k, Math.max(ri + 0.5 * w, ro - hw), ro + Math.min(hw, po), Math.max(ri * 0.3, ri - hw), Math.min(ri + hw, ri + 0.5 * w));
  // outer edge
  if (paper >= 0) {
    if (disc > paper) paper = Math.min(disc, paper + 0.25 * (paper - ring));
    if (second) mfPaper(k, paper);
    if (paper - ring >= minC && profile(cx, cy, dx, dy, Math.max(ri + 0.5 * w, ro - hw), ro + Math.min(hw, po))) {
      if (profCross(0.5 * (ring + paper), true, ro)) {
        const r50 = crossR;
        ssf(S_EX, k, cx + dx * r50);
        ssf(S_EY, k, cy + dy * r50);
        ssf(S_EV, k, 1);
        if (second) mfOuter(k, r50, 0.5 * (ring + paper));
        aOut++;
        if (doSig) aSigN = edgeWidth(ring, paper, true, r50, aSigN);
        if (!second) noteSlope(k, edgeSlope(cx, cy, dx, dy, r50));
      }
    }
  }
  // inner edge (stored in S_ES as radius; coordinates recomputed below)
  if (disc >= 0 && disc - ring >= minC && profile(cx, cy, dx, dy, Math.max(ri * 0.3, ri - hw), Math.min(ri + hw, ri + 0.5 * w))) {
    if (profCross(0.5 * (ring + disc), false, ri)) {
      const r50 = crossR;
      ssf(S_ES, k, r50);
      if (second) mfInner(k, r50, 0.5 * (ring + disc));
      aIn++;
      if (doSig) aSigN = edgeWidth(disc, ring, false, r50, aSigN);
      if (!second) noteSlope(k, -edgeSlope(cx, cy, dx, dy, r50));
    }
  }
}

/** Slope of the luma along the ray across r (grey / px, over r - 1 .. r + 1); 0 where a sample leaves the frame. */
@inline function edgeSlope(cx: f64, cy: f64, dx: f64, dy: f64, r: f64): f64 {
  const a = sample(cx + dx * (r - 1), cy + dy * (r - 1)), b = sample(cx + dx * (r + 1), cy + dy * (r + 1));
  return a < 0 || b < 0 ? 0 : 0.5 * (b - a);
}

/**
 * Casts rays from the coarse centre (castRay) and fits both ellipses; then corrects both for blur. When the edge
 * widths show a directional (motion) blur, casts them again with the levels that blur leaves true (motion.ts).
 * Returns a rejection code (0 = ok).
 */
export function refineRing(cx: f64, cy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64): i32 {
  const n = <i32>par(trackMode ? P_TRACK_RAYS : P_RAYS);
  ensureRays(n);
  const minC = par(P_MIN_CONTRAST) * 0.5;
  // ink near the ring matters only to the small-ring allowance of the ratio test (r_in under 4 px)
  const checkNear = Math.sqrt(ia * ib) < 4.5;
  const oc = Math.cos(oang), os = Math.sin(oang), ic = Math.cos(iang), is = Math.sin(iang);
  // edge widths for the blur estimate: 16+ rays are plenty for its median (every other ray from 32 rays on)
  const sigMask = n >= 32 ? 1 : 0;
  aOut = 0; aIn = 0; aLvN = 0; aSigN = 0; aDirty = 0; aClipped = 0; aCrushed = 0;
  aRingSum = 0; aDiscSum = 0;
  clearMotion();
  for (let k = 0; k < n; k++) castRay(k, cx, cy, oa, ob, oc, os, icx, icy, ia, ib, ic, is, minC, checkNear, (k & sigMask) == 0, false);
  estimateMotion(n, cx, cy, aClipped * 3 > n ? (aCrushed * 2 > aClipped ? -1 : 1) : 0);
  if (mLen > frameMotion) frameMotion = mLen;
  if (mLen < minMotion) return 20;
  if (mLen > 0) {
    const sigN = aSigN;
    aOut = 0; aIn = 0; aLvN = 0; aDirty = 0; aClipped = 0; aCrushed = 0;
    aRingSum = 0; aDiscSum = 0;
    for (let k = 0; k < n; k++) castRay(k, cx, cy, oa, ob, oc, os, icx, icy, ia, ib, ic, is, minC, checkNear, false, true);
    aSigN = sigN;
  }
  const nOut = aOut, dirty = aDirty;
  let crowded = false;
  // Ink on part of the surround is a letter's neighbours (text around an "o"); ink on nearly all of it is a printed
  // guide circle or a ring cut out to its edge on a dark body, which a marker may have.
  if (nOut >= (n >> 1) && <f64>dirty > par(P_MAX_DIRTY) * <f64>n && <f64>dirty < 0.75 * <f64>n) return 24;
  // crowded: ink on two roughly opposite sides (within 45 degrees of opposite), as the letters left and right of an "o"
  // have; a board's edge or a robot's body on one side is not
  if (checkNear) crowded = inkOnOppositeSides(n);
  rCrowded = crowded;
  rInkCrushed = aCrushed * 3 > n;
  return fitBoth(n, nOut, aIn, aLvN, aRingSum, aDiscSum, aClipped, aSigN, cx, cy, 1);
}

/** Ink on the ray (from (ox, oy) along (dx, dy)) within a radius beyond its outer edge at ro: darker than half-way from the ring's level to the light one. */
@inline function inkNear(ox: f64, oy: f64, dx: f64, dy: f64, ro: f64, ring: f64, light: f64): bool {
  return rayMin(ox, oy, dx, dy, ro + Math.max(1.5, 0.25 * ro), ro + Math.max(3.0, 1.0 * ro), 8) >= 0 && rsMin - ring < 0.5 * (light - ring);
}

/** Whether INK_NEAR (one flag per ray of n) has ink on two rays within 45 degrees of opposite. */
function inkOnOppositeSides(n: i32): bool {
  const span = n >> 3;
  for (let k = 0; k < n; k++) {
    if (load<u8>(INK_NEAR + <usize>k) == 0) continue;
    for (let j = -span; j <= span; j++) {
      let q = k + (n >> 1) + j;
      q = q >= n ? q - n : q < 0 ? q + n : q;
      if (load<u8>(INK_NEAR + <usize>q) != 0) return true;
    }
  }
  return false;
}

/**
 * Ink within a radius of the refined outer edge (rO_) on two roughly opposite sides, judged on the rays of the last
 * refineRing against its mean ring and disc levels: what refineRing's crowded test sees, for rings of any size, asked
 * only where a test needs it.
 */
export function crowdedAroundRefined(): bool {
  const n = raysN;
  const ring = rRingLevel, light = rDiscLevel;
  const oc = Math.cos(rO_ang), os = Math.sin(rO_ang);
  for (let k = 0; k < n; k++) {
    const dx = sf(S_COS, k), dy = sf(S_SIN, k);
    const ro = rayEllipseCS(rO_cx, rO_cy, dx, dy, rO_cx, rO_cy, rO_a, rO_b, oc, os);
    store<u8>(INK_NEAR + <usize>k, <u8>(ro > 0 && inkNear(rO_cx, rO_cy, dx, dy, ro, ring, light) ? 1 : 0));
  }
  return inkOnOppositeSides(n);
}

/** The last fitEllipse as the outer edge's ellipse (rO_), its inliers as a fraction of n rays. */
@inline function takeOuterFit(n: i32): void {
  rO_cx = eCx;
  rO_cy = eCy;
  rO_a = eA;
  rO_b = eB;
  rO_ang = eAng;
  rO_rms = eRms;
  rO_inl = <f64>eInl / <f64>n;
}

/** The last fitEllipse as the inner edge's ellipse (rI_), its inliers as a fraction of n rays. */
@inline function takeInnerFit(n: i32): void {
  rI_cx = eCx;
  rI_cy = eCy;
  rI_a = eA;
  rI_b = eB;
  rI_ang = eAng;
  rI_rms = eRms;
  rI_inl = <f64>eInl / <f64>n;
}

/** Shared end of refineRing / refineFast: fits the outer and inner edge points, corrects both for blur. */
function fitBoth(n: i32, nOut: i32, nIn: i32, lvN: i32, ringSum: f64, discSum: f64, clipped: i32, sigN: i32, cx: f64, cy: f64, innerStride: i32): i32 {
  rRingLevel = lvN > 0 ? ringSum / <f64>lvN : 0;
  rDiscLevel = lvN > 0 ? discSum / <f64>lvN : 0;
  if (nOut < (n >> 1)) return 20;
  rClipped = clipped * 3 > n;
  if (!fitEllipse(n, 0.3)) return 21;
  takeOuterFit(n);
  const nInner = n / innerStride;
  if (nIn < (nInner >> 1)) return 22;
  for (let k = 0; k < n; k++) {
    const r = sf(S_ES, k);
    ssf(S_EV, k, r > 0 ? 1.0 : 0.0);
    ssf(S_EX, k, cx + sf(S_COS, k) * r);
    ssf(S_EY, k, cy + sf(S_SIN, k) * r);
  }
  if (!fitEllipse(n, 0.3)) return 23;
  takeInnerFit(nInner);
  // directional blur: move both edges' points by what the blurred ring's model says the blur moved them, and fit
  // again, a few rounds over (motionfit.ts)
  if (mLen > 0) {
    // (the inner edge's points along the motion lie where a disc as long as the blur would put them: its fit starts
    // from the outer ellipse's shape at its own size and centre, where the model's disc level is the paper's white)
    const sc = Math.sqrt((rI_a * rI_b) / (rO_a * rO_b));
    rI_a = rO_a * sc;
    rI_b = rO_b * sc;
    rI_ang = rO_ang;
    for (let it = 0; it < MODEL_ROUNDS; it++) {
      const pa = rI_a, pb = rI_b, pcx = rI_cx, pcy = rI_cy;
      mfSetEllipses(rO_cx, rO_cy, rO_a, rO_b, rO_ang, rI_cx, rI_cy, rI_a, rI_b, rI_ang);
      mfPoints(n, cx, cy, true);
      const expO = mfExpected;
      if (!fitEllipse(n, 0.3)) return 21;
      takeOuterFit(max(expO, n >> 1));
      mfSetEllipses(rO_cx, rO_cy, rO_a, rO_b, rO_ang, rI_cx, rI_cy, rI_a, rI_b, rI_ang);
      mfPoints(n, cx, cy, false);
      const expI = mfExpected;
      if (!fitEllipse(n, 0.3)) return 23;
      // (inliers of the rays on which the model has a crossing within the profile: a blur longer than the disc leaves
      // none along the motion; each ray's inner edge counts here, not every other one)
      takeInnerFit(max(expI, n >> 1));
      // (converged: the inner ellipse, the slower of the two, moved under 0.02 px in its last round)
      if (it > 0 && Math.max(Math.max(Math.abs(rI_a - pa), Math.abs(rI_b - pb)), Math.max(Math.abs(rI_cx - pcx), Math.abs(rI_cy - pcy))) < 0.02) break;
    }
  }
  rawSim = innerRoundness(rO_a, rO_b, rO_ang, rI_a, rI_b, rI_ang);
  rawInnerRounder = rI_b * rO_a > rO_b * rI_a;
  // blur: the 50% level set of a blurred convex edge moves inward by sigma^2 * curvature / 2
  eSigma = 0;
  if (sigN >= 8) {
    for (let k = 0; k < sigN; k++) ssf(S_TMP, k, sf(S_ES2, k));
    eSigma = medianTmp(sigN) / 1.6832;
    // (with a directional blur, the fits above kept only the points it did not move: what is left is the isotropic part)
    const sg = mLen > 0 ? mSigma0 : eSigma;
    const k0 = par(P_BLUR_CORR);
    if (k0 >= 0) {
      const s2 = Math.max(0.0, sg * sg - k0);
      const oa2 = rO_a, ob2 = rO_b;
      rO_a = oa2 + 0.5 * s2 * oa2 / (ob2 * ob2);
      rO_b = ob2 + 0.5 * s2 * ob2 / (oa2 * oa2);
      const ia2 = rI_a, ib2 = rI_b;
      rI_a = ia2 + 0.5 * s2 * ia2 / (ib2 * ib2);
      rI_b = ib2 + 0.5 * s2 * ib2 / (ia2 * ia2);
    }
  }
  return 0;
}

/**
 * Rays for a tracked ring: trackEdgeRays, or two thirds of them (at least 16) on rings of 40 px mean radius and more.
 * The radius, hence the distance, is known to about σ/(r·√n): two thirds of the rays on a ring of 40 px are as precise
 * as all of them on one of 33 px, and the big rings of a crowded frame cost a third less.
 */
const FAST_BIG_RING_PX: f64 = 40;
@inline function fastRays(oa: f64, ob: f64): i32 {
  const n = <i32>par(P_TRACK_RAYS);
  if (oa * ob < FAST_BIG_RING_PX * FAST_BIG_RING_PX) return n;
  return max(min(n, 16), (n * 2) / 3);
}

/**
 * Tracked refinement (refineRing's cheap twin, for trackFast): the previous frame's ellipses are within
 * a pixel or two, so each ray samples only one short profile across each edge, 1 px apart, and takes the
 * ring, paper and disc levels from the profile's own ends (no separate level samples, no margin test:
 * the target passed every cold test when it was first found). Same outputs and codes as refineRing.
 */
export function refineFast(cx: f64, cy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64): i32 {
  const n = fastRays(oa, ob);
  ensureRays(n);
  const minC = par(P_MIN_CONTRAST) * 0.5;
  let nOut = 0, nIn = 0, lvN = 0, sigN = 0, clipped = 0;
  let ringSum: f64 = 0, discSum: f64 = 0;
  const oc = Math.cos(oang), os = Math.sin(oang), ic = Math.cos(iang), is = Math.sin(iang);
  const maxMiss = n - (n >> 1);
  // rays in a spread order (every ray once; the fit reads them by index, so the result does not depend on it)
  let k = 0;
  for (let j = 0; j < n; j++, k += rayStride) {
    if (k >= n) k -= n;
    // A miss is cheap: stop once too few rays are left for fitBoth's half-the-rays outer edge test (code 20),
    // or when at most 2 of the first 8 rays, which point all around, found an outer edge (a target within the
    // accepted prediction error shows about half of them even when the profiles miss it on one side).
    if (j - nOut > maxMiss || (j == 8 && nOut <= 2)) return 20;
    const dx = sf(S_COS, k);
    const dy = sf(S_SIN, k);
    ssf(S_EV, k, 0);
    ssf(S_ES, k, 0);
    const ro = rayEllipseCS(cx, cy, dx, dy, cx, cy, oa, ob, oc, os);
    const ri = rayEllipseCS(cx, cy, dx, dy, icx, icy, ia, ib, ic, is);
    if (ro <= 0 || ri <= 0 || ro - ri < 1.0) continue;
    const w = ro - ri;
    const hw = Math.min(2.0 + 0.06 * w, 0.5 * w);
    // outer edge: ring at the start of the profile, paper at its end
    let ringO: f64 = -1, paper: f64 = -1;
    if (profileQ(cx, cy, dx, dy, ro - hw, ro + hw + 1, false)) {
      const lo = pqLo, hi = pqHi;
      ringO = <f64>lo * (1.0 / 65536.0);
      paper = <f64>hi * (1.0 / 65536.0);
      if (paper - ringO >= minC && crossQ((lo + hi) >> 1, ro)) {
        const r50 = crossR;
        ssf(S_EX, k, cx + dx * r50);
        ssf(S_EY, k, cy + dy * r50);
        ssf(S_EV, k, 1);
        nOut++;
        if ((k & 3) == 0) sigN = edgeWidthQ(lo, hi, r50, sigN);
      }
    }
    // inner edge, on every other ray (it checks the ratio and resolves the pose ambiguity; the outer edge gives the pose);
    // sampled negated, so the falling disc-to-ring edge is a rising one: lo = -disc, hi = -ring
    if ((k & 1) == 0 && profileQ(cx, cy, dx, dy, ri - hw - 1, ri + hw, true)) {
      const lo = pqLo, hi = pqHi;
      const disc = -<f64>lo * (1.0 / 65536.0), ringI = -<f64>hi * (1.0 / 65536.0);
      if (ringO >= 0) {
        ringSum += 0.5 * (ringO + ringI);
        discSum += disc;
        lvN++;
        if (paper >= 250 || disc >= 250 || ringI <= 3) clipped++;
      }
      if (disc - ringI >= minC && crossQ((lo + hi) >> 1, ri)) {
        const r50 = crossR;
        ssf(S_ES, k, r50);
        nIn++;
        if ((k & 3) == 0) sigN = edgeWidthQ(lo, hi, r50, sigN);
      }
    }
  }
  setFitIterations(2, 1);
  rCrowded = false;
  rInkCrushed = true;
  clearMotion();
  const code = fitBoth(n, nOut, nIn, lvN, ringSum, discSum, clipped, sigN, cx, cy, 2);
  setFitIterations(4, 3);
  return code;
}
