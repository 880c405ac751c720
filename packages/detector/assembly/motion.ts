// Motion blur of a ring under refinement: directional, so it is measured per direction, not as one median over rays
// (which reads it too short along the motion and too long across it). A linear blur of length L along m spreads an
// edge whose normal is n over L |n.m| and leaves edges along m sharp; on a ring narrower than that it also greys the
// ring's dark core (and, on a small disc, the disc) and smears ink up to L |n.m| / 2 beyond the edge. So refineRing
// casts its rays again when it finds such a blur: with the true levels where the blur greyed them and the paper
// sampled beyond the blur's reach; then a model of the blurred ring (motionfit.ts) tells how far the blur moved each
// edge point, and both ellipses are fitted again.

import { MAXRAYS, S_COS, S_ES, S_EV, S_EX, S_EY, S_SIN, S_TMP, sf, ssf } from './memory';
import { medianTmp, selectTmp } from './ellipse';

/** Per ray of the first pass: the ring and disc levels (-1: none). */
const LV_RING = memory.data(MAXRAYS * 8);
const LV_DISC = memory.data(MAXRAYS * 8);
/** Edge slopes of the first pass (grey levels per px across each edge point) and their rays. */
const SL_V = memory.data(2 * MAXRAYS * 8);
const SL_K = memory.data(2 * MAXRAYS * 4);
let slN = 0;
/** Rays of the first pass (levels at LV_RING / LV_DISC). */
let lvN = 0;

/** Blur length (px) along (mDx, mDy) found by the last estimateMotion; 0 = no directional blur. */
export let mLen: f64 = 0;
export let mDx: f64 = 1;
export let mDy: f64 = 0;
/** Isotropic part of the edge widths, as a Gaussian sigma (px), when mLen > 0. */
export let mSigma0: f64 = 0;
/**
 * When the paper (1) or the ink (-1) is clipped (0: neither), how much larger the unclipped contrast is than the one
 * seen (>= 1), when mLen > 0: the blurred edge's ramp rises at the unclipped contrast over the blur's length and the
 * sensor cuts it off where it clips (motionfit.ts models the clipped ramp).
 */
export let mClip: i32 = 0;
export let mClipGain: f64 = 1;
/** True ink and paper levels of the ring (a low / high quantile over the rays), when mLen > 0. */
export let ringTrue: f64 = 0;
export let discTrue: f64 = 0;

@inline export function noteLevels(k: i32, ring: f64, disc: f64): void {
  store<f64>(LV_RING + (<usize>k << 3), ring);
  store<f64>(LV_DISC + (<usize>k << 3), disc);
}

/** Notes the slope (grey / px, > 0) across an edge point of ray k. */
@inline export function noteSlope(k: i32, slope: f64): void {
  if (slN < 2 * MAXRAYS && slope > 0) {
    store<f64>(SL_V + (<usize>slN << 3), slope);
    store<i32>(SL_K + (<usize>slN << 2), k);
    slN++;
  }
}

/** Forgets the directional blur (refineFast) and the slopes (each refineRing's first pass starts with this). */
@inline export function clearMotion(): void {
  mLen = 0;
  slN = 0;
}

/** q-quantile (0..1) of the first-pass levels at lv (values < 0 skipped); -1 when there are none. */
function levelQuantile(lv: usize, n: i32, q: f64): f64 {
  let m = 0;
  for (let k = 0; k < n; k++) {
    const v = load<f64>(lv + (<usize>k << 3));
    if (v >= 0) ssf(S_TMP, m++, v);
  }
  return m == 0 ? -1 : selectTmp(m, min(m - 1, <i32>(q * <f64>m)));
}

/**
 * From the first pass (n rays; levels per ray, slopes per edge point): the ring's true levels, and the directional
 * part of its blur. A blur whose profile across an edge has length E (a box of length L: E = L; a Gaussian: E =
 * sqrt(2 pi) sigma) gives that edge a slope C / E at its mid-level, C the true contrast, as long as the blur does not
 * reach across the ring (E / 2 under its width). The lengths E = C / slope are binned by the direction of their ray
 * modulo 180 degrees into four bins; their squared medians E2(theta) ~ E0^2 + (L cos(theta - alpha))^2 give L and
 * alpha. Sets mLen (0 when the blur is not clearly directional).
 */
export function estimateMotion(n: i32, cx: f64, cy: f64, clip: i32): void {
  mLen = 0;
  mClip = 0;
  mClipGain = 1;
  lvN = n;
  if (slN < 16) return;
  const rT = levelQuantile(LV_RING, n, 0.25);
  const dT = levelQuantile(LV_DISC, n, 0.75);
  if (rT < 0 || dT < 0 || dT - rT < 8) return;
  ringTrue = rT;
  discTrue = dT;
  const c = dT - rT;
  const step = (2 * Math.PI) / <f64>n;
  let m0: f64 = 0, m1: f64 = 0, m2: f64 = 0, m3: f64 = 0;
  for (let b = 0; b < 4; b++) {
    let m = 0;
    for (let j = 0; j < slN; j++) {
      const k = load<i32>(SL_K + (<usize>j << 2));
      if ((<i32>Math.round((<f64>k * step) / (Math.PI / 4)) & 3) != b) continue;
      const e = c / load<f64>(SL_V + (<usize>j << 3));
      ssf(S_TMP, m++, e * e);
    }
    if (m < 3) return;
    const md = medianTmp(m);
    if (b == 0) m0 = md;
    else if (b == 1) m1 = md;
    else if (b == 2) m2 = md;
    else m3 = md;
  }
  const mean = 0.25 * (m0 + m1 + m2 + m3);
  const ca = 0.5 * (m0 - m2), sa = 0.5 * (m1 - m3);
  // (a bin spans +-22.5 degrees: its median sees about 0.9 of the cos(2 theta) amplitude)
  const amp = Math.sqrt(ca * ca + sa * sa) / 0.9;
  const lmin = Math.max(0.0, mean - amp);
  let ex = 2 * amp;
  const al = 0.5 * Math.atan2(sa, ca);
  // (clipped: the ramp seen is the unclipped one cut off, so C / slope reads the blur short by the clipped contrast
  // over the unclipped one; the band's narrowing along the motion tells by how much: clippedShift)
  let g: f64 = 1;
  if (clip != 0 && ex >= 1) {
    const d = <f64>clip * clippedShift(n, cx, cy, Math.cos(al), Math.sin(al));
    const l0 = Math.sqrt(ex);
    if (d > 0) {
      g = (l0 + 2 * d) / l0;
      ex *= g * g;
    }
  }
  // directional: a blur of 3 px or more along one direction, and its excess at least half the isotropic part
  if (ex < 9 || ex < 0.5 * lmin * g * g) return;
  mDx = Math.cos(al);
  mDy = Math.sin(al);
  mLen = Math.sqrt(ex);
  mSigma0 = Math.sqrt(lmin) / 2.5066;
  if (g > 1) {
    mClip = clip;
    mClipGain = g;
  }
}

/**
 * Under a directional blur on a clipped print, how far (px) the first pass's crossings along the motion (mx, my) lie
 * inside the ring's band beyond where the edges are (paper clipped: both edges' mid-level crossings move into the ink
 * by d along the motion, as the ramp's top is cut off; ink crushed: into the paper): from the band's width over the
 * outer radius per ray, (r_out - r_in) / r_out, constant around concentric projected circles, which narrows (or
 * widens) by 2 d |cos| / r_out along the motion. Its medians on rays within 30 degrees of the motion and beyond 60
 * degrees of it give d (negative where the band widens along the motion); 0 with too few rays.
 */
function clippedShift(n: i32, cx: f64, cy: f64, mx: f64, my: f64): f64 {
  let m = 0;
  let roSum: f64 = 0, cAl: f64 = 0;
  for (let k = 0; k < n; k++) {
    const ri = sf(S_ES, k);
    if (sf(S_EV, k) == 0 || ri <= 0) continue;
    const c = Math.abs(sf(S_COS, k) * mx + sf(S_SIN, k) * my);
    if (c < 0.866) continue;
    const ro = Math.hypot(sf(S_EX, k) - cx, sf(S_EY, k) - cy);
    if (ro <= ri) continue;
    ssf(S_TMP, m++, (ro - ri) / ro);
    roSum += ro;
    cAl += c;
  }
  if (m < 3) return 0;
  const qAl = medianTmp(m);
  const roAl = roSum / <f64>m, ca = cAl / <f64>m;
  let j = 0;
  let cX: f64 = 0;
  for (let k = 0; k < n; k++) {
    const ri = sf(S_ES, k);
    if (sf(S_EV, k) == 0 || ri <= 0) continue;
    const c = Math.abs(sf(S_COS, k) * mx + sf(S_SIN, k) * my);
    if (c > 0.5) continue;
    const ro = Math.hypot(sf(S_EX, k) - cx, sf(S_EY, k) - cy);
    if (ro <= ri) continue;
    ssf(S_TMP, j++, (ro - ri) / ro);
    cX += c;
  }
  if (j < 3) return 0;
  const qX = medianTmp(j);
  const cx2 = cX / <f64>j;
  // q(c) ~ q0 - 2 d c / r_out: d from the two groups' difference over their mean cosines (< 0: the band widens)
  return ((qX - qAl) * roAl) / (2 * Math.max(0.3, ca - cx2));
}

/** The blur's length along ray (dx, dy), px. */
@inline export function projLen(dx: f64, dy: f64): f64 {
  return mLen * Math.abs(dx * mDx + dy * mDy);
}

/**
 * How far beyond the edge, along ray (dx, dy) from the ellipse's centre, the blur smears ink out of the ring: half its
 * length across the edge, (L/2) |n.m|, over n.u (the ray meets a tilted ellipse's edge obliquely); at most r. The
 * ellipse's angle has cosine c and sine s; r is where the ray meets it.
 */
@inline export function smearReach(dx: f64, dy: f64, r: f64, a: f64, b: f64, c: f64, s: f64): f64 {
  const u = (dx * c + dy * s) * r, v = (-dx * s + dy * c) * r;
  const gu = u / (a * a), gv = v / (b * b);
  const nx = gu * c - gv * s, ny = gu * s + gv * c;
  const nl = Math.sqrt(nx * nx + ny * ny);
  if (!(nl > 0)) return 0;
  const nu = (nx * dx + ny * dy) / nl;
  return Math.min(r, (0.5 * mLen * Math.abs(nx * mDx + ny * mDy)) / nl / Math.max(0.3, nu));
}

/** The ray's ring level, or the true one where the blur along it (lp px) is longer than 0.8 of the ring's width w: it leaves no dark core. */
@inline export function trueRing(ring: f64, lp: f64, w: f64): f64 {
  return lp > 0.8 * w ? ringTrue : ring;
}

/** The ray's disc level, or the true one where the blur along it (lp px) may reach the disc's level samples (at 0.2 r_in .. 0.6 r_in). */
@inline export function trueDisc(disc: f64, lp: f64, ri: f64): f64 {
  return disc >= 0 && lp > 1.2 * ri ? discTrue : disc;
}

/**
 * Expected noise of an edge point (px) in the last refineRing, from its first pass (0 after clearMotion: refineFast): the image noise from the differences of neighbouring rays' ring and disc levels
 * (the light's slow change around the ring cancels in them; 1.4826 median / sqrt 2), over the median slope of the edge
 * points. A level crossing moves by noise / slope: under noise, low contrast and blur an edge point scatters that much.
 */
export function edgeNoisePx(): f64 {
  const n = lvN;
  if (slN < 8) return 0;
  let m = 0;
  for (let k = 0; k < n; k++) {
    const q = k + 1 < n ? k + 1 : 0;
    const r0 = load<f64>(LV_RING + (<usize>k << 3)), r1 = load<f64>(LV_RING + (<usize>q << 3));
    if (r0 >= 0 && r1 >= 0) ssf(S_TMP, m++, Math.abs(r1 - r0));
    const d0 = load<f64>(LV_DISC + (<usize>k << 3)), d1 = load<f64>(LV_DISC + (<usize>q << 3));
    if (d0 >= 0 && d1 >= 0) ssf(S_TMP, m++, Math.abs(d1 - d0));
  }
  if (m < 8) return 0;
  const sn = (1.4826 * medianTmp(m)) / Math.SQRT2;
  for (let j = 0; j < slN; j++) ssf(S_TMP, j, load<f64>(SL_V + (<usize>j << 3)));
  const sl = medianTmp(slN);
  return sl > 0 ? sn / sl : 0;
}
