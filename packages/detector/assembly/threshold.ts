// Local threshold map: per 16x16 block min / max (v128), min / max over the (2r+1)^2 block neighbourhood,
// threshold = (min+max)/2 and contrast = max-min; the frame's noise floor; which blocks keep their own threshold.

import { P_BLOCK_RADIUS, P_MIN_CONTRAST } from '../src/layout';
import { BH, BN, BW, H, W, blkP, bp, lumaP, par, pix, S_HIST, scrP } from './memory';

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

// block planes: 0 min, 1 max, 2 tmp min, 3 tmp max, 4 threshold, 5 contrast, 6 the block's own max - min, 7 its own min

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
      const bmin = <u8>hmin(mn);
      store<u8>(bp(0, b), bmin);
      store<u8>(bp(7, b), bmin);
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
      store<u8>(bp(7, b), <u8>mn);
      store<u8>(bp(1, b), <u8>mx);
    }
  }
  measureNoiseFloor();
  // plane 6: the block's own contrast (max - min of its 16x16 pixels; the full scan seeds a flat block only from it)
  {
    let i = 0;
    for (; i + 16 <= BN; i += 16) v128.store(bp(6, i), i8x16.sub(v128.load(bp(1, i)), v128.load(bp(0, i))));
    for (; i < BN; i++) store<u8>(bp(6, i), <u8>(<i32>load<u8>(bp(1, i)) - <i32>load<u8>(bp(0, i))));
  }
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

/** Noise floor of this frame: the 10th percentile of the raw 16x16 blocks' max - min (a tenth of a scene's blocks are plain even in a frame full of markers). */
let noiseFloor: i32 = 0;
/** The contrast from which a block holds structure, not noise: max(minContrast, min(64, 2 x noiseFloor)); seeds start only there. */
export let structureContrast: i32 = 0;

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
@inline export function effThr(x: i32, y: i32, t: i32): i32 {
  const e = <i32>load<u8>(blkP + <usize>(2 * BN + (y >> 4) * BW + (x >> 4)));
  return e == 0 ? t : e;
}
