// Roundel detector core: queue flood fill with on-demand thresholding, ring candidate tests and
// sub-pixel ellipse refinement. The TS wrapper owns every offset; this module never allocates.

// ---- record layouts (f64 fields), shared with src/layout.ts ----
const RF: i32 = 32; // per target
const BF: i32 = 16; // per blob
const MAXRAYS: i32 = 256;

// parameter slots (f64 at parP), shared with src/layout.ts
const P_RATIO: i32 = 0;
const P_RATIO_TOL: i32 = 1;
const P_MIN_OUTER: i32 = 2;
const P_MAX_OUTER: i32 = 3;
const P_MIN_CONTRAST: i32 = 4;
const P_MIN_ROUND: i32 = 5;
const P_CIRC_TOL: i32 = 6;
const P_CONC_TOL: i32 = 7;
const P_RAYS: i32 = 8;
const P_MAX_RMS: i32 = 9;
const P_MIN_INLIERS: i32 = 10;
const P_BLOCK_RADIUS: i32 = 11;
const P_MIN_SCORE: i32 = 12;
const P_BLUR_CORR: i32 = 13;
const P_MAX_DIRTY: i32 = 14;
const P_TRACK_RAYS: i32 = 15;

/** Set while searching tracked windows: the refinement then uses P_TRACK_RAYS rays. */
let trackMode: bool = false;

// scratch layout (bytes from scrP)
const S_COS: i32 = 0; // f64[MAXRAYS]
const S_SIN: i32 = S_COS + MAXRAYS * 8;
const S_EX: i32 = S_SIN + MAXRAYS * 8; // edge x
const S_EY: i32 = S_EX + MAXRAYS * 8; // edge y
const S_EV: i32 = S_EY + MAXRAYS * 8; // valid / inlier flags (f64 weight, 0 = out)
const S_ED: i32 = S_EV + MAXRAYS * 8; // residuals
const S_TMP: i32 = S_ED + MAXRAYS * 8; // sort buffer
const S_ES: i32 = S_TMP + MAXRAYS * 8; // edge width (sigma) estimates
const S_ES2: i32 = S_ES + MAXRAYS * 8;
const S_RES: i32 = S_ES2 + MAXRAYS * 8; // fit residuals (px)
const S_STATS: i32 = S_RES + MAXRAYS * 8; // i32 counters [64]
const S_HIST: i32 = S_STATS + 64 * 4; // i32 histogram [513] (noise floor, seed order)
export const SCRATCH_BYTES: i32 = S_HIST + 513 * 4;

let W: i32 = 0;
let H: i32 = 0;
let lumaP: usize = 0;
let labelP: usize = 0;
let queueP: usize = 0;
let blkP: usize = 0;
let BW: i32 = 0;
let BH: i32 = 0;
let BN: i32 = 0;
let resP: usize = 0;
let resCap: i32 = 0;
let resCount: i32 = 0;
let blobP: usize = 0;
let blobCap: i32 = 0;
let blobCount: i32 = 0;
let parP: usize = 0;
let scrP: usize = 0;
let labelBase: i32 = 1;
let nextLabel: i32 = 1;
let raysN: i32 = 0;

// fill accumulators
let fN: i32 = 0;
let fSx: i64 = 0;
let fSy: i64 = 0;
let fSxx: i64 = 0;
let fSyy: i64 = 0;
let fSxy: i64 = 0;
let fSI: i64 = 0;
let fX0: i32 = 0;
let fY0: i32 = 0;
let fX1: i32 = 0;
let fY1: i32 = 0;
let fLeak: bool = false;

// fit outputs
let eCx: f64 = 0;
let eCy: f64 = 0;
let eA: f64 = 0;
let eB: f64 = 0;
let eAng: f64 = 0;
let eRms: f64 = 0;
let eInl: i32 = 0;
let eValid: i32 = 0;
let eSigma: f64 = 0;

// ---- stats counters ----
const ST_FILLED: i32 = 0; // pixels labelled
const ST_VISITED: i32 = 1; // pixels classified by fills
const ST_SEEDS: i32 = 2; // dark fills started
const ST_CAND: i32 = 3; // candidates reaching the inner fill
const ST_REFINED: i32 = 4; // candidates reaching refinement
const ST_ACCEPT: i32 = 5;
const ST_FAST_REFIT: i32 = 6; // tracked fast refinements that sampled a second time (prediction off by > 0.5 px)
const ST_FAST_OK: i32 = 7; // targets found by the tracked fast path
const ST_REJ0: i32 = 8; // rejection reasons 8..31

@inline function stAdd(i: i32, v: i32): void {
  const p = scrP + S_STATS + (<usize>i << 2);
  store<i32>(p, load<i32>(p) + v);
}

@inline function par(i: i32): f64 {
  return load<f64>(parP + (<usize>i << 3));
}

@inline function pix(i: i32): i32 {
  return <i32>load<u8>(lumaP + <usize>i);
}

// label plane: one byte per pixel holding the frame epoch (labelBase, 1..255) when filled this frame
@inline function lab(i: i32): i32 {
  return <i32>load<u8>(labelP + <usize>i);
}

@inline function setLab(i: i32, v: i32): void {
  store<u8>(labelP + <usize>i, <u8>labelBase);
}

export function scratchBytes(): i32 {
  return SCRATCH_BYTES;
}

export function heapBase(): usize {
  return __heap_base;
}

export function recordFields(): i32 {
  return RF;
}

export function blobFields(): i32 {
  return BF;
}

/** Sets the frame geometry and the regions the wrapper reserved; clears the label buffer. */
export function setLayout(w: i32, h: i32, luma: usize, label: usize, queue: usize, blk: usize, res: usize, rescap: i32,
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
  seedListP = (blkP + <usize>(6 * BN) + 15) & ~(<usize>15);
  resP = res;
  resCap = rescap;
  blobP = blob;
  blobCap = blobcap;
  parP = params;
  scrP = scratch;
  memory.fill(labelP, 0, <usize>w * <usize>h + 16);
  nextLabel = 1;
  labelBase = 0;
  raysN = 0;
}

/** Starts a frame: new label epoch, results and counters cleared. */
export function beginFrame(): void {
  const n = W * H;
  if (nextLabel > 0x7ff00000 - n - 16) nextLabel = 1;
  labelBase++;
  if (labelBase > 255) {
    memory.fill(labelP, 0, <usize>n + 16);
    labelBase = 1;
  }
  resCount = 0;
  blobCount = 0;
  memory.fill(scrP + S_STATS, 0, 64 * 4);
}

/** Forgets this frame's labels (results and counters stay): the full scan after failed track searches then sees every pixel, as a cold scan does. */
export function newLabelEpoch(): void {
  labelBase++;
  if (labelBase > 255) {
    memory.fill(labelP, 0, <usize>(W * H) + 16);
    labelBase = 1;
  }
}

/**
 * Labels the inside of every record's outer ellipse grown by grow px (the ring, its disc and the blurred edge),
 * so a full scan after the tracked searches neither seeds nor fills there: targets already found this frame
 * are not filled and refined again. Returns the pixels labelled.
 */
export function labelFound(grow: f64): i32 {
  let total = 0;
  const ep = <u8>labelBase;
  for (let r = 0; r < resCount; r++) {
    const p = resP + (<usize>(r * RF) << 3);
    const cx = load<f64>(p), cy = load<f64>(p, 8);
    const A = load<f64>(p, 16) + grow, B = load<f64>(p, 24) + grow, ang = load<f64>(p, 32);
    const c = Math.cos(ang), s = Math.sin(ang);
    const ia = 1 / (A * A), ib = 1 / (B * B);
    // conic in (dx, dy) = (x - cx, y - cy): P dx^2 + 2 Q dx dy + R dy^2 = 1
    const P = c * c * ia + s * s * ib, Q = c * s * (ia - ib), R = s * s * ia + c * c * ib;
    const ey = Math.sqrt(A * A * s * s + B * B * c * c);
    const y0 = max(0, <i32>Math.ceil(cy - ey)), y1 = min(H - 1, <i32>Math.floor(cy + ey));
    for (let y = y0; y <= y1; y++) {
      const dy = <f64>y - cy;
      const d = Q * Q * dy * dy - P * (R * dy * dy - 1);
      if (d < 0) continue;
      const sq = Math.sqrt(d);
      const xa = max(0, <i32>Math.ceil(cx + (-Q * dy - sq) / P)), xb = min(W - 1, <i32>Math.floor(cx + (-Q * dy + sq) / P));
      if (xb < xa) continue;
      memory.fill(labelP + <usize>(y * W + xa), ep, <usize>(xb - xa + 1));
      total += xb - xa + 1;
    }
  }
  return total;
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

// ---- block statistics: per 16x16 block min/max, then min/max over (2r+1)^2 blocks ----

@inline function hmin(v: v128): i32 {
  let m = i8x16.min_u(v, i8x16.shuffle(v, v, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7));
  m = i8x16.min_u(m, i8x16.shuffle(m, m, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3));
  m = i8x16.min_u(m, i8x16.shuffle(m, m, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1));
  m = i8x16.min_u(m, i8x16.shuffle(m, m, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0));
  return <i32>i8x16.extract_lane_u(m, 0);
}

@inline function hmax(v: v128): i32 {
  let m = i8x16.max_u(v, i8x16.shuffle(v, v, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7));
  m = i8x16.max_u(m, i8x16.shuffle(m, m, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3));
  m = i8x16.max_u(m, i8x16.shuffle(m, m, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1));
  m = i8x16.max_u(m, i8x16.shuffle(m, m, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0));
  return <i32>i8x16.extract_lane_u(m, 0);
}

// block planes: 0 min, 1 max, 2 tmp min, 3 tmp max, 4 threshold, 5 contrast
@inline function bp(plane: i32, b: i32): usize {
  return blkP + <usize>(plane * BN + b);
}

/** Computes the coarse local threshold map: threshold = (min+max)/2 and contrast = max-min over (2r+1)^2 blocks. */
export function blockStats(): void {
  const r = <i32>par(P_BLOCK_RADIUS);
  const fullBW = W >> 4;
  for (let by = 0; by < BH; by++) {
    const y0 = by << 4;
    const y1 = min(y0 + 16, H);
    for (let bx = 0; bx < fullBW; bx++) {
      let mn = i8x16.splat(-1);
      let mx = i8x16.splat(0);
      let p = lumaP + <usize>(y0 * W + (bx << 4));
      for (let y = y0; y < y1; y++) {
        const v = v128.load(p);
        mn = i8x16.min_u(mn, v);
        mx = i8x16.max_u(mx, v);
        p += <usize>W;
      }
      const b = by * BW + bx;
      store<u8>(bp(0, b), <u8>hmin(mn));
      store<u8>(bp(1, b), <u8>hmax(mx));
    }
    if (fullBW < BW) {
      let mn = 255;
      let mx = 0;
      for (let y = y0; y < y1; y++) {
        for (let x = fullBW << 4; x < W; x++) {
          const v = pix(y * W + x);
          mn = min(mn, v);
          mx = max(mx, v);
        }
      }
      const b = by * BW + fullBW;
      store<u8>(bp(0, b), <u8>mn);
      store<u8>(bp(1, b), <u8>mx);
    }
  }
  measureNoiseFloor();
  // separable (2r+1) min/max: horizontal into planes 2/3, vertical into 0/1 (16 blocks at a time)
  for (let by = 0; by < BH; by++) {
    rowFilter(bp(0, by * BW), bp(2, by * BW), BW, r, false);
    rowFilter(bp(1, by * BW), bp(3, by * BW), BW, r, true);
  }
  colFilter(bp(2, 0), bp(0, 0), r, false);
  colFilter(bp(3, 0), bp(1, 0), r, true);
  // plane 4: threshold (min + max + 1) >> 1, plane 5: contrast max - min
  {
    let i = 0;
    for (; i + 16 <= BN; i += 16) {
      const mn = v128.load(bp(0, i)), mx = v128.load(bp(1, i));
      v128.store(bp(4, i), i8x16.avgr_u(mn, mx));
      v128.store(bp(5, i), i8x16.sub(mx, mn));
    }
    for (; i < BN; i++) {
      const mn = <i32>load<u8>(bp(0, i)), mx = <i32>load<u8>(bp(1, i));
      store<u8>(bp(4, i), <u8>((mn + mx + 1) >> 1));
      store<u8>(bp(5, i), <u8>(mx - mn));
    }
  }
  classifyBlocks();
}

// ---- the threshold each pixel is classified with: the block's own, or its seed's ----

/** Noise floor of this frame: the 10th percentile of the raw 16x16 blocks' max - min (a tenth of a scene's blocks are plain even in a frame full of markers). */
let noiseFloor: i32 = 0;
/** The contrast from which a block holds structure, not noise: max(minContrast, min(64, 2 x noiseFloor)); seeds start only there. */
let structureContrast: i32 = 0;
/** The full scan's seed blocks, ordered (u32 block indices, 4 x BN bytes after the 6 block planes). */
let seedListP: usize = 0;

/** Bytes the block region needs for a w x h frame: 6 block planes and the seed-block list. */
export function blockBytes(w: i32, h: i32): i32 {
  return 10 * ((w + 15) >> 4) * ((h + 15) >> 4) + 32;
}

/** The noise floor from the raw block min / max (planes 0 / 1, before the block neighbourhood filter). */
function measureNoiseFloor(): void {
  const hist = scrP + S_HIST;
  memory.fill(hist, 0, 256 * 4);
  for (let b = 0; b < BN; b++) {
    const c = <usize>(<i32>load<u8>(bp(1, b)) - <i32>load<u8>(bp(0, b)));
    store<i32>(hist + (c << 2), load<i32>(hist + (c << 2)) + 1);
  }
  let acc = 0;
  noiseFloor = 0;
  for (let c = 0; c < 256; c++) {
    acc += load<i32>(hist + (<usize>c << 2));
    if (10 * acc >= BN) {
      noiseFloor = c;
      break;
    }
  }
}

/**
 * Plane 2: the threshold each pixel of a block is classified with (0 = its seed's). A block keeps its own (min+max)/2
 * where its contrast is structure: at least minContrast and twice the frame's noise floor (a threshold that
 * only splits a block's noise shreds a plain print or the middle of a wide ring), and at least half the strongest
 * contrast within 2 blocks (else it sees only the margin of something stronger). Everywhere else a fill classifies
 * with its seed's threshold, as a single-threshold detector does.
 */
function classifyBlocks(): void {
  // (at most 64: a ring against its paper keeps more contrast than that through any noise the detector survives)
  const minC = max(<i32>par(P_MIN_CONTRAST), min(64, 2 * noiseFloor));
  structureContrast = minC;
  // 5x5 maximum of the contrast into plane 1, through plane 0 (both free once planes 4 and 5 are made)
  for (let by = 0; by < BH; by++) rowFilter(bp(5, by * BW), bp(0, by * BW), BW, 2, true);
  colFilter(bp(0, 0), bp(1, 0), 2, true);
  const mc = i8x16.splat(<i8>minC);
  let i = 0;
  for (; i + 16 <= BN; i += 16) {
    const c = v128.load(bp(5, i)), cm = v128.load(bp(1, i));
    // flat: c < minC or 2 c < cm (cm >= c, so cm - c does not wrap)
    const flat = v128.or(i8x16.lt_u(c, mc), i8x16.lt_u(c, i8x16.sub(cm, c)));
    v128.store(bp(2, i), v128.andnot(v128.load(bp(4, i)), flat));
  }
  for (; i < BN; i++) {
    const c = <i32>load<u8>(bp(5, i)), cm = <i32>load<u8>(bp(1, i));
    store<u8>(bp(2, i), c < minC || 2 * c < cm ? <u8>0 : load<u8>(bp(4, i)));
  }
}

/** dst[x] = min (max when isMax) of src[x - r .. x + r] clipped to [0, len), for one row of len bytes. */
function rowFilter(src: usize, dst: usize, len: i32, r: i32, isMax: bool): void {
  let x = 0;
  const head = min(r, len);
  for (; x < head; x++) store<u8>(dst + <usize>x, <u8>rowFilterAt(src, len, r, isMax, x));
  // chunks whose whole window is inside the row
  for (; x + 15 + r < len; x += 16) {
    let acc = v128.load(src + <usize>(x - r));
    for (let d = 1; d <= 2 * r; d++) {
      const v = v128.load(src + <usize>(x - r + d));
      acc = isMax ? i8x16.max_u(acc, v) : i8x16.min_u(acc, v);
    }
    v128.store(dst + <usize>x, acc);
  }
  for (; x < len; x++) store<u8>(dst + <usize>x, <u8>rowFilterAt(src, len, r, isMax, x));
}

@inline function rowFilterAt(src: usize, len: i32, r: i32, isMax: bool, x: i32): i32 {
  let m = isMax ? 0 : 255;
  const xb = min(len - 1, x + r);
  for (let k = max(0, x - r); k <= xb; k++) {
    const v = <i32>load<u8>(src + <usize>k);
    m = isMax ? max(m, v) : min(m, v);
  }
  return m;
}

/** Block plane dst = min (max when isMax) over block rows by - r .. by + r (clipped) of block plane src. */
function colFilter(src: usize, dst: usize, r: i32, isMax: bool): void {
  for (let by = 0; by < BH; by++) {
    const ya = max(0, by - r), yb = min(BH - 1, by + r);
    let x = 0;
    for (; x + 16 <= BW; x += 16) {
      let acc = v128.load(src + <usize>(ya * BW + x));
      for (let y = ya + 1; y <= yb; y++) {
        const v = v128.load(src + <usize>(y * BW + x));
        acc = isMax ? i8x16.max_u(acc, v) : i8x16.min_u(acc, v);
      }
      v128.store(dst + <usize>(by * BW + x), acc);
    }
    for (; x < BW; x++) {
      let m = isMax ? 0 : 255;
      for (let y = ya; y <= yb; y++) {
        const v = <i32>load<u8>(src + <usize>(y * BW + x));
        m = isMax ? max(m, v) : min(m, v);
      }
      store<u8>(dst + <usize>(by * BW + x), <u8>m);
    }
  }
}

/** Threshold for pixel (x, y): its block's local threshold, or t where the block is flat. */
@inline function effThr(x: i32, y: i32, t: i32): i32 {
  const e = <i32>load<u8>(blkP + <usize>(2 * BN + (y >> 4) * BW + (x >> 4)));
  return e == 0 ? t : e;
}

export function blockGridWidth(): i32 {
  return BW;
}

export function blockGridHeight(): i32 {
  return BH;
}

// ---- flood fill ----

/** When set, fills classify each pixel with its own block's threshold (effThr); else with the seed's. */
let fillUseMap: bool = false;

/** Whether pixel i at (x, y) is unlabelled this frame and on the fill's side of its threshold. */
@inline function qual(x: i32, y: i32, i: i32, thr: i32, dark: bool, useMap: bool): bool {
  if (lab(i) >= labelBase) return false;
  return (pix(i) < (useMap ? effThr(x, y, thr) : thr)) == dark;
}

/** 6 * (1^2 + ... + n^2), valid for every integer n (then sum over [a, b] = (P(b) - P(a - 1)) / 6). */
@inline function sumSq6(n: i64): i64 {
  return n * (n + 1) * (2 * n + 1);
}

/** Sum of x^2 for x in [a, b]: the exact division by 6 as a halving and a multiply by 3's inverse mod 2^64 (no i64 divide). */
@inline function sumSqRange(a: i64, b: i64): i64 {
  return ((sumSq6(b) - sumSq6(a - 1)) >> 1) * -6148914691236517205;
}

/**
 * Span flood fill of the 4-connected set of unlabelled pixels with (v < threshold) == dark from (sx, sy),
 * inside [cx0, cx1] x [cy0, cy1]; each pixel is classified when the fill first reaches it (the block's
 * local threshold with fillUseMap, else thr). Moments are summed relative to (rx, ry) in i64. With
 * stopAtBorder, a run touching the confining border or a count above maxCount sets fLeak and stops.
 * Returns the pixel count.
 */
// LOMASK + 16 k: lanes below k set (k = 0..16)
const LOMASK = memory.data<u8>([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255], 16);

@inline function loMask(k: i32): v128 {
  return v128.load(LOMASK + (<usize>k << 4));
}

/** Qualifying lanes (bit l = pixel c0 + l of the row at offset row) of an aligned 16-pixel chunk: unlabelled and on the fill's side of t. */
@inline function chunkQual(row: i32, c0: i32, t: i32, dark: bool): i32 {
  let q = i8x16.bitmask(i8x16.lt_u(v128.load(lumaP + <usize>(row + c0)), i8x16.splat(<i8>t)));
  if (!dark) q = ~q & 0xffff;
  return q & ~i8x16.bitmask(i8x16.eq(v128.load(labelP + <usize>(row + c0)), i8x16.splat(<i8>labelBase)));
}

function fill(sx: i32, sy: i32, thr: i32, dark: bool, label: i32, rx: i32, ry: i32,
  cx0: i32, cy0: i32, cx1: i32, cy1: i32, stopAtBorder: bool, maxCount: i32): i32 {
  const useMap = fillUseMap;
  let n = 0;
  let sX: i64 = 0, sY: i64 = 0, sXX: i64 = 0, sYY: i64 = 0, sXY: i64 = 0, sI: i64 = 0;
  let vsum = i32x4.splat(0);
  let x0 = sx, y0 = sy, x1 = sx, y1 = sy;
  let sp = 0;
  const cap = W * H;
  let visited = 0;
  const epochV = i8x16.splat(<i8>labelBase);
  fLeak = false;
  store<u32>(queueP, <u32>sx | (<u32>sy << 16));
  sp = 1;
  while (sp > 0) {
    sp--;
    const q = load<u32>(queueP + (<usize>sp << 2));
    const x = <i32>(q & 0xffff);
    const y = <i32>(q >> 16);
    const row = y * W;
    if (lab(row + x) >= labelBase) continue;
    // extend the run left and right, 16 pixels at a time, labelling as we go
    let si: i64 = <i64>pix(row + x);
    setLab(row + x, label);
    const tRow = blkP + <usize>(2 * BN + (y >> 4) * BW);
    let xl = x;
    while (xl > cx0) {
      const xs = xl - 1;
      const c0 = xs & ~15;
      const lane = xs - c0;
      let t = thr;
      if (useMap) {
        const e = <i32>load<u8>(tRow + <usize>(c0 >> 4));
        if (e != 0) t = e;
      }
      // lanes lo..lane qualify, lo - 1 does not (or is left of the window)
      const stop = ~chunkQual(row, c0, t, dark) & ((2 << lane) - 1);
      let lo = stop == 0 ? 0 : 32 - <i32>clz(stop);
      if (c0 + lo < cx0) lo = cx0 - c0;
      if (lo > lane) break;
      const rm = v128.andnot(loMask(lane + 1), loMask(lo));
      const lp = labelP + <usize>(row + c0);
      v128.store(lp, v128.bitselect(epochV, v128.load(lp), rm));
      vsum = i32x4.add(vsum, i32x4.extadd_pairwise_i16x8_u(i16x8.extadd_pairwise_i8x16_u(v128.and(v128.load(lumaP + <usize>(row + c0)), rm))));
      xl = c0 + lo;
      if (lo > 0) break;
    }
    let xr = x;
    while (xr < cx1) {
      const xs = xr + 1;
      const c0 = xs & ~15;
      const lane = xs - c0;
      let t = thr;
      if (useMap) {
        const e = <i32>load<u8>(tRow + <usize>(c0 >> 4));
        if (e != 0) t = e;
      }
      const qm = chunkQual(row, c0, t, dark) >> lane;
      let len = <i32>ctz(~qm);
      if (len > cx1 - xs + 1) len = cx1 - xs + 1;
      if (len <= 0) break;
      const rm = v128.andnot(loMask(lane + len), loMask(lane));
      const lp = labelP + <usize>(row + c0);
      v128.store(lp, v128.bitselect(epochV, v128.load(lp), rm));
      vsum = i32x4.add(vsum, i32x4.extadd_pairwise_i16x8_u(i16x8.extadd_pairwise_i8x16_u(v128.and(v128.load(lumaP + <usize>(row + c0)), rm))));
      xr = xs + len - 1;
      if (lane + len < 16) break;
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
    sI += si;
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
      const nrow = ny * W;
      const tnRow = blkP + <usize>(2 * BN + (ny >> 4) * BW);
      visited += xr - xl + 1;
      let prev = 0; // whether the pixel left of the chunk qualified (and is in range)
      for (let c0 = xl & ~15; c0 <= xr; c0 += 16) {
        let t = thr;
        if (useMap) {
          const e = <i32>load<u8>(tnRow + <usize>(c0 >> 4));
          if (e != 0) t = e;
        }
        let qm = chunkQual(nrow, c0, t, dark);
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
          store<u32>(queueP + (<usize>sp << 2), <u32>(c0 + l) | (<u32>ny << 16));
          sp++;
        }
      }
    }
  }
  sI += <i64>(i32x4.extract_lane(vsum, 0) + i32x4.extract_lane(vsum, 1) + i32x4.extract_lane(vsum, 2) + i32x4.extract_lane(vsum, 3));
  stAdd(ST_FILLED, n);
  stAdd(ST_VISITED, visited);
  fN = n;
  fSx = sX;
  fSy = sY;
  fSxx = sXX;
  fSyy = sYY;
  fSxy = sXY;
  fSI = sI;
  fX0 = x0;
  fY0 = y0;
  fX1 = x1;
  fY1 = y1;
  return n;
}

// ---- geometry helpers ----

let mCx: f64 = 0;
let mCy: f64 = 0;
let mA: f64 = 0;
let mB: f64 = 0;
let mAng: f64 = 0;

/** Ellipse from pixel moments (sums relative to (rx, ry)): centre, semi-axes 2*sqrt(eigenvalue), angle. */
function momentsEllipse(n: f64, sx: f64, sy: f64, sxx: f64, syy: f64, sxy: f64, rx: f64, ry: f64): void {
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

/** Distance from (ox, oy) along unit (dx, dy) to the boundary of the ellipse whose angle has cosine c and sine s (ox, oy assumed inside); -1 if none. */
@inline function rayEllipseCS(ox: f64, oy: f64, dx: f64, dy: f64, ecx: f64, ecy: f64, a: f64, b: f64, c: f64, s: f64): f64 {
  const px = ox - ecx;
  const py = oy - ecy;
  const pu = (px * c + py * s) / a;
  const pv = (-px * s + py * c) / b;
  const du = (dx * c + dy * s) / a;
  const dv = (-dx * s + dy * c) / b;
  const qa = du * du + dv * dv;
  const qb = 2 * (pu * du + pv * dv);
  const qc = pu * pu + pv * pv - 1;
  const disc = qb * qb - 4 * qa * qc;
  if (disc < 0) return -1;
  return (-qb + Math.sqrt(disc)) / (2 * qa);
}

/** Bilinear luma at (x, y) in the pixel-centre convention; -1 outside the frame. */
@inline function sample(x: f64, y: f64): f64 {
  const xf = Math.floor(x);
  const yf = Math.floor(y);
  const ix = <i32>xf;
  const iy = <i32>yf;
  if (ix < 0 || iy < 0 || ix >= W - 1 || iy >= H - 1) return -1;
  const fx = x - xf;
  const fy = y - yf;
  const p = lumaP + <usize>(iy * W + ix);
  const a = <f64>load<u8>(p);
  const b = <f64>load<u8>(p, 1);
  const c = <f64>load<u8>(p + <usize>W);
  const d = <f64>load<u8>(p + <usize>W, 1);
  const top = a + (b - a) * fx;
  const bot = c + (d - c) * fx;
  return top + (bot - top) * fy;
}

/** Step through the ray indices (coprime with raysN, about 0.38 of a turn) so that the first few rays processed point all around. */
let rayStride: i32 = 1;

function ensureRays(n: i32): void {
  if (n == raysN) return;
  for (let k = 0; k < n; k++) {
    const t = (2 * Math.PI * <f64>k) / <f64>n;
    store<f64>(scrP + S_COS + (<usize>k << 3), Math.cos(t));
    store<f64>(scrP + S_SIN + (<usize>k << 3), Math.sin(t));
  }
  raysN = n;
  let st = max(1, <i32>Math.round(0.382 * <f64>n));
  while (gcd(st, n) != 1) st++;
  rayStride = st;
}

function gcd(a: i32, b: i32): i32 {
  while (b != 0) {
    const t = a % b;
    a = b;
    b = t;
  }
  return a;
}

@inline function sf(off: i32, k: i32): f64 {
  return load<f64>(scrP + <usize>off + (<usize>k << 3));
}

@inline function ssf(off: i32, k: i32, v: f64): void {
  store<f64>(scrP + <usize>off + (<usize>k << 3), v);
}

let rsMin: f64 = 0;
let rsMax: f64 = 0;

/** Min and max (into rsMin / rsMax) of n >= 2 bilinear samples evenly spaced on the ray between r0 and r1; false if they leave the frame. */
function rayStats(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, n: i32): bool {
  const xa = ox + dx * r0, ya = oy + dy * r0, xb = ox + dx * r1, yb = oy + dy * r1;
  const lim = <f64>(W - 1);
  const limy = <f64>(H - 1);
  if (!(xa >= 0 && ya >= 0 && xb >= 0 && yb >= 0 && xa < lim && xb < lim && ya < limy && yb < limy)) return false;
  const st = (r1 - r0) / <f64>(n - 1);
  let xq = <i32>Math.round(xa * 65536.0), yq = <i32>Math.round(ya * 65536.0);
  const sxq = <i32>Math.round(dx * st * 65536.0), syq = <i32>Math.round(dy * st * 65536.0);
  const w = W;
  let mn: i64 = 0x7fffffffffff;
  let mx: i64 = -1;
  for (let j = 0; j < n; j++) {
    const fx = xq & 0xffff;
    const fy = <i64>(yq & 0xffff);
    const p = lumaP + <usize>((yq >> 16) * w + (xq >> 16));
    const a = <i32>load<u8>(p);
    const b = <i32>load<u8>(p, 1);
    const c = <i32>load<u8>(p + <usize>w);
    const d = <i32>load<u8>(p + <usize>w, 1);
    const top = (a << 16) + (b - a) * fx;
    const bot = (c << 16) + (d - c) * fx;
    const v = (<i64>top << 16) + <i64>(bot - top) * fy;
    if (v < mn) mn = v;
    if (v > mx) mx = v;
    xq += sxq;
    yq += syq;
  }
  rsMin = <f64>mn * (1.0 / 4294967296.0);
  rsMax = <f64>mx * (1.0 / 4294967296.0);
  return true;
}

/** Minimum of n samples evenly spaced on the ray between r0 and r1; -1 if any is outside the frame. */
@inline function rayMin(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, n: i32): f64 {
  return rayStats(ox, oy, dx, dy, r0, r1, n) ? rsMin : -1;
}

/** Maximum of n samples evenly spaced on the ray between r0 and r1 (their minimum goes to rayLastMin); -1 if any is outside the frame. */
let rayLastMin: f64 = 0;
@inline function rayMax(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, n: i32): f64 {
  if (!rayStats(ox, oy, dx, dy, r0, r1, n)) return -1;
  rayLastMin = rsMin;
  return rsMax;
}

let crossR: f64 = 0;
let crossS: f64 = 0;

/**
 * Finds where the luma along the ray (ox, oy) + r (dx, dy), r in [r0, r1], crosses level; rising = the
 * profile goes from below to above the level with increasing r. Picks the crossing nearest rGuess.
 * Also estimates the edge width (sigma of the gradient) around it into crossS. Returns false when none.
 */
function findCrossing(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, level: f64, rising: bool, rGuess: f64): bool {
  const step = 0.5;
  let best: f64 = -1;
  let bestD: f64 = 1e30;
  let r = r0;
  let prev = sample(ox + dx * r, oy + dy * r);
  if (prev < 0) return false;
  let fp = rising ? prev - level : level - prev;
  while (r < r1) {
    const rn = r + step;
    const v = sample(ox + dx * rn, oy + dy * rn);
    if (v < 0) return false;
    const fv = rising ? v - level : level - v;
    if (fp < 0 && fv >= 0) {
      const t = fp / (fp - fv);
      const rc = r + t * step;
      const d = Math.abs(rc - rGuess);
      if (d < bestD) {
        bestD = d;
        best = rc;
      }
    }
    fp = fv;
    r = rn;
  }
  if (best < 0) return false;
  crossR = best;
  return true;
}

// ---- sampled ray profiles ----

const PROF = memory.data(128 * 8);
let profN: i32 = 0;
let profR0: f64 = 0;
const PSTEP: f64 = 0.5;

/** Samples the ray (ox, oy) + r (dx, dy) for r = r0, r0 + 0.5, ... <= r1 (at most 128) into PROF; false if it leaves the frame. */
function profile(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64): bool {
  return profileStep(ox, oy, dx, dy, r0, r1, PSTEP);
}

let profStep: f64 = PSTEP;

/** profile() with a chosen sample spacing (px). */
function profileStep(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, step: f64): bool {
  let n = <i32>((r1 - r0) / step) + 1;
  if (n > 128) n = 128;
  if (n < 2) return false;
  const rl = r0 + step * <f64>(n - 1);
  const xa = ox + dx * r0, ya = oy + dy * r0, xb = ox + dx * rl, yb = oy + dy * rl;
  const lim = <f64>(W - 1);
  const limy = <f64>(H - 1);
  if (!(xa >= 0 && ya >= 0 && xb >= 0 && yb >= 0 && xa < lim && xb < lim && ya < limy && yb < limy)) return false;
  // both ends inside, so every sample is: bilinear without per-sample checks, positions in 16.16 fixed point
  let xq = <i32>Math.round(xa * 65536.0), yq = <i32>Math.round(ya * 65536.0);
  const sxq = <i32>Math.round(dx * step * 65536.0), syq = <i32>Math.round(dy * step * 65536.0);
  const w = W;
  for (let j = 0; j < n; j++) {
    const fx = xq & 0xffff;
    const fy = yq & 0xffff;
    const p = lumaP + <usize>((yq >> 16) * w + (xq >> 16));
    const a = <i32>load<u8>(p);
    const b = <i32>load<u8>(p, 1);
    const c = <i32>load<u8>(p + <usize>w);
    const d = <i32>load<u8>(p + <usize>w, 1);
    const top = (a << 16) + (b - a) * fx;
    const bot = (c << 16) + (d - c) * fx;
    store<f64>(PROF + (<usize>j << 3), (<f64>top + <f64>(bot - top) * (<f64>fy * (1.0 / 65536.0))) * (1.0 / 65536.0));
    xq += sxq;
    yq += syq;
  }
  profN = n;
  profR0 = r0;
  profStep = step;
  return true;
}

/** Crossing of level in PROF nearest rGuess (rising: from below to above with increasing r) into crossR. */
function profCross(level: f64, rising: bool, rGuess: f64): bool {
  let best: f64 = -1;
  let bestD: f64 = 1e30;
  let prev = load<f64>(PROF);
  let fp = rising ? prev - level : level - prev;
  for (let j = 1; j < profN; j++) {
    const v = load<f64>(PROF + (<usize>j << 3));
    const fv = rising ? v - level : level - v;
    if (fp < 0 && fv >= 0) {
      const rc = profR0 + profStep * (<f64>(j - 1) + fp / (fp - fv));
      const d = Math.abs(rc - rGuess);
      if (d < bestD) {
        bestD = d;
        best = rc;
      }
    }
    fp = fv;
  }
  if (best < 0) return false;
  crossR = best;
  return true;
}


// ---- tracked refinement profiles: 1 px samples in 16.16 fixed point ----

const PQ = memory.data(128 * 4);
let pqN: i32 = 0;
let pqR0: f64 = 0;
let pqLo: i32 = 0; // minimum over the profile's first third
let pqHi: i32 = 0; // maximum over its last third
let pqNeg: bool = false;
let pqOx: f64 = 0, pqOy: f64 = 0, pqDx: f64 = 0, pqDy: f64 = 0;

/** Bilinear luma at 16.16 position (xq, yq) as 16.16 grey (inside the frame). */
@inline function sampleQ(xq: i32, yq: i32): i32 {
  const fx = xq & 0xffff;
  const fy = <i64>(yq & 0xffff);
  const p = lumaP + <usize>((yq >> 16) * W + (xq >> 16));
  const a = <i32>load<u8>(p), b = <i32>load<u8>(p, 1), c = <i32>load<u8>(p + <usize>W), d = <i32>load<u8>(p + <usize>W, 1);
  const top = (a << 16) + (b - a) * fx;
  const bot = (c << 16) + (d - c) * fx;
  return top + <i32>((<i64>(bot - top) * fy) >> 16);
}

/**
 * Samples the ray (ox, oy) + r (dx, dy) at r = r0, r0 + 1, ... <= r1 (at most 128) into PQ as 16.16 grey,
 * negated when neg (a falling edge then rises), with pqLo / pqHi; false if the profile leaves the frame.
 */
function profileQ(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, neg: bool): bool {
  let n = <i32>(r1 - r0) + 1;
  if (n > 128) n = 128;
  if (n < 2) return false;
  const rl = r0 + <f64>(n - 1);
  const xa = ox + dx * r0, ya = oy + dy * r0, xb = ox + dx * rl, yb = oy + dy * rl;
  const lim = <f64>(W - 1);
  const limy = <f64>(H - 1);
  if (!(xa >= 0 && ya >= 0 && xb >= 0 && yb >= 0 && xa < lim && xb < lim && ya < limy && yb < limy)) return false;
  let xq = <i32>Math.round(xa * 65536.0), yq = <i32>Math.round(ya * 65536.0);
  const sxq = <i32>Math.round(dx * 65536.0), syq = <i32>Math.round(dy * 65536.0);
  const third = n / 3;
  let lo = 0x7fffffff, hi = -0x7fffffff;
  const sg = neg ? -1 : 0;
  // first third (minimum), middle, last third (maximum): no data-dependent branches
  let j = 0;
  for (; j <= third; j++) {
    const v = (sampleQ(xq, yq) ^ sg) - sg;
    store<i32>(PQ + (<usize>j << 2), v);
    lo = min(lo, v);
    xq += sxq;
    yq += syq;
  }
  for (; j < n - 1 - third; j++) {
    store<i32>(PQ + (<usize>j << 2), (sampleQ(xq, yq) ^ sg) - sg);
    xq += sxq;
    yq += syq;
  }
  for (; j < n; j++) {
    const v = (sampleQ(xq, yq) ^ sg) - sg;
    store<i32>(PQ + (<usize>j << 2), v);
    hi = max(hi, v);
    xq += sxq;
    yq += syq;
  }
  // (short profiles: the thirds overlap, and the loops above then left hi without the overlap's samples)
  if (n - 1 - third <= third) {
    hi = -0x7fffffff;
    for (let k = n - 1 - third; k < n; k++) hi = max(hi, load<i32>(PQ + (<usize>k << 2)));
  }
  pqN = n;
  pqR0 = r0;
  pqLo = lo;
  pqHi = hi;
  pqNeg = neg;
  pqOx = ox;
  pqOy = oy;
  pqDx = dx;
  pqDy = dy;
  return true;
}

/**
 * Rising crossing of level (16.16) in PQ nearest rGuess into crossR, then one more sample halfway across the
 * bracketing pixel so the crossing is interpolated over half a pixel (a straight line over a whole pixel is
 * off by up to ~0.05 px on a sharp, bilinearly sampled edge).
 */
function crossQ(level: i32, rGuess: f64): bool {
  let bestJ = -1;
  let best: f64 = 0;
  let bestD: f64 = 1e30;
  let fp = load<i32>(PQ) - level;
  for (let j = 1; j < pqN; j++) {
    const fv = load<i32>(PQ + (<usize>j << 2)) - level;
    if (fp < 0 && fv >= 0) {
      const rc = pqR0 + <f64>(j - 1) + <f64>fp / <f64>(fp - fv);
      const d = Math.abs(rc - rGuess);
      if (d < bestD) {
        bestD = d;
        best = rc;
        bestJ = j - 1;
      }
    }
    fp = fv;
  }
  if (bestJ < 0) return false;
  crossR = best;
  const j = bestJ;
  const rm = pqR0 + <f64>j + 0.5;
  let vm = sampleQ(<i32>((pqOx + pqDx * rm) * 65536.0 + 0.5), <i32>((pqOy + pqDy * rm) * 65536.0 + 0.5));
  if (pqNeg) vm = -vm;
  const f0 = load<i32>(PQ + (<usize>j << 2)) - level;
  const fm = vm - level;
  const f1 = load<i32>(PQ + (<usize>(j + 1) << 2)) - level;
  if (fm >= 0) crossR = pqR0 + <f64>j + 0.5 * (<f64>f0 / <f64>(f0 - fm));
  else if (f1 >= 0) crossR = rm + 0.5 * (<f64>fm / <f64>(fm - f1));
  return true;
}

// ---- ellipse fit: conic with A + C = 1, Sampson reweighting, robust rejection ----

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

/** k-th smallest of the first n values at S_TMP (quickselect; reorders them). */
function selectTmp(n: i32, k: i32): f64 {
  let lo = 0;
  let hi = n - 1;
  while (lo < hi) {
    const pv = sf(S_TMP, (lo + hi) >> 1);
    let i = lo;
    let j = hi;
    while (i <= j) {
      while (sf(S_TMP, i) < pv) i++;
      while (sf(S_TMP, j) > pv) j--;
      if (i <= j) {
        const t = sf(S_TMP, i);
        ssf(S_TMP, i, sf(S_TMP, j));
        ssf(S_TMP, j, t);
        i++;
        j--;
      }
    }
    if (k <= j) hi = j;
    else if (k >= i) lo = i;
    else break;
  }
  return sf(S_TMP, k);
}

/** Median (upper median for even n) of the first n values at S_TMP. */
function medianTmp(n: i32): f64 {
  if (n == 0) return 0;
  return selectTmp(n, n >> 1);
}

/**
 * Fits an ellipse to the n edge points at S_EX/S_EY whose S_EV flag is non-zero; flags become the inlier
 * set. Outputs eCx..eAng (pixels), eRms (px), eInl. Returns false on a degenerate fit.
 */
let fitIters = 4; // reweighting iterations (refineFast: 2, starting from an ellipse known to within a pixel)
let fitCutIters = 3; // iterations that recompute the robust cut from the residuals' median

function fitEllipse(n: i32, minResPx: f64): bool {
  let cnt = 0;
  let mx: f64 = 0, my: f64 = 0;
  for (let k = 0; k < n; k++) {
    if (sf(S_EV, k) > 0) {
      mx += sf(S_EX, k);
      my += sf(S_EY, k);
      cnt++;
    }
  }
  eValid = cnt;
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

// ---- ring refinement ----

let rawSim: f64 = 1;
let rRingLevel: f64 = 0; // mean ring / disc levels seen by the rays
let rDiscLevel: f64 = 0;
let rClipped: bool = false; // levels saturated on many rays: edges biased, ratio test relaxed
const INK_NEAR = memory.data(MAXRAYS);
let rCrowded: bool = false; // ink near the ring (within its radius of it) on two opposite sides: it may be a letter in a word
let rO_cx: f64 = 0, rO_cy: f64 = 0, rO_a: f64 = 0, rO_b: f64 = 0, rO_ang: f64 = 0, rO_rms: f64 = 0, rO_inl: f64 = 0;
let rI_cx: f64 = 0, rI_cy: f64 = 0, rI_a: f64 = 0, rI_b: f64 = 0, rI_ang: f64 = 0, rI_rms: f64 = 0, rI_inl: f64 = 0;

/**
 * Casts rays from the coarse centre; per ray, samples the disc, ring and paper levels and short profiles
 * across the inner and outer edges, finds the level crossings at (ring+paper)/2 and (ring+disc)/2, and
 * fits both ellipses; then corrects both for blur. Returns a rejection code (0 = ok).
 */
function refineRing(cx: f64, cy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64): i32 {
  const n = <i32>par(trackMode ? P_TRACK_RAYS : P_RAYS);
  ensureRays(n);
  const minC = par(P_MIN_CONTRAST) * 0.5;
  let nOut = 0;
  let nIn = 0;
  let lvN = 0;
  let ringSum: f64 = 0, discSum: f64 = 0;
  let sigN = 0;
  let dirty = 0;
  let crowded = false;
  // ink near the ring matters only to the small-ring allowance of the ratio test (r_in under 4 px)
  const checkNear = Math.sqrt(ia * ib) < 4.5;
  let clipped = 0;
  const oc = Math.cos(oang), os = Math.sin(oang), ic = Math.cos(iang), is = Math.sin(iang);
  // edge widths for the blur estimate: 16+ rays are plenty for its median (every other ray from 32 rays on)
  const sigMask = n >= 32 ? 1 : 0;
  for (let k = 0; k < n; k++) {
    const doSig = (k & sigMask) == 0;
    const dx = sf(S_COS, k);
    const dy = sf(S_SIN, k);
    ssf(S_EV, k, 0);
    ssf(S_ES, k, 0);
    const ro = rayEllipseCS(cx, cy, dx, dy, cx, cy, oa, ob, oc, os);
    const ri = rayEllipseCS(cx, cy, dx, dy, icx, icy, ia, ib, ic, is);
    if (ro <= 0 || ri <= 0 || ro - ri < 1.0) continue;
    const w = ro - ri;
    const ring = rayMin(cx, cy, dx, dy, ri + 0.3 * w, ri + 0.7 * w, 3);
    if (ring < 0) continue;
    const disc = rayMax(cx, cy, dx, dy, ri * 0.2, ri * 0.6, 3);
    if (disc >= 0) {
      ringSum += ring;
      discSum += disc;
      lvN++;
    }
    const po = Math.max(2.0, 0.4 * w);
    let paper = rayMax(cx, cy, dx, dy, ro + 1, ro + po, 4);
    // the paper margin just outside the ring must be clear (text next to a bold "o" is not)
    // (its window scales down on small rings, whose printed margin — 0.3 of the radius on our sheets — is only 2 px wide)
    // (not judged where the ring is under 6 px from the centre: its ~2 px margin is then mostly the blur of the ring's own edge and of the paper's)
    const mg = ro >= 6 ? rayMax(cx, cy, dx, dy, ro + Math.max(0.9, Math.min(1.2, 0.15 * ro)), ro + Math.max(1.3, 0.2 * ro), 5) : -1;
    // ink as dark as the ring itself there (a neighbouring letter is; a coloured robot body or a grey margin is not)
    if (mg >= 0 && rayLastMin - ring < 0.6 * (Math.max(paper, disc) - ring)) dirty++;
    if (checkNear) store<u8>(INK_NEAR + <usize>k, <u8>(rayMin(cx, cy, dx, dy, ro + Math.max(1.5, 0.25 * ro), ro + Math.max(3.0, 1.0 * ro), 8) >= 0 && rsMin - ring < 0.5 * (Math.max(paper, disc) - ring) ? 1 : 0));
    if (paper >= 250 || disc >= 250 || ring <= 3) clipped++;
    const hw = 2.0 + 0.1 * w;
    // outer edge
    if (paper >= 0) {
      if (disc > paper) paper = Math.min(disc, paper + 0.25 * (paper - ring));
      if (paper - ring >= minC && profile(cx, cy, dx, dy, Math.max(ri + 0.5 * w, ro - hw), ro + Math.min(hw, po))) {
        if (profCross(0.5 * (ring + paper), true, ro)) {
          const r50 = crossR;
          ssf(S_EX, k, cx + dx * r50);
          ssf(S_EY, k, cy + dy * r50);
          ssf(S_EV, k, 1);
          nOut++;
          if (doSig && profCross(ring + 0.2 * (paper - ring), true, r50)) {
            const r20 = crossR;
            if (profCross(ring + 0.8 * (paper - ring), true, r50) && crossR > r20) {
              ssf(S_ES2, sigN, crossR - r20);
              sigN++;
            }
          }
        }
      }
    }
    // inner edge (stored in S_ES as radius; coordinates recomputed below)
    if (disc >= 0 && disc - ring >= minC && profile(cx, cy, dx, dy, Math.max(ri * 0.3, ri - hw), Math.min(ri + hw, ri + 0.5 * w))) {
      if (profCross(0.5 * (ring + disc), false, ri)) {
        const r50 = crossR;
        ssf(S_ES, k, r50);
        nIn++;
        if (doSig && sigN < MAXRAYS && profCross(disc - 0.2 * (disc - ring), false, r50)) {
          const r20 = crossR;
          if (profCross(disc - 0.8 * (disc - ring), false, r50) && crossR > r20) {
            ssf(S_ES2, sigN, crossR - r20);
            sigN++;
          }
        }
      }
    }
  }
  // Ink on part of the surround is a letter's neighbours (text around an "o"); ink on nearly all of it is a printed
  // guide circle or a ring cut out to its edge on a dark body, which a marker may have.
  if (nOut >= (n >> 1) && <f64>dirty > par(P_MAX_DIRTY) * <f64>n && <f64>dirty < 0.75 * <f64>n) return 24;
  // crowded: ink on two roughly opposite sides (within 45 degrees of opposite), as the letters left and right of an "o"
  // have; a board's edge or a robot's body on one side is not
  for (let k = 0; k < n && !crowded && checkNear; k++) {
    if (load<u8>(INK_NEAR + <usize>k) == 0) continue;
    const span = n >> 3;
    for (let j = -span; j <= span; j++) {
      let q = k + (n >> 1) + j;
      q = q >= n ? q - n : q < 0 ? q + n : q;
      if (load<u8>(INK_NEAR + <usize>q) != 0) {
        crowded = true;
        break;
      }
    }
  }
  rCrowded = crowded;
  return fitBoth(n, nOut, nIn, lvN, ringSum, discSum, clipped, sigN, cx, cy, 1);
}

/** Shared end of refineRing / refineFast: fits the outer and inner edge points, corrects both for blur. */
function fitBoth(n: i32, nOut: i32, nIn: i32, lvN: i32, ringSum: f64, discSum: f64, clipped: i32, sigN: i32, cx: f64, cy: f64, innerStride: i32): i32 {
  rRingLevel = lvN > 0 ? ringSum / <f64>lvN : 0;
  rDiscLevel = lvN > 0 ? discSum / <f64>lvN : 0;
  if (nOut < (n >> 1)) return 20;
  rClipped = clipped * 3 > n;
  if (!fitEllipse(n, 0.3)) return 21;
  rO_cx = eCx;
  rO_cy = eCy;
  rO_a = eA;
  rO_b = eB;
  rO_ang = eAng;
  rO_rms = eRms;
  rO_inl = <f64>eInl / <f64>n;
  const nInner = n / innerStride;
  if (nIn < (nInner >> 1)) return 22;
  for (let k = 0; k < n; k++) {
    const r = sf(S_ES, k);
    ssf(S_EV, k, r > 0 ? 1.0 : 0.0);
    ssf(S_EX, k, cx + sf(S_COS, k) * r);
    ssf(S_EY, k, cy + sf(S_SIN, k) * r);
  }
  if (!fitEllipse(n, 0.3)) return 23;
  rI_cx = eCx;
  rI_cy = eCy;
  rI_a = eA;
  rI_b = eB;
  rI_ang = eAng;
  rI_rms = eRms;
  rI_inl = <f64>eInl / <f64>nInner;
  rawSim = innerRoundness(rO_a, rO_b, rO_ang, rI_a, rI_b, rI_ang);
  // blur: the 50% level set of a blurred convex edge moves inward by sigma^2 * curvature / 2
  eSigma = 0;
  if (sigN >= 8) {
    for (let k = 0; k < sigN; k++) ssf(S_TMP, k, sf(S_ES2, k));
    const sg = medianTmp(sigN) / 1.6832;
    eSigma = sg;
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

/** Sample spacing (px) of the tracked refinement's edge profiles. */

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
function refineFast(cx: f64, cy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64): i32 {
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
        if ((k & 3) == 0 && crossQ(lo + <i32>(0.2 * <f64>(hi - lo)), r50)) {
          const r20 = crossR;
          if (crossQ(lo + <i32>(0.8 * <f64>(hi - lo)), r50) && crossR > r20) {
            ssf(S_ES2, sigN, crossR - r20);
            sigN++;
          }
        }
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
        if ((k & 3) == 0 && crossQ(lo + <i32>(0.2 * <f64>(hi - lo)), r50)) {
          const r20 = crossR;
          if (crossQ(lo + <i32>(0.8 * <f64>(hi - lo)), r50) && crossR > r20) {
            ssf(S_ES2, sigN, crossR - r20);
            sigN++;
          }
        }
      }
    }
  }
  fitIters = 2;
  fitCutIters = 1;
  rCrowded = false;
  const code = fitBoth(n, nOut, nIn, lvN, ringSum, discSum, clipped, sigN, cx, cy, 2);
  fitIters = 4;
  fitCutIters = 3;
  return code;
}

/** b'/a' of the inner ellipse mapped by the affine map that turns the outer ellipse into a unit circle. */
function innerRoundness(oa: f64, ob: f64, oang: f64, ia: f64, ib: f64, iang: f64): f64 {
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

// ---- ring candidate ----

let confX0: i32 = 0;
let confY0: i32 = 0;
let confX1: i32 = 0;
let confY1: i32 = 0;

/** Code of the last rejection (-1: none since the last tryRing began). */
let lastRej: i32 = -1;

@inline function rejectIf(count: bool, code: i32): bool {
  if (count) stAdd(ST_REJ0 + code, 1);
  lastRej = code;
  return false;
}

@inline function reject(code: i32): bool {
  stAdd(ST_REJ0 + code, 1);
  lastRej = code;
  return false;
}

// ---- probes (a debugging aid): for each probe point, which test ended the segment nearest to it ----
// A probe record is PRF f64 at probeP: x, y, r (expected outer radius, px) in; match score, code (-1 = accepted,
// -2 = no segment), segment centroid x, y and radius (half the mean box side) out.
const PRF: i32 = 8;
let probeP: usize = 0;
let probeN: i32 = 0;
let segCx: f64 = 0, segCy: f64 = 0, segR: f64 = 0;

export function probeFields(): i32 {
  return PRF;
}

/** Sets n probe records at p (x, y, r filled in by the caller) and clears their answers; n = 0 switches probing off. */
export function setProbes(p: usize, n: i32): void {
  probeP = p;
  probeN = n;
  for (let k = 0; k < n; k++) {
    const q = p + (<usize>(k * PRF) << 3);
    store<f64>(q, 1e30, 24);
    store<f64>(q, -2, 32);
  }
}

/** Bit k set: probe k's own pixel was unlabelled before the current tryRing's dark fill (first 32 probes). */
let probeFree: u32 = 0;

function probePixelFree(k: i32): bool {
  const q = probeP + (<usize>(k * PRF) << 3);
  const x = <i32>Math.round(load<f64>(q)), y = <i32>Math.round(load<f64>(q, 8));
  return x >= 0 && y >= 0 && x < W && y < H && lab(y * W + x) < labelBase;
}

/**
 * Offers the segment last filled by tryRing (segCx, segCy, segR) with its outcome to every probe it is near. A dark
 * segment that swallowed the probe's own pixel (the centre of a white disc, taken for ink by a fill that leaked) is
 * the answer whatever its size: it is why nothing was found there.
 */
function probeOffer(code: i32): void {
  for (let k = 0; k < probeN; k++) {
    const q = probeP + (<usize>(k * PRF) << 3);
    const x = load<f64>(q), y = load<f64>(q, 8), r = Math.max(1.0, load<f64>(q, 16));
    const d = Math.sqrt((segCx - x) * (segCx - x) + (segCy - y) * (segCy - y));
    const swallowed = k < 32 && (probeFree & (1 << k)) != 0 && !probePixelFree(k);
    if (swallowed && load<f64>(q, 24) > -1) {
      probeAnswer(q, -1, code);
      continue;
    }
    if (d > r) continue;
    const score = d / r + Math.abs(Math.log(Math.max(0.5, segR) / r));
    if (score < load<f64>(q, 24)) probeAnswer(q, score, code);
  }
}

/** Writes the current segment as probe record q's answer, with its match score (-1: it swallowed the probe's pixel). */
@inline function probeAnswer(q: usize, score: f64, code: i32): void {
  store<f64>(q, score, 24);
  store<f64>(q, <f64>code, 32);
  store<f64>(q, segCx, 40);
  store<f64>(q, segCy, 48);
  store<f64>(q, segR, 56);
}

/** Fills the dark segment at (sx, sy) with threshold thr and, if it is a roundel, appends a record. */
function tryRing(sx: i32, sy: i32, thr: i32): bool {
  lastRej = -1;
  const ok = tryRingSegment(sx, sy, thr);
  if (probeN > 0) probeOffer(ok ? -1 : lastRej);
  return ok;
}

function tryRingSegment(sx: i32, sy: i32, thr: i32): bool {
  stAdd(ST_SEEDS, 1);
  const ringLabel = nextLabel++;
  if (probeN > 0) {
    probeFree = 0;
    for (let k = 0; k < min(probeN, 32); k++) if (probePixelFree(k)) probeFree |= 1 << k;
  }
  const nR = fill(sx, sy, thr, true, ringLabel, sx, sy, confX0, confY0, confX1, confY1, false, 0x7fffffff);
  if (probeN > 0) {
    segCx = <f64>sx + <f64>fSx / <f64>nR;
    segCy = <f64>sy + <f64>fSy / <f64>nR;
    segR = 0.25 * <f64>(fX1 - fX0 + fY1 - fY0 + 2);
  }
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
  if (lab(ci) >= labelBase || pix(ci) < (fillUseMap ? effThr(ix, iy, thr) : thr)) return reject(3);
  stAdd(ST_CAND, 1);
  const discLabel = nextLabel++;
  const nD = fill(ix, iy, thr, false, discLabel, sx, sy, bx0, by0, bx1, by1, true, nR);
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
function isDuplicate(cx: f64, cy: f64, a: f64): bool {
  for (let r = 0; r < resCount; r++) {
    const p = resP + (<usize>(r * RF) << 3);
    const dx = load<f64>(p) - cx, dy = load<f64>(p, 8) - cy;
    const ra = load<f64>(p, 16) / a;
    if (dx * dx + dy * dy < (0.2 * a + 1) * (0.2 * a + 1) && ra > 0.7 && ra < 1.4) return true;
  }
  return false;
}

/** How much thinner than expected (log of the diameter ratio) a ring may read, beyond the fit's noise: ink spread on a resolved ring, little more than the blur correction's residual on a small one. */
function thinnerAllowance(ri: f64, bl: f64): f64 {
  const base = par(P_RATIO_TOL) * (rClipped ? 1.5 : 1);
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
  if (rClipped) return 1.5 * base;
  if (ri >= 4) return 0.7 * base;
  if (rCrowded) return 0;
  const core = Math.min(1.0, Math.max(0.0, ((discB - ringB) / Math.max(1.0, discB) - 0.4) / 0.3));
  return 0.25 * base + 0.5 * Math.min(bl, 0.4) * core;
}

/** Refined tests on the rO_/rI_ ellipses; appends the record when they pass. countRej: record rejections in the stats. */
function acceptRefined(nR: f64, nD: f64, ringB: f64, discB: f64, thr: i32, bx0: i32, by0: i32, bx1: i32, by1: i32,
  ocx: f64, ocy: f64, ringLabel: i32, countRej: bool): bool {
  const expect = par(P_RATIO);
  // refined checks
  const minInl = par(P_MIN_INLIERS);
  if (rO_inl < minInl) return rejectIf(countRej, 10);
  if (rI_inl < minInl) return rejectIf(countRej, 11);
  const ro = Math.sqrt(rO_a * rO_b);
  const ri = Math.sqrt(rI_a * rI_b);
  const maxRms = par(P_MAX_RMS);
  if (rO_rms > maxRms * ro + 0.15) return rejectIf(countRej, 12);
  if (rI_rms > maxRms * ri + 0.15) return rejectIf(countRej, 13);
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
  const noise = 3 * Math.sqrt((rO_rms * rO_rms) / (nInO * ro * ro) + (rI_rms * rI_rms) / (nInI * ri * ri)) + 0.1 / ri;
  const tolR = noise + (lerr < 0 ? thinnerAllowance(ri, bl) : thickerAllowance(ri, bl, ringB, discB));
  if (rerr > tolR) return rejectIf(countRej, 14);
  // A ring blurred by more than an eighth of its radius that is still barely darker than its disc is a blurred round
  // letter or stroke, not a print: a printed ring (0.59 of the radius wide) keeps its dark core under that blur. Every
  // such marker in the evaluation sets is at least 60 grey levels and 0.54 of the disc's brightness darker than its
  // disc; the blurred letters that passed every other test were 20-80 levels and 0.14-0.44 of it, blurred by 0.15-0.17
  // of their radius.
  const ringContrast = discB - ringB;
  if (eSigma > 0.12 * ro && ringContrast < 1.5 * par(P_MIN_CONTRAST)) return rejectIf(countRej, 26);
  if (eSigma > 0.14 * ro && ringContrast < 0.4 * discB) return rejectIf(countRej, 26);
  const concR = Math.sqrt((rI_cx - rO_cx) * (rI_cx - rO_cx) + (rI_cy - rO_cy) * (rI_cy - rO_cy));
  if (concR > par(P_CONC_TOL) * rO_a + 0.5) return rejectIf(countRej, 15);
  // shapes should agree: similar axis ratio
  const eo = rO_b / rO_a;
  const ei = rI_b / rI_a;
  // the inner ellipse seen in the outer ellipse's unit-circle frame should be a circle
  const similar = innerRoundness(rO_a, rO_b, rO_ang, rI_a, rI_b, rI_ang);
  // projected concentric circles: mapped into the outer ellipse's unit-circle frame, the inner edge is
  // a circle (a bold "o" of constant stroke width is not); judged before the blur correction
  if (1 - rawSim > (rClipped ? 0.1 : 0.015) + 0.25 / ri) return rejectIf(countRej, 16);
  const sRatio = 1 - rerr / tolR;
  const sFit = Math.max(0.0, 1 - (rO_rms / (maxRms * ro + 0.15) + rI_rms / (maxRms * ri + 0.15)) * 0.5);
  const sInl = Math.min(rO_inl, rI_inl);
  const sConc = Math.max(0.0, 1 - concR / (par(P_CONC_TOL) * rO_a + 0.5));
  const score = Math.pow(Math.max(1e-6, sRatio * sFit * sInl * sConc), 0.25);
  if (score < par(P_MIN_SCORE)) return rejectIf(countRej, 17);
  if (resCount >= resCap) return rejectIf(countRej, 18);
  const p = resP + (<usize>(resCount * RF) << 3);
  store<f64>(p, rO_cx);
  store<f64>(p, rO_cy, 8);
  store<f64>(p, rO_a, 16);
  store<f64>(p, rO_b, 24);
  store<f64>(p, rO_ang, 32);
  store<f64>(p, rI_cx, 40);
  store<f64>(p, rI_cy, 48);
  store<f64>(p, rI_a, 56);
  store<f64>(p, rI_b, 64);
  store<f64>(p, rI_ang, 72);
  store<f64>(p, nR, 80);
  store<f64>(p, nD, 88);
  store<f64>(p, ringB, 96);
  store<f64>(p, discB, 104);
  store<f64>(p, <f64>thr, 112);
  store<f64>(p, score, 120);
  store<f64>(p, <f64>bx0, 128);
  store<f64>(p, <f64>by0, 136);
  store<f64>(p, <f64>bx1, 144);
  store<f64>(p, <f64>by1, 152);
  store<f64>(p, rO_inl, 160);
  store<f64>(p, rI_inl, 168);
  store<f64>(p, rO_rms, 176);
  store<f64>(p, rI_rms, 184);
  store<f64>(p, rr, 192);
  store<f64>(p, ocx, 200);
  store<f64>(p, ocy, 208);
  store<f64>(p, <f64>ringLabel, 216);
  store<f64>(p, eSigma, 224);
  store<f64>(p, similar, 232);
  store<f64>(p, rawSim, 240);
  resCount++;
  stAdd(ST_ACCEPT, 1);
  return true;
}

// ---- scans ----

/** Row step of the full scan's seed rows (at most 4: see scanFull). */
const SEED_ROWS: i32 = 4;

/** Full-frame ring scan with the local threshold map (blockStats must have run). Returns records added. */
export function scanFull(): i32 {
  const start = resCount;
  fillUseMap = true;
  trackMode = false;
  confX0 = 0;
  confY0 = 0;
  confX1 = W - 1;
  confY1 = H - 1;
  const minC = structureContrast;
  const fullBW = W >> 4;
  // Seeds on every SEED_ROWS-th row only: a ring spans at least 5 rows (tryRing's box test), so one of them
  // is a seed row, and whichever of its pixels seeds the fill, the segment is the same set (each pixel is
  // classified by its own block). Segments shorter than that (most texture specks) are then seeded
  // only when they touch a seed row. Seeds start only in blocks with structure (not noise), block by block, the
  // darkest threshold first (a counting sort): a ring printed on a grey sheet held against a white wall is filled at
  // the ring's own threshold before a fill from the sheet's edge, whose threshold takes the sheet for ink, can swallow
  // it; the blocks that take their seed's threshold come last, at their own midpoint. The order is the same in every
  // orientation of the frame but for ties.
  const n = sortSeedBlocks(minC);
  const list = seedListP;
  for (let k = 0; k < n; k++) {
    const b = <i32>load<u32>(list + (<usize>k << 2));
    const te = <i32>load<u8>(bp(2, b));
    const t = te != 0 ? te : <i32>load<u8>(bp(4, b));
    const by = b / BW, bx = b - by * BW;
    const x0 = bx << 4;
    const y1 = min(H, (by << 4) + 16);
    for (let y = by << 4; y < y1; y += SEED_ROWS) {
      const row = y * W;
      let m: i32;
      if (bx < fullBW) {
        m = i8x16.bitmask(i8x16.lt_u(v128.load(lumaP + <usize>(row + x0)), i8x16.splat(<i8>t)));
        if (m != 0) m &= ~i8x16.bitmask(i8x16.eq(v128.load(labelP + <usize>(row + x0)), i8x16.splat(<i8>labelBase)));
      } else {
        m = 0;
        for (let x = x0; x < W; x++) if (pix(row + x) < t) m |= 1 << (x - x0);
      }
      if (!trySeeds(m, x0, y, t)) return resCount - start;
    }
  }
  return resCount - start;
}

/**
 * Lists (u32 at seedListP) the blocks whose contrast reaches minC, ordered by their
 * seed threshold: blocks with their own threshold first, then those that take their seed's (by their own midpoint);
 * ties in block order. Returns how many.
 */
function sortSeedBlocks(minC: i32): i32 {
  const hist = scrP + S_HIST;
  memory.fill(hist, 0, 513 * 4);
  for (let b = 0; b < BN; b++) {
    if (<i32>load<u8>(bp(5, b)) < minC) continue;
    const key = seedKey(b);
    store<i32>(hist + (<usize>(key + 1) << 2), load<i32>(hist + (<usize>(key + 1) << 2)) + 1);
  }
  for (let k = 1; k <= 512; k++) store<i32>(hist + (<usize>k << 2), load<i32>(hist + (<usize>k << 2)) + load<i32>(hist + (<usize>(k - 1) << 2)));
  const n = load<i32>(hist + (512 << 2));
  for (let b = 0; b < BN; b++) {
    if (<i32>load<u8>(bp(5, b)) < minC) continue;
    const key = seedKey(b);
    const at = load<i32>(hist + (<usize>key << 2));
    store<u32>(seedListP + (<usize>at << 2), <u32>b);
    store<i32>(hist + (<usize>key << 2), at + 1);
  }
  return n;
}

@inline function seedKey(b: i32): i32 {
  const te = <i32>load<u8>(bp(2, b));
  return te != 0 ? te : 256 + <i32>load<u8>(bp(4, b));
}

/** Whether the dark seed (x, y) is a 1-pixel segment (no 4-neighbour qualifies as fill() would judge it): the common noise speck. */
@inline function isolatedSpeck(x: i32, y: i32, t: i32): bool {
  const useMap = fillUseMap;
  const row = y * W;
  if (x > confX0 && qual(x - 1, y, row + x - 1, t, true, useMap)) return false;
  if (x < confX1 && qual(x + 1, y, row + x + 1, t, true, useMap)) return false;
  if (y > confY0 && qual(x, y - 1, row - W + x, t, true, useMap)) return false;
  if (y < confY1 && qual(x, y + 1, row + W + x, t, true, useMap)) return false;
  return true;
}

/** Tries each unlabelled pixel of the seed mask m (bit i = column x0 + i of row y) as a ring at threshold t; false once the results are full. */
@inline function trySeeds(m: i32, x0: i32, y: i32, t: i32): bool {
  const row = y * W;
  while (m != 0) {
    const i = ctz(m);
    m &= m - 1;
    const x = x0 + i;
    if (lab(row + x) >= labelBase) continue;
    if (isolatedSpeck(x, y, t)) {
      // what tryRing would do (fill one pixel, reject as too small), without the fill
      setLab(row + x, 0);
      nextLabel++;
      stAdd(ST_SEEDS, 1);
      stAdd(ST_FILLED, 1);
      stAdd(ST_VISITED, 3 + (y > confY0 ? 1 : 0) + (y < confY1 ? 1 : 0));
      reject(0);
      continue;
    }
    tryRing(x, y, t);
    if (resCount >= resCap) return false;
  }
  return true;
}

/** Clamps a tracked target's window to the frame into confX0..confY1 and confines this search's fills to it (one threshold, tracked refinement). */
function confineToWindow(x0: i32, y0: i32, x1: i32, y1: i32): void {
  confX0 = max(0, x0);
  confY0 = max(0, y0);
  confX1 = min(W - 1, x1);
  confY1 = min(H - 1, y1);
  fillUseMap = false;
  trackMode = true;
}

/** Ring scan of the rectangle [x0, x1] x [y0, y1] with one threshold (tracked target). Returns records added. */
export function searchRegion(x0: i32, y0: i32, x1: i32, y1: i32, thr: i32): i32 {
  const start = resCount;
  confineToWindow(x0, y0, x1, y1);
  const tv = i8x16.splat(<i8>thr);
  for (let y = confY0; y <= confY1; y++) {
    const row = y * W;
    for (let x = confX0; x <= confX1; x += 16) {
      let m = i8x16.bitmask(i8x16.lt_u(v128.load(lumaP + <usize>(row + x)), tv));
      const rem = confX1 - x + 1;
      if (rem < 16) m &= (1 << rem) - 1;
      if (!trySeeds(m, x, y, thr)) return resCount - start;
    }
  }
  return resCount - start;
}

/**
 * Tracked target: walks from its last centre (cx, cy) up, down, left and right for at most reach pixels
 * to the first pixel darker than thr and tries it as a ring seed, fills confined to [x0, x1] x [y0, y1].
 * Returns records added (0 or 1).
 */
export function searchTrack(cx: f64, cy: f64, reach: i32, x0: i32, y0: i32, x1: i32, y1: i32, thr: i32): i32 {
  confineToWindow(x0, y0, x1, y1);
  x0 = confX0;
  y0 = confY0;
  x1 = confX1;
  y1 = confY1;
  if (resCount >= resCap || x0 >= x1 || y0 >= y1) return 0;
  const ix = <i32>Math.round(cx);
  const iy = <i32>Math.round(cy);
  if (ix < x0 || ix > x1 || iy < y0 || iy > y1) return 0;
  const start = resCount;
  for (let d = 0; d < 4; d++) {
    const sx = d == 2 ? -1 : d == 3 ? 1 : 0;
    const sy = d == 0 ? -1 : d == 1 ? 1 : 0;
    let x = ix, y = iy;
    for (let k = 0; k <= reach; k++) {
      if (x < x0 || x > x1 || y < y0 || y > y1) break;
      const i = y * W + x;
      if (lab(i) >= labelBase) break;
      if (pix(i) < thr) {
        if (tryRing(x, y, thr)) return resCount - start;
        break;
      }
      x += sx;
      y += sy;
    }
  }
  return resCount - start;
}

/**
 * Tracked target, fast path: refines straight from last frame's outer and inner ellipses (no fills, nothing
 * labelled) and applies the refined tests. Returns records added (0 or 1); on 0 the caller falls back to
 * searchTrack. Full scans skip the ring again through isDuplicate.
 */
export function trackFast(ocx: f64, ocy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64, thr: i32): i32 {
  if (resCount >= resCap) return 0;
  if (!(ob > 2) || !(ib > 1) || ocx - oa < 2 || ocy - oa < 2 || ocx + oa > <f64>(W - 3) || ocy + oa > <f64>(H - 3)) return 0;
  if (isDuplicate(ocx, ocy, oa)) return 0;
  trackMode = true;
  if (refineFast(ocx, ocy, oa, ob, oang, icx, icy, ia, ib, iang) != 0) return 0;
  // the ellipse may not have moved far from the prediction (else the short profiles saw the wrong edges)
  let dc = Math.sqrt((rO_cx - ocx) * (rO_cx - ocx) + (rO_cy - ocy) * (rO_cy - ocy));
  if (dc > 0.1 * oa + 1.5 || Math.abs(rO_a / oa - 1) > 0.15 || Math.abs(rO_b / ob - 1) > 0.15) return 0;
  if (dc > 0.5) {
    stAdd(ST_FAST_REFIT, 1);
    // the prediction was off by more than half a pixel: the profiles' ends may have reached into the edges,
    // so sample again around the refined ellipses
    const dx = rI_cx - rO_cx, dy = rI_cy - rO_cy;
    const ncx = rO_cx, ncy = rO_cy, na = rO_a, nb = rO_b, nang = rO_ang, nia = rI_a, nib = rI_b, niang = rI_ang;
    if (refineFast(ncx, ncy, na, nb, nang, ncx + dx, ncy + dy, nia, nib, niang) != 0) return 0;
    dc = Math.sqrt((rO_cx - ocx) * (rO_cx - ocx) + (rO_cy - ocy) * (rO_cy - ocy));
    if (dc > 0.1 * oa + 1.5 || Math.abs(rO_a / oa - 1) > 0.15 || Math.abs(rO_b / ob - 1) > 0.15) return 0;
  }
  const nD = Math.PI * rI_a * rI_b;
  const nR = Math.PI * rO_a * rO_b - nD;
  const ex = Math.sqrt(rO_a * rO_a * Math.cos(rO_ang) * Math.cos(rO_ang) + rO_b * rO_b * Math.sin(rO_ang) * Math.sin(rO_ang));
  const ey = Math.sqrt(rO_a * rO_a * Math.sin(rO_ang) * Math.sin(rO_ang) + rO_b * rO_b * Math.cos(rO_ang) * Math.cos(rO_ang));
  const bx0 = <i32>Math.floor(rO_cx - ex + 0.5), by0 = <i32>Math.floor(rO_cy - ey + 0.5);
  const bx1 = <i32>Math.floor(rO_cx + ex + 0.5), by1 = <i32>Math.floor(rO_cy + ey + 0.5);
  if (!acceptRefined(Math.round(nR), Math.round(nD), rRingLevel, rDiscLevel, thr, bx0, by0, bx1, by1, ocx, ocy, 0, false)) return 0;
  stAdd(ST_FAST_OK, 1);
  return 1;
}

/**
 * From pixel (x, y) inside the disc (not darker than thr), steps by (sx, sy) over the bright disc and the
 * dark ring and returns the distance to the ring's outer edge, where the luma rises back through thr
 * (interpolated); -1 when the start is dark or the edge is not within maxSteps inside the frame.
 */
function walkToOuterEdge(x: i32, y: i32, sx: i32, sy: i32, maxSteps: i32, thr: i32): f64 {
  if (x < 0 || y < 0 || x >= W || y >= H || pix(y * W + x) < thr) return -1;
  let inRing = false;
  let prev = pix(y * W + x);
  for (let k = 1; k <= maxSteps; k++) {
    x += sx;
    y += sy;
    if (x < 0 || y < 0 || x >= W || y >= H) return -1;
    const v = pix(y * W + x);
    if (!inRing) {
      if (v < thr) inRing = true;
    } else if (v >= thr) {
      return <f64>(k - 1) + <f64>(thr - prev) / <f64>(v - prev);
    }
    prev = v;
  }
  return -1;
}

/**
 * Tracked target the fast path missed (it moved further than its prediction allows): estimates the centre
 * from the midpoints of a horizontal and a vertical chord of the outer edge at threshold thr, through the
 * predicted centre (which must still lie in the white disc), using the last outer ellipse's shape, then runs
 * trackFast from there. Returns records added (0 or 1).
 */
export function trackRecentre(ocx: f64, ocy: f64, oa: f64, ob: f64, oang: f64, icx: f64, icy: f64, ia: f64, ib: f64, iang: f64, thr: i32): i32 {
  if (resCount >= resCap || !(ob > 2) || !(ib > 1)) return 0;
  const reach = <i32>Math.ceil(1.6 * oa) + 2;
  const ix = <i32>Math.round(ocx), iy = <i32>Math.round(ocy);
  const l = walkToOuterEdge(ix, iy, -1, 0, reach, thr);
  const r = walkToOuterEdge(ix, iy, 1, 0, reach, thr);
  if (l < 0 || r < 0) return 0;
  const mx = <f64>ix + 0.5 * (r - l);
  const jx = <i32>Math.round(mx);
  const u = walkToOuterEdge(jx, iy, 0, -1, reach, thr);
  const d = walkToOuterEdge(jx, iy, 0, 1, reach, thr);
  if (u < 0 || d < 0) return 0;
  const my = <f64>iy + 0.5 * (d - u);
  // midpoints of chords of the conic P dx^2 + 2 Q dx dy + R dy^2 = 1 about (cx, cy): horizontal ones lie on
  // x = cx - (Q / P)(y - cy), vertical ones on y = cy - (Q / R)(x - cx); solve both for the centre
  const c = Math.cos(oang), s = Math.sin(oang);
  const ka = 1 / (oa * oa), kb = 1 / (ob * ob);
  const P = c * c * ka + s * s * kb, Q = c * s * (ka - kb), R = s * s * ka + c * c * kb;
  const g = Q / P, h = Q / R;
  // cx + g cy = mx + g iy ; h cx + cy = my + h jx
  const e1 = mx + g * <f64>iy, e2 = my + h * <f64>jx;
  const det = 1 - g * h;
  if (!(det > 0.05)) return 0;
  const cx = (e1 - g * e2) / det, cy = (e2 - h * e1) / det;
  const dx = cx - ocx, dy = cy - ocy;
  if (dx * dx + dy * dy > 0.25 * oa * oa) return 0;
  return trackFast(cx, cy, oa, ob, oang, icx + dx, icy + dy, ia, ib, iang, thr);
}

// ---- blobs (calibration dots) ----

/** Refines a dark blob's boundary by rays + ellipse fit; returns true and sets eCx.. on success. */
function refineBlob(cx: f64, cy: f64, a: f64, b: f64, ang: f64): bool {
  const n = 48;
  ensureRays(n);
  const minC = par(P_MIN_CONTRAST) * 0.5;
  const ac = Math.cos(ang), as = Math.sin(ang);
  let cnt = 0;
  for (let k = 0; k < n; k++) {
    const dx = sf(S_COS, k);
    const dy = sf(S_SIN, k);
    ssf(S_EV, k, 0);
    const re = rayEllipseCS(cx, cy, dx, dy, cx, cy, a, b, ac, as);
    if (re <= 0) continue;
    const inside = 0.5 * (sample(cx + dx * re * 0.2, cy + dy * re * 0.2) + sample(cx + dx * re * 0.4, cy + dy * re * 0.4));
    const po = Math.max(2.0, 0.5 * re);
    const o1 = sample(cx + dx * (re + po), cy + dy * (re + po));
    const o2 = sample(cx + dx * (re + po + 0.5), cy + dy * (re + po + 0.5));
    if (o1 < 0 || o2 < 0 || inside < 0) continue;
    const outside = 0.5 * (o1 + o2);
    if (outside - inside < minC) continue;
    if (!findCrossing(cx, cy, dx, dy, re * 0.5, re + po, 0.5 * (inside + outside), true, re)) continue;
    ssf(S_EX, k, cx + dx * crossR);
    ssf(S_EY, k, cy + dy * crossR);
    ssf(S_EV, k, 1);
    cnt++;
  }
  raysN = n;
  if (cnt < 24) return false;
  if (!fitEllipse(n, 0.3)) return false;
  if (eInl < 30) return false;
  const r = Math.sqrt(eA * eB);
  if (eRms > 0.1 * r + 0.3) return false;
  return true;
}

function tryBlob(sx: i32, sy: i32, thr: i32, minPix: i32, maxPix: i32): void {
  const label = nextLabel++;
  const n = fill(sx, sy, thr, true, label, sx, sy, 0, 0, W - 1, H - 1, false, 0x7fffffff);
  if (n < minPix || n > maxPix) return;
  if (blobCount >= blobCap) return;
  momentsEllipse(<f64>n, <f64>fSx, <f64>fSy, <f64>fSxx, <f64>fSyy, <f64>fSxy, <f64>sx, <f64>sy);
  const x0 = fX0, y0 = fY0, x1 = fX1, y1 = fY1;
  const mean = <f64>fSI / <f64>n;
  if (<f64>thr - mean < 0.5 * par(P_MIN_CONTRAST)) return; // noise cluster in a flat region
  let cx = mCx, cy = mCy, a = mA, b = mB, ang = mAng;
  let refined: f64 = 0;
  if (n >= 12 && mB > 1.5 && refineBlob(mCx, mCy, mA, mB, mAng)) {
    cx = eCx;
    cy = eCy;
    a = eA;
    b = eB;
    ang = eAng;
    refined = 1;
  }
  const p = blobP + (<usize>(blobCount * BF) << 3);
  store<f64>(p, cx);
  store<f64>(p, cy, 8);
  store<f64>(p, <f64>n, 16);
  store<f64>(p, a, 24);
  store<f64>(p, b, 32);
  store<f64>(p, ang, 40);
  store<f64>(p, mean, 48);
  store<f64>(p, <f64>x0, 56);
  store<f64>(p, <f64>y0, 64);
  store<f64>(p, <f64>x1, 72);
  store<f64>(p, <f64>y1, 80);
  store<f64>(p, refined, 88);
  store<f64>(p, <f64>thr, 96);
  blobCount++;
}

/** Finds dark blobs: local threshold map when thr < 0 (blockStats must have run), else the global threshold. */
export function scanBlobs(thr: i32, minPix: i32, maxPix: i32): i32 {
  fillUseMap = thr < 0;
  const minC = <i32>par(P_MIN_CONTRAST);
  const fullBW = W >> 4;
  for (let y = 0; y < H; y++) {
    const by = y >> 4;
    const row = y * W;
    for (let bx = 0; bx < BW; bx++) {
      let t = thr;
      if (thr < 0) {
        const b = by * BW + bx;
        if (<i32>load<u8>(bp(5, b)) < minC) continue;
        t = <i32>load<u8>(bp(4, b));
      }
      const x0 = bx << 4;
      let m: i32;
      if (bx < fullBW) {
        m = i8x16.bitmask(i8x16.lt_u(v128.load(lumaP + <usize>(row + x0)), i8x16.splat(<i8>t)));
      } else {
        m = 0;
        for (let x = x0; x < W; x++) if (pix(row + x) < t) m |= 1 << (x - x0);
      }
      while (m != 0) {
        const i = ctz(m);
        m &= m - 1;
        const x = x0 + i;
        if (lab(row + x) >= labelBase) continue;
        tryBlob(x, y, t, minPix, maxPix);
        if (blobCount >= blobCap) return blobCount;
      }
    }
  }
  return blobCount;
}

export function statsPtr(): usize {
  return scrP + S_STATS;
}
