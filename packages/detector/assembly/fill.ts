// Flood fill: a span (scan-line) fill that classifies each pixel when it first reaches it (on-demand
// thresholding), extends runs and finds the runs above / below 16 pixels at a time (v128), labels with the
// frame's epoch and sums the segment's moments in closed form (i64).

import { ST_FILLED, ST_VISITED } from '../src/layout';
import { BN, BW, H, W, blkP, lab, labelBase, labelP, lumaP, pix, queueP, stAdd } from './memory';
import { effThr } from './threshold';

// the last fill's outputs: moments relative to its reference pixel, intensity sum, bounding box, leak flag
export let fSx: i64 = 0;
export let fSy: i64 = 0;
export let fSxx: i64 = 0;
export let fSyy: i64 = 0;
export let fSxy: i64 = 0;
export let fSI: i64 = 0;
export let fX0: i32 = 0;
export let fY0: i32 = 0;
export let fX1: i32 = 0;
export let fY1: i32 = 0;
export let fLeak: bool = false;
/** Runs the last fill reached twice (its queue held them from two sides): of a whole segment, its holes (Euler). */
export let fHoles: i32 = 0;

/** When set, fills classify each pixel with its own block's threshold (effThr); else with the seed's. */
export let fillUseMap: bool = false;

/** With the map, the most a block's own threshold classifies with (255: no cap; a darker retry's threshold, candidate.ts). */
export let fillCap: i32 = 255;

/** Sets how the next fills classify pixels: each by its own block's threshold (the full scan, blobs with the map), or by the seed's. */
@inline export function classifyByMap(on: bool): void {
  fillUseMap = on;
}

/** Caps the block thresholds the next fills with the map classify with at cap (255: none). */
@inline export function capMapThreshold(cap: i32): void {
  fillCap = cap;
}

/** Whether pixel i at (x, y) is unlabelled this frame and on the fill's side of its threshold. */
@inline export function qual(x: i32, y: i32, i: i32, thr: i32, dark: bool, useMap: bool): bool {
  if (lab(i) >= labelBase) return false;
  return (pix(i) < (useMap ? min(effThr(x, y, thr), fillCap) : thr)) == dark;
}

/** 6 * (1^2 + ... + n^2), valid for every integer n (then sum over [a, b] = (P(b) - P(a - 1)) / 6). */
@inline function sumSq6(n: i64): i64 {
  return n * (n + 1) * (2 * n + 1);
}

/** Sum of x^2 for x in [a, b]: the exact division by 6 as a halving and a multiply by 3's inverse mod 2^64 (no i64 divide). */
@inline function sumSqRange(a: i64, b: i64): i64 {
  return ((sumSq6(b) - sumSq6(a - 1)) >> 1) * -6148914691236517205;
}

// LOMASK + 16 k: lanes below k set (k = 0..16)
const LOMASK = memory.data<u8>([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255], 16);

@inline function loMask(k: i32): v128 {
  return v128.load(LOMASK + (<usize>k << 4));
}

/**
 * Qualifying lanes (bit l = pixel c0 + l of the row at offset row; mp, lp: the luma and label planes) of an aligned
 * 16-pixel chunk: unlabelled (epochV: the label epoch, splat) and on the fill's side of t.
 */
@inline function chunkQual(mp: usize, lp: usize, row: i32, c0: i32, t: i32, dark: bool, epochV: v128): i32 {
  const v = v128.load(mp + <usize>(row + c0)), tv = i8x16.splat(<i8>t);
  return i8x16.bitmask(v128.andnot(dark ? i8x16.lt_u(v, tv) : i8x16.ge_u(v, tv), i8x16.ge_u(v128.load(lp + <usize>(row + c0)), epochV)));
}

/** The threshold of the 16-pixel chunk at column c0 of a row whose block thresholds start at tRow: its block's own (at most fillCap) with useMap (unless flat), else thr. */
@inline function chunkThr(tRow: usize, c0: i32, thr: i32, useMap: bool, cap: i32): i32 {
  let t = thr;
  if (useMap) {
    const e = <i32>load<u8>(tRow + <usize>(c0 >> 4));
    if (e != 0) t = min(e, cap);
  }
  return t;
}

/** Labels the lanes rm of the aligned 16-pixel chunk at pixel offset i with the epoch; returns their luma summed into 4 lanes. */
@inline function labelLanes(mp: usize, lp: usize, i: i32, rm: v128, epochV: v128): v128 {
  const l = lp + <usize>i;
  v128.store(l, v128.bitselect(epochV, v128.load(l), rm));
  return i32x4.extadd_pairwise_i16x8_u(i16x8.extadd_pairwise_i8x16_u(v128.and(v128.load(mp + <usize>i), rm)));
}

/**
 * Span flood fill of the 4-connected set of unlabelled pixels with (v < threshold) == dark from (sx, sy),
 * inside [cx0, cx1] x [cy0, cy1]; each pixel is classified when the fill first reaches it (the block's
 * local threshold with fillUseMap, else thr). Moments are summed relative to (rx, ry) in i64. With
 * stopAtBorder, a run touching the confining border or a count above maxCount sets fLeak and stops.
 * Returns the pixel count.
 */
export function fill(sx: i32, sy: i32, thr: i32, dark: bool, label: i32, rx: i32, ry: i32,
  cx0: i32, cy0: i32, cx1: i32, cy1: i32, stopAtBorder: bool, maxCount: i32): i32 {
  // (the full scan's dark fills with the map compiled on their own: no test of either flag in the loop)
  if (dark && fillUseMap) return fillWith(sx, sy, thr, true, rx, ry, cx0, cy0, cx1, cy1, stopAtBorder, maxCount, true);
  return fillWith(sx, sy, thr, dark, rx, ry, cx0, cy0, cx1, cy1, stopAtBorder, maxCount, fillUseMap);
}

/** fill with useMap for fillUseMap (inlined with constant flags where they are known). */
@inline function fillWith(sx: i32, sy: i32, thr: i32, dark: bool, rx: i32, ry: i32,
  cx0: i32, cy0: i32, cx1: i32, cy1: i32, stopAtBorder: bool, maxCount: i32, useMap: bool): i32 {
  const tCap = fillCap;
  let n = 0;
  let sX: i64 = 0, sY: i64 = 0, sXX: i64 = 0, sYY: i64 = 0, sXY: i64 = 0, sI: i64 = 0;
  let vsum = i32x4.splat(0);
  let x0 = sx, y0 = sy, x1 = sx, y1 = sy;
  let sp = 0;
  const cap = W * H;
  let visited = 0;
  let holes = 0;
  const epochV = i8x16.splat(<i8>labelBase);
  // (the frame's planes and geometry in locals: the loop below reads them for every run)
  const mp = lumaP, lp = labelP, qp = queueP, w = W, tBase = blkP + <usize>(2 * BN), bw = BW, epoch = labelBase;
  fLeak = false;
  store<u32>(qp, <u32>sx | (<u32>sy << 16));
  sp = 1;
  while (sp > 0) {
    sp--;
    const q = load<u32>(qp + (<usize>sp << 2));
    const x = <i32>(q & 0xffff);
    const y = <i32>(q >> 16);
    const row = y * w;
    if (<i32>load<u8>(lp + <usize>(row + x)) >= epoch) {
      holes++;
      continue;
    }
    // extend the run left and right, 16 pixels at a time, labelling as we go; the chunk holding x is
    // classified once for both directions (x itself is in the run whatever its class: the caller seeded it)
    const tRow = tBase + <usize>((y >> 4) * bw);
    const cx = x & ~15;
    const lx = x - cx;
    const q0 = chunkQual(mp, lp, row, cx, chunkThr(tRow, cx, thr, useMap, tCap), dark, epochV) | (1 << lx);
    // lanes lo..lx qualify, lo - 1 does not (or is left of the window)
    const stop0 = ~q0 & ((2 << lx) - 1);
    let lo0 = stop0 == 0 ? 0 : 32 - <i32>clz(stop0);
    if (cx + lo0 < cx0) lo0 = cx0 - cx;
    // lanes lx..hi0 qualify (and are inside the window)
    let len0 = <i32>ctz(~(q0 >> lx));
    if (len0 > cx1 - x + 1) len0 = cx1 - x + 1;
    const hi0 = lx + len0 - 1;
    vsum = i32x4.add(vsum, labelLanes(mp, lp, row + cx, v128.andnot(loMask(hi0 + 1), loMask(lo0)), epochV));
    let xl = cx + lo0;
    if (lo0 == 0) {
      while (xl > cx0) {
        const xs = xl - 1;
        const c0 = xs & ~15;
        const lane = xs - c0;
        const t = chunkThr(tRow, c0, thr, useMap, tCap);
        const stop = ~chunkQual(mp, lp, row, c0, t, dark, epochV) & ((2 << lane) - 1);
        let lo = stop == 0 ? 0 : 32 - <i32>clz(stop);
        if (c0 + lo < cx0) lo = cx0 - c0;
        if (lo > lane) break;
        const rm = v128.andnot(loMask(lane + 1), loMask(lo));
        vsum = i32x4.add(vsum, labelLanes(mp, lp, row + c0, rm, epochV));
        xl = c0 + lo;
        if (lo > 0) break;
      }
    }
    let xr = cx + hi0;
    if (hi0 == 15) {
      while (xr < cx1) {
        const xs = xr + 1;
        const c0 = xs & ~15;
        const lane = xs - c0;
        const t = chunkThr(tRow, c0, thr, useMap, tCap);
        const qm = chunkQual(mp, lp, row, c0, t, dark, epochV) >> lane;
        let len = <i32>ctz(~qm);
        if (len > cx1 - xs + 1) len = cx1 - xs + 1;
        if (len <= 0) break;
        const rm = v128.andnot(loMask(lane + len), loMask(lane));
        vsum = i32x4.add(vsum, labelLanes(mp, lp, row + c0, rm, epochV));
        xr = xs + len - 1;
        if (lane + len < 16) break;
      }
    }
    visited += xr - xl + 3;
    const len = xr - xl + 1;
    n += len;
    const da = <i64>(xl - rx);
    const db = <i64>(xr - rx);
    const sd = ((da + db) * <i64>len) >> 1;
    const dy = <i64>(y - ry);
    sX += sd;
    sXX += sumSqRange(da, db);
    sY += dy * <i64>len;
    sYY += dy * dy * <i64>len;
    sXY += dy * sd;
    if (xl < x0) x0 = xl;
    if (xr > x1) x1 = xr;
    if (y < y0) y0 = y;
    if (y > y1) y1 = y;
    if (stopAtBorder && (xl == cx0 || xr == cx1 || y == cy0 || y == cy1 || n > maxCount)) {
      fLeak = true;
      break;
    }
    // push the first pixel of every qualifying run in the rows above and below, 16 pixels at a time
    for (let side = 0; side < 2; side++) {
      const ny = side == 0 ? y - 1 : y + 1;
      if (ny < cy0 || ny > cy1) continue;
      const nrow = ny * w;
      const tnRow = tBase + <usize>((ny >> 4) * bw);
      visited += xr - xl + 1;
      let prev = 0; // whether the pixel left of the chunk qualified (and is in range)
      for (let c0 = xl & ~15; c0 <= xr; c0 += 16) {
        const t = chunkThr(tnRow, c0, thr, useMap, tCap);
        let qm = chunkQual(mp, lp, nrow, c0, t, dark, epochV);
        if (c0 < xl) qm &= ~((1 << (xl - c0)) - 1);
        if (xr - c0 < 15) qm &= (1 << (xr - c0 + 1)) - 1;
        let st = qm & ~((qm << 1) | prev);
        prev = (qm >> 15) & 1;
        while (st != 0) {
          const l = ctz(st);
          st &= st - 1;
          if (sp >= cap) {
            fLeak = true;
            break;
          }
          store<u32>(qp + (<usize>sp << 2), <u32>(c0 + l) | (<u32>ny << 16));
          sp++;
        }
      }
    }
  }
  sI += <i64>(i32x4.extract_lane(vsum, 0) + i32x4.extract_lane(vsum, 1) + i32x4.extract_lane(vsum, 2) + i32x4.extract_lane(vsum, 3));
  stAdd(ST_FILLED, n);
  stAdd(ST_VISITED, visited);
  fSx = sX;
  fSy = sY;
  fSxx = sXX;
  fSyy = sYY;
  fSxy = sXY;
  fSI = sI;
  fHoles = holes;
  fX0 = x0;
  fY0 = y0;
  fX1 = x1;
  fY1 = y1;
  return n;
}
