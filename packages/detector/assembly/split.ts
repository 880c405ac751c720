// The grey level that splits a merged dark segment into its dark core and what it merged with (a ring cut out on a
// grey robot body, laid on a floor, touching clutter): a sampled histogram of the segment's pixels and the
// intermeans (Ridler-Calvard) threshold from its darkest level up; and the seeds below it on the scan's seed rows.

import { ST_FILLED } from '../src/layout';
import { BN, BW, S_ES, S_HIST, S_HIST4, S_TMP, W, blkP, bp, lab, lumaP, labelP, pix, scrP, stAt } from './memory';

/** Samples below the split (scaled to pixels: every other pixel of every 8th row) the last darkSplit saw. */
export let splitDarkPixels: f64 = 0;

// darkSplit's histogram: cumulative counts (i32 at S_HIST, by grey level), sums and squares (f64 at S_TMP, S_ES, from lo)
let hLo: i32 = 0;
// the classes of the last intermeans / classes call: count, mean and spread of the dark one, mean of the light one
let imC0: i32 = 0;
let imM0: f64 = 0, imM1: f64 = 0, imS0: f64 = 0;

@inline function cumC(v: i32): i32 {
  return v < hLo ? 0 : load<i32>(scrP + S_HIST + (<usize>v << 2));
}
@inline function cumA(v: i32): f64 {
  return v < hLo ? 0 : load<f64>(scrP + S_TMP + (<usize>(v - hLo) << 3));
}
@inline function cumQ(v: i32): f64 {
  return v < hLo ? 0 : load<f64>(scrP + S_ES + (<usize>(v - hLo) << 3));
}

/** The classes [lo, t) and [t, hi) of the histogram into imC0, imM0, imS0, imM1; false when one is empty. */
function classes(lo: i32, t: i32, hi: i32): bool {
  const c0 = cumC(t - 1) - cumC(lo - 1), c1 = cumC(hi - 1) - cumC(t - 1);
  if (c0 <= 0 || c1 <= 0) return false;
  const a0 = cumA(t - 1) - cumA(lo - 1), q0 = cumQ(t - 1) - cumQ(lo - 1);
  imC0 = c0;
  imM0 = a0 / <f64>c0;
  imM1 = (cumA(hi - 1) - cumA(t - 1)) / <f64>c1;
  imS0 = Math.sqrt(Math.max(0.0, q0 / <f64>c0 - imM0 * imM0));
  return true;
}

/**
 * The intermeans (Ridler-Calvard) threshold of the histogram's levels [lo, hi) from t, or -1 when its classes do
 * not separate: means less than gap apart, or than four times the dark class's spread (plus 2 levels).
 */
function intermeans(lo: i32, hi: i32, t: i32, gap: i32): i32 {
  for (let it = 0; it < 8; it++) {
    if (t <= lo || t >= hi || !classes(lo, t, hi)) return -1;
    const tn = <i32>Math.round(0.5 * (imM0 + imM1));
    if (tn == t) break;
    t = tn;
  }
  if (t <= lo || t >= hi || !classes(lo, t, hi)) return -1;
  if (imM1 - imM0 < <f64>gap || imM1 - imM0 < 4 * imS0 + 2) return -1;
  return t;
}

/** Adds bit 0 of m to level v of partial histogram k (at h4, 256 i32 each). */
@inline function histLane(h4: usize, k: i32, v: i32, m: i32): void {
  const p = h4 + (<usize>(k << 8) << 2) + (<usize>v << 2);
  store<i32>(p, load<i32>(p) + (m & 1));
}

/** The darkest grey within block b's neighbourhood (from the threshold map: its threshold less half its contrast). */
@inline function blockMin(b: i32): i32 {
  return <i32>load<u8>(bp(4, b)) - ((<i32>load<u8>(bp(5, b)) + 1) >> 1);
}

/**
 * The threshold that splits the pixels labelled `label` in the box [x0, x1] x [y0, y1] (a segment of mean grey `mean`,
 * seeded at thr, classified with block thresholds capped at cap) into a dark core and the rest, or -1 when they do not
 * split. The histogram is taken
 * on every other pixel of every 8th row, in the blocks whose neighbourhood holds a grey at least gap below the mean (where a
 * core can be: a small ring in a large segment keeps its share of the samples); the split is the intermeans
 * (Ridler-Calvard) threshold started halfway from the darkest level to the mean, kept only when the two means are
 * more than four times the core's own spread (plus 2 levels) apart, at least gap levels, and it is at least gap / 2
 * below thr. The refinement's scratch tables hold the cumulative sums (no refinement runs during a split).
 */
export function darkSplit(x0: i32, y0: i32, x1: i32, y1: i32, thr: i32, cap: i32, label: i32, gap: i32, mean: f64, surroundGap: i32): i32 {
  // where a core can be: blocks whose neighbourhood holds a grey at least gap / 2 below the segment's mean; the threshold
  // that classified the segment there: the highest of theirs (their own, at most cap, else the seed's)
  const coreMax = <i32>(mean - <f64>(gap >> 1));
  let tc = -1, bmin = 255;
  for (let by = y0 >> 4; by <= y1 >> 4; by++)
    for (let bx = x0 >> 4; bx <= x1 >> 4; bx++) {
      // (without a branch: whether a floor's block qualifies is as random as its texture)
      const b = by * BW + bx;
      const bm = blockMin(b);
      const e = <i32>load<u8>(bp(2, b));
      const ok = bm <= coreMax;
      bmin = select(min(bmin, bm), bmin, ok);
      tc = select(max(tc, select(min(e, cap), thr, e != 0)), tc, ok);
    }
  if (tc < 2 * gap) return -1;
  // (what the core merged with is about as light as the segment, or lighter: on the threshold, the test at the end
  // fails; a light floor taken for dark below white paper is the common case, and needs no histogram)
  if (surroundGap > 0 && <f64>tc - mean < <f64>surroundGap) return -1;
  thr = tc;
  const hist = scrP + S_HIST;
  // (the samples are counted into four partial histograms, one per pair of sample lanes, without a branch per sample:
  // a floor's texture repeats grey levels, and one histogram's increments of a level wait on each other)
  const h4 = scrP + S_HIST4;
  memory.fill(h4, 0, 4 * 256 * 4);
  const full = W & ~15;
  const tv = i8x16.splat(<i8>thr), lv = i8x16.splat(<i8>label);
  for (let y = (y0 + 7) & ~7; y <= y1; y += 8) {
    const row = y * W;
    // (the row's pixels and labels and its blocks' planes 4 and 5 in locals)
    const mRow = lumaP + <usize>row, lRow = labelP + <usize>row;
    const p4 = blkP + <usize>(4 * BN + (y >> 4) * BW), p5 = p4 + <usize>BN;
    for (let c0 = x0 & ~15; c0 <= x1; c0 += 16) {
      if (<i32>load<u8>(p4 + <usize>(c0 >> 4)) - ((<i32>load<u8>(p5 + <usize>(c0 >> 4)) + 1) >> 1) > coreMax) continue;
      const edge = (c0 < x0 ? ~((1 << (x0 - c0)) - 1) : -1) & (x1 - c0 < 15 ? (1 << (x1 - c0 + 1)) - 1 : 0xffff) & 0x5555;
      if (c0 + 16 <= full) {
        const v = v128.load(mRow + <usize>c0);
        const m = i8x16.bitmask(v128.and(i8x16.lt_u(v, tv), i8x16.eq(v128.load(lRow + <usize>c0), lv))) & edge;
        if (m == 0) continue;
        histLane(h4, 0, i8x16.extract_lane_u(v, 0), m);
        histLane(h4, 1, i8x16.extract_lane_u(v, 2), m >> 2);
        histLane(h4, 2, i8x16.extract_lane_u(v, 4), m >> 4);
        histLane(h4, 3, i8x16.extract_lane_u(v, 6), m >> 6);
        histLane(h4, 0, i8x16.extract_lane_u(v, 8), m >> 8);
        histLane(h4, 1, i8x16.extract_lane_u(v, 10), m >> 10);
        histLane(h4, 2, i8x16.extract_lane_u(v, 12), m >> 12);
        histLane(h4, 3, i8x16.extract_lane_u(v, 14), m >> 14);
      } else {
        let m = 0;
        for (let x = c0; x < min(W, c0 + 16); x++) if (pix(row + x) < thr && lab(row + x) == label) m |= 1 << (x - c0);
        m &= edge;
        while (m != 0) {
          histLane(h4, 0, pix(row + c0 + ctz(m)), 1);
          m &= m - 1;
        }
      }
    }
  }
  // (the four summed: levels below thr)
  for (let v = 0; v < thr; v++) {
    const q = h4 + (<usize>v << 2);
    store<i32>(hist + (<usize>v << 2), load<i32>(q) + load<i32>(q, 1024) + load<i32>(q, 2048) + load<i32>(q, 3072));
  }
  // the samples' count, sum and darkest level, from the histogram
  let n = 0, sum = 0, lo = 255;
  for (let v = thr - 1; v >= 0; v--) {
    const k = load<i32>(hist + (<usize>v << 2));
    if (k == 0) continue;
    n += k;
    sum += k * v;
    lo = v;
  }
  if (n < 8 || <f64>sum / <f64>n - <f64>lo < <f64>(gap >> 1)) return -1;
  // cumulative counts (in place), sums and squares of levels from lo
  const cs = scrP + S_TMP, cq = scrP + S_ES;
  let c: i32 = 0, a: f64 = 0, q: f64 = 0;
  hLo = lo;
  for (let v = lo; v < thr; v++) {
    const k = load<i32>(hist + (<usize>v << 2));
    c += k;
    a += <f64>(k * v);
    q += <f64>k * <f64>v * <f64>v;
    store<i32>(hist + (<usize>v << 2), c);
    store<f64>(cs + (<usize>(v - lo) << 3), a);
    store<f64>(cq + (<usize>(v - lo) << 3), q);
  }
  // the darkest mode that separates: the intermeans split of all, then of its dark side while that splits again
  let t = intermeans(lo, thr, (lo + <i32>(<f64>sum / <f64>n) + 1) >> 1, gap >> 1);
  if (t < 0) return -1;
  for (let k = 0; k < 4; k++) {
    const t2 = intermeans(lo, t, (lo + <i32>imM0 + 1) >> 1, gap >> 1);
    if (t2 < 0) break;
    t = t2;
  }
  if (t > thr - (gap >> 1)) return -1;
  // the core below t and all the rest up to thr
  classes(lo, t, thr);
  const m0 = imM0, m1 = imM1;
  splitDarkPixels = <f64>(16 * imC0);
  // Splitting a scan's segment (surroundGap > 0): what the core merged with is clearly darker than the threshold (not
  // pixels on it by noise).
  if (surroundGap > 0 && <f64>thr - m1 < <f64>surroundGap) return -1;
  // the core is the ink: the darkest grey of its blocks' neighbourhoods (a floor's darker patches beside a letter
  // printed on it are not)
  if (m0 - <f64>bmin > <f64>gap + 2 * imS0) return -1;
  return t;
}

/** Most pixels of blur between a ring's ink (below the split) and its white disc that holeSeeds bridges. */
const HOLE_GAP: i32 = 6;
/** Most seeds holeSeeds returns for one row. */
const MAX_ROW_SEEDS: i32 = 256;
/** holeSeeds' answer: the seeds' columns (i32). */
export const rowSeeds = memory.data(MAX_ROW_SEEDS * 4);
/** The ink area (pixels) each seed's two chords predict for its ring (i32, beside rowSeeds; crossChord). */
export const rowSeedArea = memory.data(MAX_ROW_SEEDS * 4);

/**
 * The seeds of a split on row y between x0 and x1 (of its segment's box, rows y0..y1): each pixel darker than t labelled `label` (the split segment's)
 * that ends, within HOLE_GAP pixels, a run of pixels as light as the scan classified its white discs (its block's
 * own threshold, else discThr; with discFree, not filled at the split segment's level or above: no disc fill of an
 * earlier segment, a marker found, took it) which began within HOLE_GAP pixels of another such dark pixel, the two
 * dark runs as a ring's chord has them (ringChord): a ring's ink on both sides of its disc. The seed is the first
 * pixel of the second dark run, kept when the column through the light run's middle crosses ink the same way
 * (crossChord). A ring's dark core has such a row wherever its disc spans a seed row; a disc, a bar or the floor's
 * texture rarely does (a floor's dark patches read ring-like along one row often enough that, filled, they were most
 * of a textured frame's retries; along the column too, seldom). Chunks where nothing can seed (no core pixel, no ink
 * run within HOLE_GAP before them, no light run under way beside one) are passed after one compare. Returns how many
 * (at most MAX_ROW_SEEDS, columns in rowSeeds).
 */
export function holeSeeds(y: i32, x0: i32, y0: i32, x1: i32, y1: i32, t: i32, label: i32, discThr: i32, discFree: bool): i32 {
  const row = y * W;
  const tRow = blkP + <usize>(2 * BN + (y >> 4) * BW);
  const full = W & ~15;
  // (the row's pixels and labels, and its blocks' planes 4, 5 and 7, in locals)
  const mRow = lumaP + <usize>row, lRow = labelP + <usize>row;
  const p4 = blkP + <usize>(4 * BN + (y >> 4) * BW), p5 = p4 + <usize>BN, p7 = p4 + <usize>(3 * BN);
  let n = 0;
  let cls = 0; // class of the pixel before the next: 0 other, 1 light, 2 core
  let coreStart = -1000, coreEnd = -1000; // the current or last core run
  let lightStart = -1000, lightEnd = -1000; // the last light run
  let lightOk = false; // that run began within HOLE_GAP of a core run
  let lightWL = 0; // the core run before it
  let pending = false; // a core run began within HOLE_GAP after such a light run: judged when it ends
  let pendWL = 0, pendL = 0, pendMid = 0;
  let prevC = 0, prevL = 0;
  const tv = i8x16.splat(<i8>t), lv = i8x16.splat(<i8>label);
  for (let c0 = x0 & ~15; c0 <= x1 + 16; c0 += 16) {
    // Idle (no core run under way or ended within HOLE_GAP, no light run that began beside one under way or ended
    // within HOLE_GAP): a chunk without core changes nothing that can seed (a light run that begins in it begins too
    // far from ink to be a disc), so the next chunk with a core pixel is found with one compare a chunk, in the blocks
    // whose own pixels hold one darker than t (16 blocks' own minima, threshold.ts plane 7, to a compare), and the
    // state there is that of a chunk of other pixels.
    if (cls != 2 && c0 - coreEnd - 1 > HOLE_GAP && !(lightOk && (cls == 1 || c0 - lightEnd - 1 <= HOLE_GAP))) {
      while (c0 <= x1) {
        const dark = i8x16.bitmask(i8x16.lt_u(v128.load(p7 + <usize>(c0 >> 4)), tv));
        if (dark == 0) {
          c0 += 256;
          continue;
        }
        c0 += <i32>ctz(dark) << 4;
        if (c0 > x1 || coreMask(mRow, lRow, c0, x0, x1, full, tv, lv, t, label) != 0) break;
        c0 += 16;
      }
      if (c0 > x1) break;
      cls = 0;
      lightOk = false;
      pending = false;
      prevC = 0;
      prevL = 0;
    }
    // past the box, or a block whose neighbourhood holds nothing darker than t (from the threshold map): no core
    if (c0 > x1 || <i32>load<u8>(p4 + <usize>(c0 >> 4)) - ((<i32>load<u8>(p5 + <usize>(c0 >> 4)) + 1) >> 1) >= t) {
      if (cls == 2 && pending && ringChord(pendWL, c0 - coreStart, pendL) && n < MAX_ROW_SEEDS && crossChord(pendMid, y, y0, y1, t, label, discThr, discFree)) {
        store<i32>(rowSeedArea + (<usize>n << 2), chordArea(max(pendWL, c0 - coreStart), pendL));
        store<i32>(rowSeeds + (<usize>n << 2), coreStart);
        n++;
      }
      cls = 0;
      coreEnd = -1000;
      lightOk = false;
      pending = false;
      prevC = 0;
      prevL = 0;
      continue;
    }
    const inBox = (c0 < x0 ? ~((1 << (x0 - c0)) - 1) : -1) & (x1 - c0 < 15 ? (1 << (x1 - c0 + 1)) - 1 : 0xffff);
    const fullChunk = c0 + 16 <= full;
    const cm = coreMask(mRow, lRow, c0, x0, x1, full, tv, lv, t, label);
    const e = <i32>load<u8>(tRow + <usize>(c0 >> 4));
    const tl = e != 0 ? e : discThr;
    let lm: i32 = 0;
    if (fullChunk) {
      lm = i8x16.bitmask(i8x16.ge_u(v128.load(mRow + <usize>c0), i8x16.splat(<i8>tl)));
      if (discFree) lm &= ~i8x16.bitmask(i8x16.ge_u(v128.load(lRow + <usize>c0), lv));
    } else {
      for (let x = c0; x < min(W, c0 + 16); x++) {
        const v = pix(row + x);
        if (v >= tl && !(discFree && lab(row + x) >= label)) lm |= 1 << (x - c0);
      }
    }
    lm &= inBox & ~cm;
    // No light pixel and no light run under way that can pair (lightOk, pending: both false): the chunk's core runs
    // seed nothing, and only move the last core run (its start and end) and the class, read off the mask directly.
    if (lm == 0 && !lightOk && !pending) {
      if (cls == 1) lightEnd = c0 - 1;
      const starts = cm & ~((cm << 1) | prevC);
      const ends = (cm & ~(cm >> 1) & 0x7fff) | (prevC & ~cm & 1 ? 0x10000 : 0);
      if (ends != 0) coreEnd = (ends & 0x7fff) != 0 ? c0 + 31 - <i32>clz(ends & 0x7fff) : c0 - 1;
      if (starts != 0) coreStart = c0 + 31 - <i32>clz(starts);
      cls = (cm >> 15) & 1 ? 2 : 0;
      prevC = (cm >> 15) & 1;
      prevL = 0;
      continue;
    }
    // class changes within the chunk (against the last pixel of the one before)
    let ev = ((cm ^ ((cm << 1) | prevC)) | (lm ^ ((lm << 1) | prevL))) & 0xffff;
    prevC = (cm >> 15) & 1;
    prevL = (lm >> 15) & 1;
    while (ev != 0) {
      const l = ctz(ev);
      ev &= ev - 1;
      const x = c0 + l;
      const nc = (cm >> l) & 1 ? 2 : (lm >> l) & 1 ? 1 : 0;
      if (cls == 2) {
        // a core run ends: the second flank of a hole?
        coreEnd = x - 1;
        if (pending && ringChord(pendWL, x - coreStart, pendL) && n < MAX_ROW_SEEDS && crossChord(pendMid, y, y0, y1, t, label, discThr, discFree)) {
          store<i32>(rowSeedArea + (<usize>n << 2), chordArea(max(pendWL, x - coreStart), pendL));
          store<i32>(rowSeeds + (<usize>n << 2), coreStart);
          n++;
        }
        pending = false;
      } else if (cls == 1) lightEnd = x - 1;
      if (nc == 1) {
        lightStart = x;
        lightOk = x - coreEnd - 1 <= HOLE_GAP;
        lightWL = coreEnd - coreStart + 1;
      } else if (nc == 2) {
        pending = lightOk && x - lightEnd - 1 <= HOLE_GAP;
        pendWL = lightWL;
        pendL = lightEnd - lightStart + 1;
        pendMid = (lightStart + lightEnd) >> 1;
        coreStart = x;
        lightOk = false;
      }
      cls = nc;
    }
  }
  return n;
}

/** The core lanes (darker than t, labelled label; tv, lv: both splat) of the 16-pixel chunk at column c0 of the row whose pixels and labels start at mRow and lRow, inside [x0, x1]. */
@inline function coreMask(mRow: usize, lRow: usize, c0: i32, x0: i32, x1: i32, full: i32, tv: v128, lv: v128, t: i32, label: i32): i32 {
  let cm: i32 = 0;
  if (c0 + 16 <= full) {
    cm = i8x16.bitmask(v128.and(i8x16.lt_u(v128.load(mRow + <usize>c0), tv), i8x16.eq(v128.load(lRow + <usize>c0), lv)));
  } else {
    for (let x = c0; x < min(W, c0 + 16); x++) if (<i32>load<u8>(mRow + <usize>x) < t && <i32>load<u8>(lRow + <usize>x) == label) cm |= 1 << (x - c0);
  }
  if (cm == 0) return 0;
  return cm & (c0 < x0 ? ~((1 << (x0 - c0)) - 1) : -1) & (x1 - c0 < 15 ? (1 << (x1 - c0 + 1)) - 1 : 0xffff);
}

/**
 * holeSeeds' class of pixel (x, y): 2 core (darker than t, labelled label), 1 light (as holeSeeds' light runs), 0 other.
 * (tCol: plane 2 at x's block column, blkP + 2 BN + (x >> 4); the frame's planes and geometry passed in locals)
 */
@inline function seedClass(mp: usize, lp: usize, w: i32, tCol: usize, bw: i32, x: i32, y: i32, t: i32, label: i32, discThr: i32, discFree: bool): i32 {
  const i = <usize>(y * w + x);
  const v = <i32>load<u8>(mp + i), l = <i32>load<u8>(lp + i);
  if (v < t && l == label) return 2;
  const e = <i32>load<u8>(tCol + <usize>((y >> 4) * bw));
  return v >= (e != 0 ? e : discThr) && !(discFree && l >= label) ? 1 : 0;
}

// the last crossWalk's answers: ink run length (0: none) and how far the light reached
let cwInk: i32 = 0, cwLight: i32 = 0;
/** The last crossChord's column: its longer ink run and its light run. */
let ccInk: i32 = 0, ccLight: i32 = 0;

/**
 * The ink area of the ring whose chord (row and crossChord's column) crosses ink of w and light of l pixels: a line
 * crossing concentric circles at a half-chord a = l / 2 in the disc and a + w in the ink has r_out^2 - r_in^2 =
 * (a + w)^2 - a^2 whatever its distance from the centre; on an ellipse each direction reads the area scaled by its
 * stretch squared over the axes' product, so the geometric mean of the row's and the column's estimate is the area
 * (exactly for an axis-aligned ellipse, up to 1.25 x more at a 60-degree tilt).
 */
function chordArea(w: i32, l: i32): i32 {
  const a = 0.5 * <f64>l, av = 0.5 * <f64>ccLight;
  const row = (a + <f64>w) * (a + <f64>w) - a * a, col = (av + <f64>ccInk) * (av + <f64>ccInk) - av * av;
  return <i32>Math.min(1e9, Math.PI * Math.sqrt(row * col));
}

/**
 * From the light pixel (x, y) along the column in direction dy (inside rows y0..y1): the light and the ink beyond it
 * (cwLight, cwInk). With wOther >= 0 (the ink the walk the other way found, beyond lOther of light), the walk stops as
 * soon as the two cannot be a ring's chord (ringChord fails whatever follows: the light grown too long for wOther, or
 * this ink too much longer than wOther), with cwInk 0.
 */
function crossWalk(x: i32, y: i32, dy: i32, y0: i32, y1: i32, t: i32, label: i32, discThr: i32, discFree: bool, wOther: i32, lOther: i32): void {
  cwInk = 0;
  cwLight = 0;
  const mp = lumaP, lp = labelP, w = W, tCol = blkP + <usize>(2 * BN + (x >> 4)), bw = BW;
  let yy = y + dy, other = 0, d = 1;
  while (yy >= y0 && yy <= y1) {
    const c = seedClass(mp, lp, w, tCol, bw, x, yy, t, label, discThr, discFree);
    if (c == 2) break;
    if (c == 1) {
      other = 0;
      cwLight = d;
      // (the ink either way is at most wOther: too little for a light run this long)
      if (wOther >= 0 && <f64>wOther < 0.25 * <f64>(lOther + d + 1) - 1) return;
    } else if (++other > HOLE_GAP) return;
    yy += dy;
    d++;
  }
  while (yy >= y0 && yy <= y1 && seedClass(mp, lp, w, tCol, bw, x, yy, t, label, discThr, discFree) == 2) {
    cwInk++;
    // (longer than wOther by more than ringChord allows, and only growing)
    if (wOther >= 0 && cwInk > wOther && <f64>(cwInk - wOther) > 0.35 * <f64>cwInk + 2) {
      cwInk = 0;
      return;
    }
    yy += dy;
  }
}

/**
 * Whether the column through the light pixel (x, y) (the middle of a row's light run between two ink runs) crosses the
 * same ring: ink on both sides of the light within HOLE_GAP pixels, the two runs as a ring's chord has them (every line
 * through a ring's disc crosses its ink twice in nearly equal lengths). A floor's texture that reads ring-like along
 * one row rarely does along the column too.
 */
function crossChord(x: i32, y: i32, y0: i32, y1: i32, t: i32, label: i32, discThr: i32, discFree: bool): bool {
  // (a light pixel below one this column refused, reached from it through the light, is refused too: see ccMemo)
  if (refusedAbove(x, y, y0, y1, t, label, discThr, discFree)) return false;
  if (crossChordWalk(x, y, y0, y1, t, label, discThr, discFree)) return true;
  store<i32>(ccMemo + (<usize>ccMemoNext << 3), x);
  store<i32>(ccMemo + (<usize>ccMemoNext << 3) + 4, y);
  ccMemoNext = (ccMemoNext + 1) & (CC_MEMO - 1);
  ccMemoN = min(ccMemoN + 1, CC_MEMO);
  return false;
}

/**
 * crossChord remembers the last CC_MEMO light pixels it refused (columns, rows) while nothing was filled and it was
 * asked with the same split (t, label, discThr, discFree, rows y0..y1): the seed rows of a letter or a floor's light
 * patch ask about the same column again and again. A walk up from a light pixel below a refused one that reaches it
 * through the light (gaps of at most HOLE_GAP) continues as that pixel's walk did, and the walk down from it is the
 * rest of that pixel's walk down: the same two ink runs around a light run at least as long, which is refused again.
 */
const CC_MEMO: i32 = 16;
const ccMemo = memory.data(CC_MEMO * 8);
let ccMemoN: i32 = 0, ccMemoNext: i32 = 0;
let ccFilled: i32 = -1, ccT: i32 = -1, ccLabel: i32 = -1, ccDisc: i32 = -1, ccFree: bool = false, ccY0: i32 = -1, ccY1: i32 = -1;

/** Whether (x, y) reaches, walking up its column through the light, a pixel crossChord refused (ccMemo; reset when the split or the labels changed). */
function refusedAbove(x: i32, y: i32, y0: i32, y1: i32, t: i32, label: i32, discThr: i32, discFree: bool): bool {
  const filled = stAt(ST_FILLED);
  if (filled != ccFilled || t != ccT || label != ccLabel || discThr != ccDisc || discFree != ccFree || y0 != ccY0 || y1 != ccY1) {
    ccFilled = filled;
    ccT = t;
    ccLabel = label;
    ccDisc = discThr;
    ccFree = discFree;
    ccY0 = y0;
    ccY1 = y1;
    ccMemoN = 0;
    ccMemoNext = 0;
    return false;
  }
  let top = -1;
  for (let k = 0; k < ccMemoN; k++) {
    const q = ccMemo + (<usize>k << 3);
    const ry = load<i32>(q, 4);
    if (load<i32>(q) == x && ry < y && ry > top) top = ry;
  }
  if (top < 0) return false;
  // (the nearest refused pixel above; the walk up as crossWalk's light walk)
  const mp = lumaP, lp = labelP, w = W, tCol = blkP + <usize>(2 * BN + (x >> 4)), bw = BW;
  let other = 0;
  for (let yy = y - 1; yy > top; yy--) {
    const c = seedClass(mp, lp, w, tCol, bw, x, yy, t, label, discThr, discFree);
    if (c == 2) return false;
    if (c == 1) other = 0;
    else if (++other > HOLE_GAP) return false;
  }
  return true;
}

/** crossChord's two walks. */
function crossChordWalk(x: i32, y: i32, y0: i32, y1: i32, t: i32, label: i32, discThr: i32, discFree: bool): bool {
  crossWalk(x, y, -1, y0, y1, t, label, discThr, discFree, -1, 0);
  const wU = cwInk, lU = cwLight;
  // (ringChord needs both ink runs at least a quarter of all the light, less a pixel)
  if (wU == 0 || <f64>wU < 0.25 * <f64>(lU + 1) - 1) return false;
  crossWalk(x, y, 1, y0, y1, t, label, discThr, discFree, wU, lU);
  if (cwInk == 0) return false;
  ccInk = max(wU, cwInk);
  ccLight = lU + cwLight + 1;
  return ringChord(wU, cwInk, lU + cwLight + 1);
}

/**
 * Whether ink runs of wL and wR pixels on both sides of a light run of l pixels can be a chord through a ring and its
 * disc: every chord of two concentric circles crosses the ring in two equal lengths (so does its perspective image,
 * nearly), each at least (D_out / D_in - 1) / 2 of the disc's chord, less what blur and the low split take off a
 * small ring (a quarter of it less a pixel is kept).
 */
@inline function ringChord(wL: i32, wR: i32, l: i32): bool {
  const lo = min(wL, wR), hi = max(wL, wR);
  return <f64>(hi - lo) <= 0.35 * <f64>hi + 2 && <f64>lo >= 0.25 * <f64>l - 1;
}
