// Rays: the direction table, where a ray from inside an ellipse leaves it, bilinear samples, and the
// min / max of a few samples along a ray (the ring, disc and paper levels a refinement compares).

import { H, S_COS, S_SIN, W, lumaP, scrP } from './memory';

/** Rays in the scratch direction table (S_COS / S_SIN); 0 after setLayout moved the scratch area. */
export let raysN: i32 = 0;

/** Forgets the direction table (the scratch area moved): the next ensureRays fills it again. */
@inline export function forgetRays(): void {
  raysN = 0;
}


/** Distance from (ox, oy) along unit (dx, dy) to the boundary of the ellipse whose angle has cosine c and sine s (ox, oy assumed inside); -1 if none. */
@inline export function rayEllipseCS(ox: f64, oy: f64, dx: f64, dy: f64, ecx: f64, ecy: f64, a: f64, b: f64, c: f64, s: f64): f64 {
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
@inline export function sample(x: f64, y: f64): f64 {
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
export let rayStride: i32 = 1;

export function ensureRays(n: i32): void {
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

/** Luma at 16.16 fraction fx (0..0xffff) between the pixel at p and its right neighbour, as 16.16 grey. */
@inline export function lerpRowQ(p: usize, fx: i32): i32 {
  const a = <i32>load<u8>(p);
  const b = <i32>load<u8>(p, 1);
  return (a << 16) + (b - a) * fx;
}

/** Whether the ray segment from (xa, ya) to (xb, yb) has both ends inside the frame's bilinear range (then every sample between them is). */
@inline export function segmentInFrame(xa: f64, ya: f64, xb: f64, yb: f64): bool {
  const lim = <f64>(W - 1);
  const limy = <f64>(H - 1);
  return xa >= 0 && ya >= 0 && xb >= 0 && yb >= 0 && xa < lim && xb < lim && ya < limy && yb < limy;
}

export let rsMin: f64 = 0;
let rsMax: f64 = 0;

/** Min and max (into rsMin / rsMax) of n >= 2 bilinear samples evenly spaced on the ray between r0 and r1; false if they leave the frame. */
function rayStats(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, n: i32): bool {
  const xa = ox + dx * r0, ya = oy + dy * r0, xb = ox + dx * r1, yb = oy + dy * r1;
  if (!segmentInFrame(xa, ya, xb, yb)) return false;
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
    const top = lerpRowQ(p, fx);
    const bot = lerpRowQ(p + <usize>w, fx);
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
@inline export function rayMin(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, n: i32): f64 {
  return rayStats(ox, oy, dx, dy, r0, r1, n) ? rsMin : -1;
}

/** Maximum of n samples evenly spaced on the ray between r0 and r1 (their minimum goes to rayLastMin); -1 if any is outside the frame. */
export let rayLastMin: f64 = 0;
@inline export function rayMax(ox: f64, oy: f64, dx: f64, dy: f64, r0: f64, r1: f64, n: i32): f64 {
  if (!rayStats(ox, oy, dx, dy, r0, r1, n)) return -1;
  rayLastMin = rsMin;
  return rsMax;
}
