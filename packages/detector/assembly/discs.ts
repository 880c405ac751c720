// White discs inside a merged dark segment (method 4b): under a motion blur longer than a small ring's paper margin,
// the ring's ink runs through the greyed margin into the dark floor around its sheet along the motion, and across the
// motion the blur leaves the ring too thin to hold by itself at any threshold a lighter one merges it at: no dark
// segment is the ring alone. Its white disc is still one, enclosed by the merged segment: a hole. On the seed rows of
// the segment's box, every run of unfilled pixels that the segment's own pixels close on both sides, whose column
// through its middle the segment closes too within a chord of about the same length, is such a hole; its middle seeds
// a disc (holes.ts). The merged segments of a full scan are noted here (candidate.ts), their holes tried when it ends.

import { P_MIN_OUTER } from '../src/layout';
import { BN, BW, H, W, blkP, bp, lab, labelBase, labelP, lumaP, par, pix } from './memory';
import { effThr, structureContrast } from './threshold';
import { capMapThreshold, fill, fillCap, fLeak, fSI, fSx, fSxx, fSxy, fSy, fSyy } from './fill';
import { mA, mAng, mB, mCx, mCy, momentsEllipse } from './ellipse';
import { resetFrameMotion } from './refine';

/** Smallest merged segment (in minOuterPixels; and a 64th of the frame) whose holes are tried as discs: a ring merged with the floor around its sheet (a frame holds few segments that large, so few scans of their boxes). */
const MERGED_MIN: f64 = 32;
/** The merged segments of this full scan whose holes may be tried (box, threshold, pixels: i32 x 6 each); at most 64 are that large. */
const MAX_MERGED: i32 = 64;
export const MERGED = memory.data(MAX_MERGED * 24);
export let mergedN: i32 = 0;

/** Starts a full scan: no merged segments noted yet, no directional blur measured. */
export function beginMergedHoles(): void {
  mergedN = 0;
  resetFrameMotion();
}

/** Forgets the merged segments noted. */
@inline export function clearMerged(): void {
  mergedN = 0;
}

/** Notes a merged segment (box, the threshold it was seeded at, pixels) with holes, when it is large enough (MERGED_MIN). */
export function noteMerged(x0: i32, y0: i32, x1: i32, y1: i32, thr: i32, n: i32): void {
  if (n < max(<i32>(MERGED_MIN * par(P_MIN_OUTER)), (W * H) >> 6) || mergedN >= MAX_MERGED) return;
  const q = MERGED + <usize>(mergedN * 24);
  store<i32>(q, x0);
  store<i32>(q, y0, 4);
  store<i32>(q, x1, 8);
  store<i32>(q, y1, 12);
  store<i32>(q, thr, 16);
  store<i32>(q, n, 20);
  mergedN++;
}

/** Most seeds holeDiscSeeds returns for one row. */
const MAX_DISC_SEEDS: i32 = 64;
/** holeDiscSeeds' answer: the seeds' columns, rows and the most pixels their disc may hold (1.25 x the product of its chords; i32 triples). */
export const discSeeds = memory.data(MAX_DISC_SEEDS * 12);

/** Shortest chord (px) of a hole that may be a disc (a ring of 9 px outer radius has a disc 7.4 px across, which a seed row crosses within 2 px of its middle; a noise speck in a floor's ink is a hole of a pixel or two). */
const MIN_CHORD: i32 = 4;
/** Smallest disc (px across, the longer chord; radius, its moments) a ring merged this way may have: a ring of 7 px outer radius, the smallest whose edges show a directional blur. */
const MIN_DISC: i32 = 6;
const MIN_DISC_R: f64 = 3;
/** Where the paper around the ring is looked for, in outer radii. */
const PAPER_AT: f64 = 1.25;
/** Longest chord (px) of a disc tried: a ring of 49 px outer radius, whose margin (0.3 of it) a blur of 15 px does not cross. */
export const MAX_DISC_CHORD: i32 = 40;

/**
 * The disc seeds of row y between x0 and x1 (the merged segment's box, rows y0..y1; the segment seeded at thr): the
 * middle of every run of unlabelled light pixels (light at their block's own threshold, else thr: as the scan's disc
 * test) from MIN_CHORD to maxChord long with labelled pixels on both sides, whose column through the run's middle is
 * such a run too, from a labelled pixel above to one below, from a third to three times as long (a disc seen at up to
 * 72 degrees of tilt), its seed moved to the column chord's middle, and the ring such a disc has (at
 * (1 + 1 / sqrt(expect)) / 2 of each chord's half) labelled and dark around it, the paper beyond it (at 1.25 outer
 * radii) light in two directions at least (ringAround). An unfilled ring's dark ink, or a floor's open light area,
 * ends a run otherwise. Returns how many (in discSeeds).
 */
export function holeDiscSeeds(y: i32, x0: i32, y0: i32, x1: i32, y1: i32, thr: i32, maxChord: i32, expect: f64): i32 {
  const row = y * W;
  const full = W & ~15;
  const tRow = blkP + <usize>(2 * BN + (y >> 4) * BW);
  const lv = i8x16.splat(<i8>labelBase);
  const k = 0.5 * (1 + 1 / Math.sqrt(expect));
  const kp = PAPER_AT / Math.sqrt(expect);
  let n = 0;
  let runStart = -1; // first light pixel of the current run, -1 outside a run begun beside a labelled pixel
  let prev = 0; // class of the pixel before the chunk: 0 dark, 1 light (unlabelled), 2 labelled
  const bRow = (y >> 4) * BW;
  const minC = <u8>structureContrast;
  for (let c0 = x0 & ~15; c0 <= x1; c0 += 16) {
    // (a block whose neighbourhood holds no structure contrast holds no ring's edge: a floor's flat ink is passed there)
    if (load<u8>(bp(5, bRow + (c0 >> 4))) < minC) {
      runStart = -1;
      prev = 0;
      continue;
    }
    let m: i32, lt: i32; // labelled lanes, unlabelled light lanes
    const e = <i32>load<u8>(tRow + <usize>(c0 >> 4));
    const tl = e != 0 ? e : thr;
    if (c0 + 16 <= full) {
      m = i8x16.bitmask(i8x16.ge_u(v128.load(labelP + <usize>(row + c0)), lv));
      if (runStart < 0 && m == 0xffff) {
        prev = 2;
        continue;
      }
      lt = i8x16.bitmask(i8x16.ge_u(v128.load(lumaP + <usize>(row + c0)), i8x16.splat(<i8>tl))) & ~m;
    } else {
      m = 0;
      lt = 0;
      for (let x = c0; x < min(W, c0 + 16); x++) {
        if (lab(row + x) >= labelBase) m |= 1 << (x - c0);
        else if (pix(row + x) >= tl) lt |= 1 << (x - c0);
      }
    }
    // lanes outside [x0, x1] are dark (no run begins or ends there)
    const inBox = (c0 < x0 ? ~((1 << (x0 - c0)) - 1) : -1) & (x1 - c0 < 15 ? (1 << (x1 - c0 + 1)) - 1 : 0xffff);
    m &= inBox;
    lt &= inBox;
    const pm = prev == 2 ? 1 : 0, pl = prev == 1 ? 1 : 0;
    // (no run under way and no light run of MIN_CHORD (4) pixels begun beside a labelled one in the chunk, or begun in
    // its last 3 lanes, where it may go on into the next: nothing seeds; the noise of a floor's ink, specks of a pixel or
    // two, is passed with a few mask operations)
    if (runStart < 0 && (lt & ((m << 1) | pm) & ((lt & (lt >> 1) & (lt >> 2) & (lt >> 3)) | 0xe000)) == 0) {
      prev = ((m >> 15) & 1) != 0 ? 2 : ((lt >> 15) & 1) != 0 ? 1 : 0;
      continue;
    }
    let ev = ((m ^ ((m << 1) | pm)) | (lt ^ ((lt << 1) | pl))) & 0xffff;
    while (ev != 0) {
      const l = ctz(ev);
      ev &= ev - 1;
      const x = c0 + l;
      const cls = ((m >> l) & 1) != 0 ? 2 : ((lt >> l) & 1) != 0 ? 1 : 0;
      const before = l == 0 ? prev : ((m >> (l - 1)) & 1) != 0 ? 2 : ((lt >> (l - 1)) & 1) != 0 ? 1 : 0;
      if (cls == 1) runStart = before == 2 ? x : -1;
      else if (cls == 2 && before == 1 && runStart >= 0) {
        const len = x - runStart;
        if (len >= MIN_CHORD && len <= maxChord && n < MAX_DISC_SEEDS) {
          const mx = (runStart + x - 1) >> 1;
          const yc = columnChord(mx, y, y0, y1, len, maxChord, thr);
          // (the row chord again through the column chord's middle: the disc's width there, and its middle)
          if (yc >= 0 && max(len, ccLen) >= MIN_DISC && rowChord(mx, yc, x0, x1, maxChord, thr) &&
            ringAround(rcMid, yc, 0.5 * <f64>rcLen, 0.5 * <f64>ccLen, k, kp, thr)) {
            store<i32>(discSeeds + <usize>(n * 12), rcMid);
            store<i32>(discSeeds + <usize>(n * 12) + 4, yc);
            store<i32>(discSeeds + <usize>(n * 12) + 8, (rcLen * ccLen * 5) >> 2);
            n++;
          }
        }
        runStart = -1;
      } else runStart = -1;
    }
    prev = ((m >> 15) & 1) != 0 ? 2 : ((lt >> 15) & 1) != 0 ? 1 : 0;
  }
  return n;
}

/**
 * Whether the ring a disc of half-chords hx, hy at (x, y) would have is there, in 8 directions: its middle (at k of
 * them) labelled and dark in all but two, and the paper beyond it (at kp of them) light in three (discCandidate
 * judges the filled disc's own ellipse in 16 directions, more strictly: this spares it the fills of a floor's light
 * patches, and the chords of a small disc tell its ellipse only roughly).
 */
function ringAround(x: i32, y: i32, hx: f64, hy: f64, k: f64, kp: f64, thr: i32): bool {
  let ink = 0, light = 0;
  for (let j = 0; j < 8; j++) {
    const c = j == 0 ? 1.0 : j == 4 ? -1.0 : j == 2 || j == 6 ? 0.0 : j == 1 || j == 7 ? Math.SQRT1_2 : -Math.SQRT1_2;
    const s = j == 2 ? 1.0 : j == 6 ? -1.0 : j == 0 || j == 4 ? 0.0 : j < 4 ? Math.SQRT1_2 : -Math.SQRT1_2;
    if (inkAt(<i32>Math.round(<f64>x + k * hx * c), <i32>Math.round(<f64>y + k * hy * s), thr)) ink++;
    const px = <i32>Math.round(<f64>x + kp * hx * c), py = <i32>Math.round(<f64>y + kp * hy * s);
    if (px >= 0 && py >= 0 && px < W && py < H && pix(py * W + px) >= effThr(px, py, thr)) light |= 1 << j;
  }
  return ink >= 6 && <i32>popcnt(light) >= 3;
}

/** Whether pixel (x, y) is in the frame, labelled and dark (below its block's own threshold, else thr). */
@inline function inkAt(x: i32, y: i32, thr: i32): bool {
  if (x < 0 || y < 0 || x >= W || y >= H) return false;
  const i = y * W + x;
  return lab(i) >= labelBase && pix(i) < effThr(x, y, thr);
}

/** Whether pixel (x, y) is unlabelled and light (at its block's own threshold, else thr). */
@inline function lightAt(x: i32, y: i32, thr: i32): bool {
  const i = y * W + x;
  return lab(i) < labelBase && pix(i) >= effThr(x, y, thr);
}

// the last rowChord's chord: its length and middle column
let rcLen: i32 = 0, rcMid: i32 = 0;

/**
 * Whether the row chord of unlabelled pixels through the light pixel (x, y) is closed by labelled pixels left and right
 * within x0..x1 and at most maxChord long (rcLen, rcMid). (Unlabelled dark pixels inside are the disc's noise specks.)
 */
function rowChord(x: i32, y: i32, x0: i32, x1: i32, maxChord: i32, thr: i32): bool {
  if (!lightAt(x, y, thr)) return false;
  const row = y * W;
  let l = x - 1;
  while (l >= x0 && x - l <= maxChord && lab(row + l) < labelBase) l--;
  if (l < x0 || x - l > maxChord) return false;
  let r = x + 1;
  while (r <= x1 && r - l <= maxChord && lab(row + r) < labelBase) r++;
  if (r > x1 || r - l > maxChord) return false;
  rcLen = r - l - 1;
  rcMid = (l + r) >> 1;
  return true;
}

/** The last columnChord's chord length. */
let ccLen: i32 = 0;

/**
 * The middle row of the column chord of unlabelled light pixels through (x, y), closed by labelled pixels above and
 * below within rows y0..y1 and from a third to three times len long (at most maxChord); -1 when it is not.
 */
function columnChord(x: i32, y: i32, y0: i32, y1: i32, len: i32, maxChord: i32, thr: i32): i32 {
  const most = min(3 * len, maxChord) + 1;
  let up = y - 1;
  while (up >= y0 && y - up <= most && lightAt(x, up, thr)) up--;
  if (up < y0 || y - up > most || lab(up * W + x) < labelBase) return -1;
  let dn = y + 1;
  while (dn <= y1 && dn - up <= most && lightAt(x, dn, thr)) dn++;
  if (dn > y1 || dn - up > most || lab(dn * W + x) < labelBase) return -1;
  const chord = dn - up - 1;
  if (3 * chord < len) return -1;
  ccLen = chord;
  return (up + dn) >> 1;
}

// the last discCandidate's disc (moments ellipse, pixel count, mean level) and the ring's mean level around it
export let dcCx: f64 = 0, dcCy: f64 = 0, dcA: f64 = 0, dcB: f64 = 0, dcAng: f64 = 0;
export let dcN: i32 = 0;
export let dcDisc: f64 = 0, dcRing: f64 = 0;

/** Directions around a disc at which the ring it would have is looked for. */
const RING_PROBES: i32 = 16;

/**
 * Fills the white disc at (sx, sy), of at most `most` pixels by its chords (light at thr, or its block's own threshold; inside the merged
 * segment's box, at most maxPixels) and tells whether it can be the disc of a ring of the expected area ratio
 * (expect: disc / whole marker) around it: enclosed, round by its moments (as tryRing's disc test), and the ring such a
 * disc has (its middle, at (1 + 1 / sqrt(expect)) / 2 of the disc's radius, in 16 directions) dark and filled (by the
 * merged segment) on all but two of them, and light paper at 1.25 outer radii in half the directions, two of them opposite. Sets dc*.
 */
export function discCandidate(sx: i32, sy: i32, most: i32, thr: i32, x0: i32, y0: i32, x1: i32, y1: i32, maxPixels: i32, expect: f64, ctol: f64, minRound: f64): bool {
  if (lab(sy * W + sx) >= labelBase || pix(sy * W + sx) < effThr(sx, sy, thr)) return false;
  const cap = fillCap;
  capMapThreshold(255);
  // (a disc of chords w and h through its middle holds about pi/4 w h pixels, a tilted one within its box w x h: a
  // larger light area is no disc, and its fill stops at 1.25 w h)
  const reach = <i32>Math.sqrt(<f64>most) + 2;
  const nD = fill(sx, sy, thr, false, 0, sx, sy, max(x0, sx - reach), max(y0, sy - reach), min(x1, sx + reach), min(y1, sy + reach), true, min(maxPixels, most + 16));
  capMapThreshold(cap);
  if (fLeak || nD < 8) return false;
  momentsEllipse(<f64>nD, <f64>fSx, <f64>fSy, <f64>fSxx, <f64>fSyy, <f64>fSxy, <f64>sx, <f64>sy);
  if (mA * mB < MIN_DISC_R * MIN_DISC_R || mB < minRound * mA) return false;
  if (Math.abs(<f64>nD / (Math.PI * mA * mB) - 1) > 2 * ctol + 6 / Math.sqrt(<f64>nD)) return false;
  const c = Math.cos(mAng), s = Math.sin(mAng);
  const k = 0.5 * (1 + 1 / Math.sqrt(expect));
  const kp = PAPER_AT / Math.sqrt(expect);
  let dark = 0, light = 0;
  let ringSum: f64 = 0;
  for (let j = 0; j < RING_PROBES; j++) {
    const t = (<f64>j * 2 * Math.PI) / <f64>RING_PROBES;
    const ct = Math.cos(t), st = Math.sin(t);
    let u = k * mA * ct, v = k * mB * st;
    let x = <i32>Math.round(mCx + u * c - v * s), y = <i32>Math.round(mCy + u * s + v * c);
    if (x < 0 || y < 0 || x >= W || y >= H) continue;
    const i = y * W + x;
    if (lab(i) >= labelBase && pix(i) < effThr(x, y, thr)) {
      dark++;
      ringSum += <f64>pix(i);
    }
    u = kp * mA * ct;
    v = kp * mB * st;
    x = <i32>Math.round(mCx + u * c - v * s);
    y = <i32>Math.round(mCy + u * s + v * c);
    if (x >= 0 && y >= 0 && x < W && y < H && pix(y * W + x) >= effThr(x, y, thr)) light |= 1 << j;
  }
  if (dark < RING_PROBES - 2) return false;
  // (the paper beyond the ring, light in half the directions and on two opposite sides: across the motion a blur
  // leaves it, as the refinement's outer edge on half the rays needs it; a light patch of a dark floor, or of dark
  // clutter, has less)
  if (<i32>popcnt(light) < (RING_PROBES >> 1) || (light & (light >> (RING_PROBES >> 1)) & ((1 << (RING_PROBES >> 1)) - 1)) == 0) return false;
  dcCx = mCx;
  dcCy = mCy;
  dcA = mA;
  dcB = mB;
  dcAng = mAng;
  dcN = nD;
  dcDisc = <f64>fSI / <f64>nD;
  dcRing = ringSum / <f64>dark;
  return true;
}
