// Candidate tests: a dark segment from a seed, its white disc, the coarse tests on both (size, box, centre,
// enclosure, area ratio, contrast, circularity, concentricity), refinement, then the refined tests
// (inliers, RMS, diameter ratio, blur, concentricity, roundness, score) and the target record; the darker retry of a
// merged segment (and noting it for holes.ts).

import {
  P_CIRC_TOL, P_CONC_TOL, P_MAX_OUTER, P_MAX_RMS, P_MIN_CONTRAST, P_MIN_INLIERS, P_MIN_OUTER, P_MIN_ROUND, P_MIN_SCORE,
  P_RATIO, P_RATIO_TOL, PROBE_ACCEPTED, R_AREA_RATIO, R_BBOX_X0, R_BBOX_X1, R_BBOX_Y0, R_BBOX_Y1, R_BLUR_SIGMA,
  R_COARSE_CX, R_COARSE_CY, R_DISC_BRIGHTNESS, R_INNER_A, R_INNER_ANGLE, R_INNER_B, R_INNER_CX, R_INNER_CY,
  R_INNER_INLIERS, R_INNER_PIXELS, R_INNER_RMS, R_LABEL, R_OUTER_A, R_OUTER_ANGLE, R_OUTER_B, R_OUTER_CX, R_OUTER_CY,
  R_OUTER_INLIERS, R_OUTER_PIXELS, R_OUTER_RMS, R_RING_BRIGHTNESS, R_ROUNDNESS, R_ROUNDNESS_CORRECTED, R_SCORE,
  R_THRESHOLD, ST_ACCEPT, ST_CAND, ST_FILLED, ST_REFINED, ST_REJ0, ST_SEEDS,
} from '../src/layout';
import { H, LABEL_LEVELS, W, lab, labelBase, par, pix, raiseLabelLevel, recordAdded, recordAt, resCap, resCount, stAdd, stAt, takeLabel } from './memory';
import { effThr } from './threshold';
import { capMapThreshold, fHoles, fillCap, fLeak, fSI, fSx, fSxx, fSxy, fSy, fSyy, fX0, fX1, fY0, fY1, fill, fillUseMap } from './fill';
import { darkSplit, holeSeeds, rowSeedArea, rowSeeds, splitDarkPixels } from './split';
import { noteMerged } from './discs';
import { innerRoundness, mA, mAng, mB, mCx, mCy, momentsEllipse } from './ellipse';
import { raysN } from './rays';
import { edgeNoisePx, mLen, mSigma0 } from './motion';
import {
  crowdedAroundRefined, eSigma, rClipped, rCrowded, rInkCrushed, rawInnerRounder, refineRing, setDirtyBelow, rawSim, rI_a, rI_ang, rI_b, rI_cx, rI_cy, rI_inl, rI_rms, rO_a, rO_ang, rO_b,
  rO_cx, rO_cy, rO_inl, rO_rms,
} from './refine';
import { probeBeforeFill, probeN, probeOffer, probeSegment } from './probes';

// the window the fills of a search are confined to (the frame for the full scan)
export let confX0: i32 = 0;
export let confY0: i32 = 0;
export let confX1: i32 = 0;
export let confY1: i32 = 0;

/** Confines the next searches' fills to [x0, x1] x [y0, y1] (inside the frame). */
@inline export function confine(x0: i32, y0: i32, x1: i32, y1: i32): void {
  confX0 = x0;
  confY0 = y0;
  confX1 = x1;
  confY1 = y1;
}

/** Code of the last rejection (-1: none since the last tryRing began). */
let lastRej: i32 = -1;

@inline function rejectIf(count: bool, code: i32): bool {
  if (count) stAdd(ST_REJ0 + code, 1);
  lastRej = code;
  return false;
}

@inline export function reject(code: i32): bool {
  stAdd(ST_REJ0 + code, 1);
  lastRej = code;
  return false;
}

/** Fills the dark segment at (sx, sy) with threshold thr and, if it is a roundel, appends a record. */
export function tryRing(sx: i32, sy: i32, thr: i32): bool {
  lastRej = -1;
  const ok = tryRingSegment(sx, sy, thr, retryLevel > 0 ? retryDiscThr : thr);
  if (probeN > 0) probeOffer(ok ? PROBE_ACCEPTED : lastRej);
  if (ok || !fillUseMap || !mergedRejection(lastRej)) return ok;
  const x0 = segX0, y0 = segY0, x1 = segX1, y1 = segY1, holes = segHoles, n = segN, code = lastRej;
  if (retryDarker(thr)) return true;
  // (its holes may be a motion-blurred ring's disc: tried when the full scan ends, holes.ts)
  if (retryLevel == 0 && (code == 1 || code == 3) && holes > 0) noteMerged(x0, y0, x1, y1, thr, n);
  return false;
}

// the dark segment tryRingSegment filled last: pixel count, intensity sum, box (what a retry splits)
let segN: i32 = 0;
let segSI: i64 = 0;
let segHoles: i32 = 0;
let segX0: i32 = 0, segY0: i32 = 0, segX1: i32 = 0, segY1: i32 = 0;
/** Darker retries under way (0: the scan's own fills; at most LABEL_LEVELS - 1). */
let retryLevel: i32 = 0;
/** During retries: the threshold of the scan's segment they split (their discs are classified as the scan's fills were). */
let retryDiscThr: i32 = 0;
/** The first retry's split (restored as the margin test's ink level when a second one ends). */
let retryOuterT: i32 = 0;
/** During retries: the most pixels a retry's dark fill takes (the split's core, with room for the sampling's error). */
let retryMaxPixels: i32 = 0;
/**
 * During retries: the most pixels the next seed's dark fill takes, from the ink area its chords predict (split.ts:
 * chordArea; a ring read 0.95-1.2 of it in the rendered cut-out cases): SEED_AREA_SLACK times that and 64 pixels. A
 * fill beyond it is not that ring alone (a floor's patch, a ring merged with more of the floor), and stops.
 */
let seedMaxPixels: i32 = 0x7fffffff;
const SEED_AREA_SLACK: f64 = 1.6;

/**
 * Whether a segment ended by this rejection may be a ring merged with its surroundings: too large, box, centre not
 * white, disc not enclosed, coarse ratio, circularity, concentricity, or (clutter on one side pulling the coarse
 * ellipse) too few rays or too rough an outer edge in refinement.
 */
@inline function mergedRejection(code: i32): bool {
  return (code >= 1 && code <= 5) || (code >= 7 && code <= 13);
}

/**
 * A ring cut out to its edge on a grey robot body, laid on a floor or touching dark clutter joins, at a threshold
 * set between the ink and the white disc, one dark segment with what it touches, and that segment fails the coarse
 * tests. When the segment splits into a dark core and the rest (split.ts: darkSplit), every pixel of it darker than
 * the split on the scan's seed rows seeds a ring at that one threshold, the segment's own label taken as free and
 * the fills labelled one level up (memory.ts: a pixel is filled at most once per level and frame, so a frame costs
 * at most one more fill of its darkest pixels per level); a core that fails the same way (a ring and dark clutter
 * merged at the first split) is split once more. Full scans only (the map classifies the first fill).
 */
function retryDarker(thr: i32): bool {
  // a ring's white disc is a hole in any segment that holds the ring
  if (retryLevel >= LABEL_LEVELS - 1 || segHoles == 0 || <f64>segN < 2 * par(P_MIN_OUTER)) return false;
  const x0 = segX0, y0 = segY0, x1 = segX1, y1 = segY1;
  // a segment that ended before its disc fill (too large, box, centre) left its rings' discs unfilled: seeds need an
  // unfilled disc (a marker found, a segment tested on its own, has its disc filled); after a disc fill, any disc
  const discFree = lastRej <= 3;
  const label = labelBase;
  const t = darkSplit(x0, y0, x1, y1, thr, fillCap, label, <i32>par(P_MIN_CONTRAST) >> 1, <f64>segSI / <f64>segN, retryLevel == 0 ? <i32>par(P_MIN_CONTRAST) >> 1 : 0);
  if (t < 0 || splitDarkPixels < par(P_MIN_OUTER)) return false;
  const cap = fillCap;
  if (retryLevel == 0) retryDiscThr = thr;
  const maxPixels = retryMaxPixels;
  if (retryLevel == 0) retryOuterT = t;
  retryMaxPixels = min(segN, <i32>(2 * splitDarkPixels) + 1024);
  // the retry's fills take only pixels the split segment's fill took (dark at its block's threshold, or at the seed's
  // in flat blocks) and darker than t
  capMapThreshold(t);
  const tf = min(t, thr);
  raiseLabelLevel(1);
  retryLevel++;
  setDirtyBelow(<f64>t);
  let found = false;
  // the retry's fills (dark, discs, and the splits of their cores) take the split's core at most once each: more
  // means they ran into other segments of the scan (a floor's patches, each a segment, touching): the split ends
  const filled0 = stAt(ST_FILLED), budget = 2 * retryMaxPixels;
  for (let y = (y0 + 3) & ~3; y <= y1 && resCount < resCap && stAt(ST_FILLED) - filled0 <= budget; y += 4) {
    const row = y * W;
    const n = holeSeeds(y, x0, y0, x1, y1, t, label, retryDiscThr, discFree);
    for (let k = 0; k < n; k++) {
      const x = load<i32>(rowSeeds + (<usize>k << 2));
      // (dark at both: a disc pixel of the scan's fills, light at its block's threshold, is no seed)
      if (lab(row + x) >= labelBase || pix(row + x) >= min(effThr(x, y, tf), t)) continue;
      seedMaxPixels = <i32>Math.min(<f64>0x7fffffff, SEED_AREA_SLACK * <f64>load<i32>(rowSeedArea + (<usize>k << 2)) + 64);
      if (tryRing(x, y, tf)) found = true;
      if (resCount >= resCap || stAt(ST_FILLED) - filled0 > budget) break;
    }
  }
  retryLevel--;
  setDirtyBelow(retryLevel > 0 ? <f64>retryOuterT : -1);
  raiseLabelLevel(-1);
  capMapThreshold(cap);
  retryMaxPixels = maxPixels;
  return found;
}

/** tryRing on one segment: the dark fill at thr, its disc classified with discThr (the scan's threshold in a retry). */
function tryRingSegment(sx: i32, sy: i32, thr: i32, discThr: i32): bool {
  stAdd(ST_SEEDS, 1);
  const ringLabel = takeLabel();
  probeBeforeFill();
  // (a retry's fill stops beyond what can be the split segment's core: it ran into another segment of the scan)
  const nR = fill(sx, sy, thr, true, ringLabel, sx, sy, confX0, confY0, confX1, confY1, retryLevel > 0, retryLevel > 0 ? min(retryMaxPixels, seedMaxPixels) : 0x7fffffff);
  probeSegment(sx, sy, nR);
  segN = nR;
  segSI = fSI;
  segHoles = fHoles;
  segX0 = fX0;
  segY0 = fY0;
  segX1 = fX1;
  segY1 = fY1;
  if (retryLevel > 0 && fLeak) return reject(1);
  if (<f64>nR < par(P_MIN_OUTER)) return reject(0);
  if (<f64>nR > par(P_MAX_OUTER)) return reject(1);
  const bx0 = fX0, by0 = fY0, bx1 = fX1, by1 = fY1;
  // a segment cut by a tracking window (not the frame) is left to the full scan
  if ((bx0 == confX0 && confX0 > 0) || (by0 == confY0 && confY0 > 0) || (bx1 == confX1 && confX1 < W - 1) || (by1 == confY1 && confY1 < H - 1)) {
    return reject(19);
  }
  const bw = bx1 - bx0 + 1;
  const bh = by1 - by0 + 1;
  if (bw < 5 || bh < 5) return reject(2);
  if (<f64>min(bw, bh) < par(P_MIN_ROUND) * <f64>max(bw, bh)) return reject(2);
  const rSx = fSx, rSy = fSy, rSxx = fSxx, rSyy = fSyy, rSxy = fSxy, rSI = fSI;
  // the ring's centroid should lie in the white disc
  const rcx = <f64>sx + <f64>rSx / <f64>nR;
  const rcy = <f64>sy + <f64>rSy / <f64>nR;
  const ix = <i32>Math.round(rcx);
  const iy = <i32>Math.round(rcy);
  if (ix <= bx0 || ix >= bx1 || iy <= by0 || iy >= by1) return reject(3);
  const ci = iy * W + ix;
  if (lab(ci) >= labelBase || pix(ci) < (fillUseMap ? effThr(ix, iy, discThr) : discThr)) return reject(3);
  stAdd(ST_CAND, 1);
  const discLabel = takeLabel();
  const cap = fillCap;
  capMapThreshold(255);
  const nD = fill(ix, iy, discThr, false, discLabel, sx, sy, bx0, by0, bx1, by1, true, nR);
  capMapThreshold(cap);
  if (fLeak) return reject(4);
  const dSx = fSx, dSy = fSy, dSxx = fSxx, dSyy = fSyy, dSxy = fSxy, dSI = fSI;
  const nT = nR + nD;
  const expect = par(P_RATIO);
  // coarse diameter ratio from the pixel counts at the segment's threshold: off by up to ~0.7 px of radius on a small
  // disc, and moved by blur and the threshold, so only a gross mismatch is rejected here (the refined test decides)
  // (thicker: 2 x the refined test's 0.7 x ratioTolerance; thinner: 2 x ratioTolerance)
  const coarse = 0.5 * Math.log(<f64>nD / (<f64>nT * expect));
  if ((coarse > 0 ? coarse / 0.7 : -coarse) > 2 * par(P_RATIO_TOL) + 0.5 / Math.sqrt(<f64>nD)) return reject(5);
  const ringB = <f64>rSI / <f64>nR;
  const discB = <f64>dSI / <f64>nD;
  if (discB - ringB < par(P_MIN_CONTRAST)) return reject(6);
  // combined (outer) moments
  momentsEllipse(<f64>nT, <f64>(rSx + dSx), <f64>(rSy + dSy), <f64>(rSxx + dSxx), <f64>(rSyy + dSyy), <f64>(rSxy + dSxy), <f64>sx, <f64>sy);
  const ocx = mCx, ocy = mCy, oa = mA, ob = mB, oang = mAng;
  if (!(ob > 1)) return reject(7);
  const circ = <f64>nT / (Math.PI * oa * ob);
  const ctol = par(P_CIRC_TOL);
  if (Math.abs(circ - 1) > ctol) return reject(7);
  momentsEllipse(<f64>nD, <f64>dSx, <f64>dSy, <f64>dSxx, <f64>dSyy, <f64>dSxy, <f64>sx, <f64>sy);
  const icx = mCx, icy = mCy;
  let ia = mA, ib = mB;
  const iang = mAng;
  if (nD < 12) {
    // tiny disc: moments are coarse, take the expected size
    const sc = Math.sqrt(expect);
    ia = oa * sc;
    ib = ob * sc;
  }
  if (!(ib > 0.5)) return reject(8);
  const circI = <f64>nD / (Math.PI * ia * ib);
  if (nD >= 12 && Math.abs(circI - 1) > 2 * ctol + 6 / Math.sqrt(<f64>nD)) return reject(8);
  const conc = Math.sqrt((icx - ocx) * (icx - ocx) + (icy - ocy) * (icy - ocy));
  if (conc > par(P_CONC_TOL) * oa + 1.0) return reject(9);
  if (isDuplicate(ocx, ocy, oa)) return reject(25);
  stAdd(ST_REFINED, 1);
  const code = refineRing(ocx, ocy, oa, ob, oang, icx, icy, ia, ib, iang);
  if (code != 0) return reject(code);
  if (Math.abs(circ - 1) > ctol) return reject(7);
  return acceptRefined(<f64>nR, <f64>nD, ringB, discB, thr, bx0, by0, bx1, by1, ocx, ocy, ringLabel, true);
}

/** Whether a record of this frame already has (about) this centre and size (a tracked target found without fills). */
export function isDuplicate(cx: f64, cy: f64, a: f64): bool {
  for (let r = 0; r < resCount; r++) {
    const p = recordAt(r);
    const dx = load<f64>(p, R_OUTER_CX << 3) - cx, dy = load<f64>(p, R_OUTER_CY << 3) - cy;
    const ra = load<f64>(p, R_OUTER_A << 3) / a;
    if (dx * dx + dy * dy < (0.2 * a + 1) * (0.2 * a + 1) && ra > 0.7 && ra < 1.4) return true;
  }
  return false;
}

/**
 * How far from concentric circles (1 - innerRoundness) a ring whose inner edge reads rounder than its outer one may be,
 * when no ink stands on two opposite sides of it: a print bent over a robot's round top. A bend of angle t at the outer
 * edge squeezes the outer circle across the bend by sin(t)/t and the inner one much less, so the inner edge mapped into
 * the outer's unit-circle frame has roundness (sin(t)/t) / (sin(kt)/(kt)); a sheet wrapped over a quarter of a cylinder
 * (t = pi/2 x 122/159 = 1.21 at the outer edge, k = 0.41) reads 0.81, a real robot's marker 0.82. Bold letters read so
 * too, but they are taller than wide with thick stems, which makes their inner edge less round than the outer, and a
 * wide one in a word has its neighbours on both sides (crowdedAroundRefined). An inner edge less round than the outer
 * one keeps the strict test.
 */
const BENT_PRINT_SIM: f64 = 0.19;

/** How much thinner than expected (log of the diameter ratio) a ring may read, beyond the fit's noise: ink spread on a resolved ring, little more than the blur correction's residual on a small one. */
function thinnerAllowance(ri: f64, bl: f64): f64 {
  // (a clipped paper moves the edges into the ink, the other way: only ink crushed to black widens the ring)
  const base = par(P_RATIO_TOL) * (rClipped && rInkCrushed ? 1.5 : 1);
  return (ri >= 4 ? base : 0.1 * base) + 0.3 * bl * bl;
}

/**
 * How much thicker than expected a ring may read, beyond the fit's noise: a clipped ring as much as thinner (bloom), a
 * resolved one 0.7 of that, a small one a quarter of it plus half its blur over r_in. A small ring that blur has left
 * barely darker than its disc (under 0.7 of the disc's brightness) is a thin ring or a stroke seen through the blur,
 * not a print whose dark core survives it: it gets no blur allowance; nor does one with ink within its radius on two
 * opposite sides, as a letter in a word has (a small blurred "o" reads like a marker).
 */
function thickerAllowance(ri: f64, bl: f64, ringB: f64, discB: f64): f64 {
  const base = par(P_RATIO_TOL);
  // Clipped paper (over-exposure, gain, bloom) moves both edges into the ink: the level half-way between ink and the
  // clipped paper lies below the unclipped step's middle, by up to 1.15 sigma when the paper is clipped at a quarter
  // of its level (the normal quantile of 1/8). On a resolved ring that shift, over r_in and r_out (r_out ~ r_in / sqrt
  // of the expected area ratio), comes on top of the print's own allowance; never more than 1.5 x base, as on small rings.
  if (rClipped) return ri >= 4 ? Math.min(1.5 * base, 0.7 * base + 1.2 * bl * (1 + Math.sqrt(par(P_RATIO)))) : 1.5 * base;
  if (ri >= 4) return 0.7 * base;
  if (rCrowded) return 0;
  const core = Math.min(1.0, Math.max(0.0, ((discB - ringB) / Math.max(1.0, discB) - 0.4) / 0.3));
  return 0.25 * base + 0.5 * Math.min(bl, 0.4) * core;
}

/** Refined tests on the rO_/rI_ ellipses; appends the record when they pass. countRej: record rejections in the stats. */
export function acceptRefined(nR: f64, nD: f64, ringB: f64, discB: f64, thr: i32, bx0: i32, by0: i32, bx1: i32, by1: i32,
  ocx: f64, ocy: f64, ringLabel: i32, countRej: bool): bool {
  const expect = par(P_RATIO);
  // refined checks
  const minInl = par(P_MIN_INLIERS);
  if (rO_inl < minInl) return rejectIf(countRej, 10);
  if (rI_inl < minInl) return rejectIf(countRej, 11);
  const ro = Math.sqrt(rO_a * rO_b);
  const ri = Math.sqrt(rI_a * rI_b);
  const maxRms = par(P_MAX_RMS);
  // (a directional blur's curvature shift is concentrated near the points where the motion is tangent to the edge,
  // where refineRing's first-order correction spreads it: the fit keeps up to about half of it, mLen^2 / (56 r))
  // (and an edge point scatters by the image's noise over the edge's slope, edgeNoisePx: under noise, low contrast and
  // blur a resolved ring's fit keeps about that much RMS, twice it with margin; not on rings of r_in under 4 px, whose
  // few pixels make both the noise estimate and the fit coarse: their own allowances are in the ratio test)
  // (computed only for a ring the plain limits would reject)
  const mo = (mLen * mLen) / 56;
  const nz = ri >= 4 && (rO_rms > maxRms * ro + 0.15 + mo / ro || rI_rms > maxRms * ri + 0.15 + mo / ri) ? 2 * edgeNoisePx() : 0;
  if (rO_rms > maxRms * ro + 0.15 + mo / ro + nz) return rejectIf(countRej, 12);
  if (rI_rms > maxRms * ri + 0.15 + mo / ri + nz) return rejectIf(countRej, 13);
  const rr = (ri * ri) / (ro * ro);
  // Diameter ratio from the sub-pixel edges (each at its ray's own mid-level), as a log error. Real prints read thinner
  // or thicker than drawn: ink spread and the tone curve make the ring look wider by up to ~15 % of the ratio (so a
  // resolved ring, r_in >= 4 px, may read that much too small), while on a small, blurred ring the disc's edge is
  // only known to about its blur: the tolerance above the expected ratio grows with sigma / r_in. Both add the fit's
  // own noise (inlier RMS over the square root of the rays that fit) and 0.1 px of radius; a small disc also keeps the
  // blur correction's residual, (sigma / r_in)^2, below the expected ratio.
  const lerr = 0.5 * Math.log(rr / expect);
  const rerr = Math.abs(lerr);
  const bl = eSigma / ri;
  const nInO = Math.max(1.0, rO_inl * <f64>raysN), nInI = Math.max(1.0, rI_inl * <f64>raysN * 0.5);
  const fitNoise = 3 * Math.sqrt((rO_rms * rO_rms) / (nInO * ro * ro) + (rI_rms * rI_rms) / (nInI * ri * ri));
  const noise = fitNoise + 0.1 / ri;
  const tolR = noise + (lerr < 0 ? thinnerAllowance(ri, bl) : thickerAllowance(ri, bl, ringB, discB));
  if (rerr > tolR) return rejectIf(countRej, 14);
  // A ring blurred by more than an eighth of its radius that is still barely darker than its disc is a blurred round
  // letter or stroke, not a print: a printed ring (0.59 of the radius wide) keeps its dark core under that blur. Every
  // such marker in the evaluation sets is at least 60 grey levels and 0.54 of the disc's brightness darker than its
  // disc; the blurred letters that passed every other test were 20-80 levels and 0.14-0.44 of it, blurred by 0.15-0.17
  // of their radius.
  // Under a directional (motion) blur the blur that greys the core across the ring is its isotropic part (the median
  // edge width reads the motion too): a print keeps its core dark across the motion.
  const ringContrast = discB - ringB;
  const coreBlur = mLen > 0 ? mSigma0 : eSigma;
  if (coreBlur > 0.12 * ro && ringContrast < 1.5 * par(P_MIN_CONTRAST)) return rejectIf(countRej, 26);
  if (coreBlur > 0.14 * ro && ringContrast < 0.4 * discB) return rejectIf(countRej, 26);
  const concR = Math.sqrt((rI_cx - rO_cx) * (rI_cx - rO_cx) + (rI_cy - rO_cy) * (rI_cy - rO_cy));
  if (concR > par(P_CONC_TOL) * rO_a + 0.5) return rejectIf(countRej, 15);
  // shapes should agree: similar axis ratio
  const eo = rO_b / rO_a;
  const ei = rI_b / rI_a;
  // the inner ellipse seen in the outer ellipse's unit-circle frame should be a circle
  const similar = innerRoundness(rO_a, rO_b, rO_ang, rI_a, rI_b, rI_ang);
  // projected concentric circles: mapped into the outer ellipse's unit-circle frame, the inner edge is
  // a circle (a bold "o" of constant stroke width is not); judged before the blur correction
  // (a directional blur changes the inner edge's roundness by up to its curvature shift over r_in, mLen^2 / (28 r_in^2),
  // which refineRing's correction removes only to first order: motion.ts; and the fits' own noise: 1 - b/a is twice
  // the amplitude of the edge's cos 2(theta) term over r, and that amplitude, fitted from the same points as the radius,
  // scatters sqrt 2 times as much as the radius does, so 2 sqrt 2 x the ratio test's 3 x RMS over r sqrt(inliers))
  const simTol = (rClipped ? 0.1 : 0.015) + 0.25 / ri + (mLen * mLen) / (28 * ri * ri) + 2 * Math.SQRT2 * fitNoise;
  if (1 - rawSim > simTol && (!rawInnerRounder || 1 - rawSim > simTol + BENT_PRINT_SIM || crowdedAroundRefined())) return rejectIf(countRej, 16);
  const sRatio = 1 - rerr / tolR;
  const sFit = Math.max(0.0, 1 - (rO_rms / (maxRms * ro + 0.15 + mo / ro + nz) + rI_rms / (maxRms * ri + 0.15 + mo / ri + nz)) * 0.5);
  const sInl = Math.min(rO_inl, rI_inl);
  const sConc = Math.max(0.0, 1 - concR / (par(P_CONC_TOL) * rO_a + 0.5));
  const score = Math.pow(Math.max(1e-6, sRatio * sFit * sInl * sConc), 0.25);
  if (score < par(P_MIN_SCORE)) return rejectIf(countRej, 17);
  if (resCount >= resCap) return rejectIf(countRej, 18);
  const p = recordAt(resCount);
  store<f64>(p, rO_cx, R_OUTER_CX << 3);
  store<f64>(p, rO_cy, R_OUTER_CY << 3);
  store<f64>(p, rO_a, R_OUTER_A << 3);
  store<f64>(p, rO_b, R_OUTER_B << 3);
  store<f64>(p, rO_ang, R_OUTER_ANGLE << 3);
  store<f64>(p, rI_cx, R_INNER_CX << 3);
  store<f64>(p, rI_cy, R_INNER_CY << 3);
  store<f64>(p, rI_a, R_INNER_A << 3);
  store<f64>(p, rI_b, R_INNER_B << 3);
  store<f64>(p, rI_ang, R_INNER_ANGLE << 3);
  store<f64>(p, nR, R_OUTER_PIXELS << 3);
  store<f64>(p, nD, R_INNER_PIXELS << 3);
  store<f64>(p, ringB, R_RING_BRIGHTNESS << 3);
  store<f64>(p, discB, R_DISC_BRIGHTNESS << 3);
  store<f64>(p, <f64>thr, R_THRESHOLD << 3);
  store<f64>(p, score, R_SCORE << 3);
  store<f64>(p, <f64>bx0, R_BBOX_X0 << 3);
  store<f64>(p, <f64>by0, R_BBOX_Y0 << 3);
  store<f64>(p, <f64>bx1, R_BBOX_X1 << 3);
  store<f64>(p, <f64>by1, R_BBOX_Y1 << 3);
  store<f64>(p, rO_inl, R_OUTER_INLIERS << 3);
  store<f64>(p, rI_inl, R_INNER_INLIERS << 3);
  store<f64>(p, rO_rms, R_OUTER_RMS << 3);
  store<f64>(p, rI_rms, R_INNER_RMS << 3);
  store<f64>(p, rr, R_AREA_RATIO << 3);
  store<f64>(p, ocx, R_COARSE_CX << 3);
  store<f64>(p, ocy, R_COARSE_CY << 3);
  store<f64>(p, <f64>ringLabel, R_LABEL << 3);
  store<f64>(p, eSigma, R_BLUR_SIGMA << 3);
  store<f64>(p, similar, R_ROUNDNESS_CORRECTED << 3);
  store<f64>(p, rawSim, R_ROUNDNESS << 3);
  recordAdded();
  stAdd(ST_ACCEPT, 1);
  return true;
}
