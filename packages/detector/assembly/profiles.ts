// Profiles: luma sampled along a ray across an edge (0.5 px in f64 for the cold refinement, 1 px in 16.16
// fixed point for the tracked one) and the level crossing nearest a guess, to sub-pixel.

import { W, lumaP } from './memory';
import { lerpRowQ, sample, segmentInFrame } from './rays';

/** Radius of the last crossing found (findCrossing, profCross, crossQ). */
export let crossR: f64 = 0;

/**
 * Finds where the luma along the ray (ox, oy) + r (dx, dy), r in [r0, r1], crosses level; rising = the
 * profile goes from below to above the level with increasing r. Picks the crossing nearest rGuess into
 * crossR. Returns false when none.
 */
export function findCrossing(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, level: f64, rising: bool, rGuess: f64): bool {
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

// ---- cold refinement profiles: 0.5 px samples in f64 ----

const PROF = memory.data(128 * 8);
let profN: i32 = 0;
let profR0: f64 = 0;
const PSTEP: f64 = 0.5;

/** Samples the ray (ox, oy) + r (dx, dy) for r = r0, r0 + 0.5, ... <= r1 (at most 128) into PROF; false if it leaves the frame. */
export function profile(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64): bool {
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
  if (!segmentInFrame(xa, ya, xb, yb)) return false;
  // both ends inside, so every sample is: bilinear without per-sample checks, positions in 16.16 fixed point
  let xq = <i32>Math.round(xa * 65536.0), yq = <i32>Math.round(ya * 65536.0);
  const sxq = <i32>Math.round(dx * step * 65536.0), syq = <i32>Math.round(dy * step * 65536.0);
  const w = W;
  for (let j = 0; j < n; j++) {
    const fx = xq & 0xffff;
    const fy = yq & 0xffff;
    const p = lumaP + <usize>((yq >> 16) * w + (xq >> 16));
    const top = lerpRowQ(p, fx);
    const bot = lerpRowQ(p + <usize>w, fx);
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
export function profCross(level: f64, rising: bool, rGuess: f64): bool {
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
export let pqLo: i32 = 0; // minimum over the profile's first third
export let pqHi: i32 = 0; // maximum over its last third
let pqNeg: bool = false;
let pqOx: f64 = 0, pqOy: f64 = 0, pqDx: f64 = 0, pqDy: f64 = 0;

/** Bilinear luma at 16.16 position (xq, yq) as 16.16 grey (inside the frame). */
@inline function sampleQ(xq: i32, yq: i32): i32 {
  const fx = xq & 0xffff;
  const fy = <i64>(yq & 0xffff);
  const p = lumaP + <usize>((yq >> 16) * W + (xq >> 16));
  const top = lerpRowQ(p, fx);
  const bot = lerpRowQ(p + <usize>W, fx);
  return top + <i32>((<i64>(bot - top) * fy) >> 16);
}

/**
 * Samples the ray (ox, oy) + r (dx, dy) at r = r0, r0 + 1, ... <= r1 (at most 128) into PQ as 16.16 grey,
 * negated when neg (a falling edge then rises), with pqLo / pqHi; false if the profile leaves the frame.
 */
export function profileQ(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, neg: bool): bool {
  let n = <i32>(r1 - r0) + 1;
  if (n > 128) n = 128;
  if (n < 2) return false;
  const rl = r0 + <f64>(n - 1);
  const xa = ox + dx * r0, ya = oy + dy * r0, xb = ox + dx * rl, yb = oy + dy * rl;
  if (!segmentInFrame(xa, ya, xb, yb)) return false;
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
export function crossQ(level: i32, rGuess: f64): bool {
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
