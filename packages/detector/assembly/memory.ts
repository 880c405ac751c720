// Memory layout: the frame geometry and the regions the TS wrapper reserved (it owns every offset; this module
// never allocates), the scratch area's layout, the label epochs, and the accessors every stage reads memory with.

import { BF, RF, STATS_SLOTS } from '../src/layout';

/** Most rays a refinement casts (the scratch tables below hold one value per ray). */
export const MAXRAYS: i32 = 256;

// scratch layout (bytes from scrP)
export const S_COS: i32 = 0; // f64[MAXRAYS]
export const S_SIN: i32 = S_COS + MAXRAYS * 8;
export const S_EX: i32 = S_SIN + MAXRAYS * 8; // edge x
export const S_EY: i32 = S_EX + MAXRAYS * 8; // edge y
export const S_EV: i32 = S_EY + MAXRAYS * 8; // valid / inlier flags (f64 weight, 0 = out)
export const S_ED: i32 = S_EV + MAXRAYS * 8; // residuals
export const S_TMP: i32 = S_ED + MAXRAYS * 8; // sort buffer
export const S_ES: i32 = S_TMP + MAXRAYS * 8; // edge width (sigma) estimates
export const S_ES2: i32 = S_ES + MAXRAYS * 8;
export const S_RES: i32 = S_ES2 + MAXRAYS * 8; // fit residuals (px)
export const S_STATS: i32 = S_RES + MAXRAYS * 8; // i32 counters [STATS_SLOTS]
export const S_HIST: i32 = S_STATS + STATS_SLOTS * 4; // i32 histogram [513] (noise floor, seed order)
export const S_HIST4: i32 = (S_HIST + 513 * 4 + 15) & ~15; // i32 [4][256]: four partial histograms (split.ts)
export const SCRATCH_BYTES: i32 = S_HIST4 + 4 * 256 * 4;

export let W: i32 = 0;
export let H: i32 = 0;
export let lumaP: usize = 0;
export let labelP: usize = 0;
export let queueP: usize = 0;
export let blkP: usize = 0;
/** Block grid (16x16 pixel blocks): width, height, count. */
export let BW: i32 = 0;
export let BH: i32 = 0;
export let BN: i32 = 0;
export let resP: usize = 0;
export let resCap: i32 = 0;
export let resCount: i32 = 0;
export let blobP: usize = 0;
export let blobCap: i32 = 0;
export let blobCount: i32 = 0;
export let parP: usize = 0;
export let scrP: usize = 0;
export let labelBase: i32 = 1;
export let nextLabel: i32 = 1;
/** The full scan's seed blocks, ordered (u32 block indices, 4 x BN bytes after the 8 block planes). */
export let seedListP: usize = 0;

@inline export function stAdd(i: i32, v: i32): void {
  const p = scrP + S_STATS + (<usize>i << 2);
  store<i32>(p, load<i32>(p) + v);
}

/** Counter i of this frame's stats. */
@inline export function stAt(i: i32): i32 {
  return load<i32>(scrP + S_STATS + (<usize>i << 2));
}

@inline export function par(i: i32): f64 {
  return load<f64>(parP + (<usize>i << 3));
}

@inline export function pix(i: i32): i32 {
  return <i32>load<u8>(lumaP + <usize>i);
}

// label plane: one byte per pixel holding the frame epoch (labelBase, 1..255) when filled this frame; the darker
// retries of a merged segment (candidate.ts) label with the epoch + 1 and + 2 (LABEL_LEVELS in all): every level
// counts as filled this frame, and a retry's fills take only the pixels below its own level
export const LABEL_LEVELS: i32 = 3;

/** Raises (or, with d < 0, lowers back) the level the next fills label with and treat as filled. */
@inline export function raiseLabelLevel(d: i32): void {
  labelBase += d;
}

@inline export function lab(i: i32): i32 {
  return <i32>load<u8>(labelP + <usize>i);
}

@inline export function setLab(i: i32, v: i32): void {
  store<u8>(labelP + <usize>i, <u8>labelBase);
}

/** A new segment label (counts segments; the label plane itself holds only the epoch). */
@inline export function takeLabel(): i32 {
  return nextLabel++;
}

/** f64 k of the scratch table at byte offset off. */
@inline export function sf(off: i32, k: i32): f64 {
  return load<f64>(scrP + <usize>off + (<usize>k << 3));
}

@inline export function ssf(off: i32, k: i32, v: f64): void {
  store<f64>(scrP + <usize>off + (<usize>k << 3), v);
}

// block planes: 0 min, 1 max, 2 tmp min, 3 tmp max, 4 threshold, 5 contrast, 6 own contrast, 7 own min (threshold.ts)
@inline export function bp(plane: i32, b: i32): usize {
  return blkP + <usize>(plane * BN + b);
}

/** Address of target record r. */
@inline export function recordAt(r: i32): usize {
  return resP + (<usize>(r * RF) << 3);
}

/** Counts the record just written at recordAt(resCount). */
@inline export function recordAdded(): void {
  resCount++;
}

/** Address of blob record r. */
@inline export function blobAt(r: i32): usize {
  return blobP + (<usize>(r * BF) << 3);
}

/** Counts the blob just written at blobAt(blobCount). */
@inline export function blobAdded(): void {
  blobCount++;
}

/** Sets the frame geometry and the regions the wrapper reserved; clears the label buffer. */
export function setRegions(w: i32, h: i32, luma: usize, label: usize, queue: usize, blk: usize, res: usize, rescap: i32,
  blob: usize, blobcap: i32, params: usize, scratch: usize): void {
  W = w;
  H = h;
  lumaP = luma;
  labelP = label;
  queueP = queue;
  blkP = blk;
  BW = (w + 15) >> 4;
  BH = (h + 15) >> 4;
  BN = BW * BH;
  seedListP = (blkP + <usize>(8 * BN) + 15) & ~(<usize>15);
  resP = res;
  resCap = rescap;
  blobP = blob;
  blobCap = blobcap;
  parP = params;
  scrP = scratch;
  memory.fill(labelP, 0, <usize>w * <usize>h + 16);
  nextLabel = 1;
  labelBase = 0;
}

export function scratchBytes(): i32 {
  return SCRATCH_BYTES;
}

export function heapBase(): usize {
  return __heap_base;
}

/** Bytes the block region needs for a w x h frame: 8 block planes and the seed-block list. */
export function blockBytes(w: i32, h: i32): i32 {
  return 12 * ((w + 15) >> 4) * ((h + 15) >> 4) + 32;
}

export function blockGridWidth(): i32 {
  return BW;
}

export function blockGridHeight(): i32 {
  return BH;
}

/** Starts a frame: new label epoch, results and counters cleared. */
export function beginFrame(): void {
  const n = W * H;
  if (nextLabel > 0x7ff00000 - n - 16) nextLabel = 1;
  labelBase += LABEL_LEVELS;
  if (labelBase > 256 - LABEL_LEVELS) {
    memory.fill(labelP, 0, <usize>n + 16);
    labelBase = 1;
  }
  resCount = 0;
  blobCount = 0;
  memory.fill(scrP + S_STATS, 0, STATS_SLOTS * 4);
}

/** Forgets this frame's labels (results and counters stay): the full scan after failed track searches then sees every pixel, as a cold scan does. */
export function newLabelEpoch(): void {
  labelBase += LABEL_LEVELS;
  if (labelBase > 256 - LABEL_LEVELS) {
    memory.fill(labelP, 0, <usize>(W * H) + 16);
    labelBase = 1;
  }
}

export function resultCount(): i32 {
  return resCount;
}

export function blobResultCount(): i32 {
  return blobCount;
}

export function labelEpoch(): i32 {
  return labelBase;
}

export function statsPtr(): usize {
  return scrP + S_STATS;
}

/** Converts packed RGBA (width*4 bytes per row) at rgba into the luma plane, BT.601 (77R+150G+29B)>>8. */
export function lumaFromRGBA(rgba: usize): void {
  const n = W * H;
  let i = 0;
  for (; i < n; i++) {
    const p = rgba + (<usize>i << 2);
    const r = <u32>load<u8>(p);
    const g = <u32>load<u8>(p, 1);
    const b = <u32>load<u8>(p, 2);
    store<u8>(lumaP + <usize>i, <u8>((77 * r + 150 * g + 29 * b) >> 8));
  }
}

/** Replaces luma v by 255 - v (used to find bright blobs with the dark-blob code). */
export function invertLuma(): void {
  const n = W * H;
  const ones = i8x16.splat(-1);
  let i = 0;
  for (; i + 16 <= n; i += 16) {
    const p = lumaP + <usize>i;
    v128.store(p, v128.xor(v128.load(p), ones));
  }
  for (; i < n; i++) store<u8>(lumaP + <usize>i, <u8>(255 - pix(i)));
}
