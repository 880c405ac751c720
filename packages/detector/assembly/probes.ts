// Probes (a debugging aid behind explain()): for each probe point, which test ended the segment nearest to it.
// A probe record (src/layout.ts: PRF f64 at probeP) holds the point and its expected outer radius (in), the match
// score and code of the nearest segment (PROBE_ACCEPTED, PROBE_NONE or a rejection code) and the segment's centroid
// and radius (half its mean box side) (out).

import { PR_CODE, PR_R, PR_SCORE, PR_SEG_CX, PR_SEG_CY, PR_SEG_R, PR_X, PR_Y, PRF, PROBE_NONE } from '../src/layout';
import { H, W, lab, labelBase } from './memory';
import { fSx, fSy, fX0, fX1, fY0, fY1 } from './fill';

let probeP: usize = 0;
/** Probe records set (0: probing off). */
export let probeN: i32 = 0;
/** The segment tryRing filled last: centroid and radius. */
let segCx: f64 = 0, segCy: f64 = 0, segR: f64 = 0;

/** Sets n probe records at p (x, y, r filled in by the caller) and clears their answers; n = 0 switches probing off. */
export function setProbes(p: usize, n: i32): void {
  probeP = p;
  probeN = n;
  for (let k = 0; k < n; k++) {
    const q = p + (<usize>(k * PRF) << 3);
    store<f64>(q, 1e30, PR_SCORE << 3);
    store<f64>(q, <f64>PROBE_NONE, PR_CODE << 3);
  }
}

/** Bit k set: probe k's own pixel was unlabelled before the current tryRing's dark fill (first 32 probes). */
let probeFree: u32 = 0;

function probePixelFree(k: i32): bool {
  const q = probeP + (<usize>(k * PRF) << 3);
  const x = <i32>Math.round(load<f64>(q, PR_X << 3)), y = <i32>Math.round(load<f64>(q, PR_Y << 3));
  return x >= 0 && y >= 0 && x < W && y < H && lab(y * W + x) < labelBase;
}

/** Before tryRing's dark fill (when probing): notes which probes' pixels are still unlabelled. */
@inline export function probeBeforeFill(): void {
  if (probeN > 0) {
    probeFree = 0;
    for (let k = 0; k < min(probeN, 32); k++) if (probePixelFree(k)) probeFree |= 1 << k;
  }
}

/** After tryRing's dark fill of nR pixels from (sx, sy) (when probing): the segment's centroid and radius. */
@inline export function probeSegment(sx: i32, sy: i32, nR: i32): void {
  if (probeN > 0) {
    segCx = <f64>sx + <f64>fSx / <f64>nR;
    segCy = <f64>sy + <f64>fSy / <f64>nR;
    segR = 0.25 * <f64>(fX1 - fX0 + fY1 - fY0 + 2);
  }
}

/**
 * Offers the segment last filled by tryRing (segCx, segCy, segR) with its outcome to every probe it is near. A dark
 * segment that swallowed the probe's own pixel (the centre of a white disc, taken for ink by a fill that leaked) is
 * the answer whatever its size: it is why nothing was found there.
 */
export function probeOffer(code: i32): void {
  for (let k = 0; k < probeN; k++) {
    const q = probeP + (<usize>(k * PRF) << 3);
    const x = load<f64>(q, PR_X << 3), y = load<f64>(q, PR_Y << 3), r = Math.max(1.0, load<f64>(q, PR_R << 3));
    const d = Math.sqrt((segCx - x) * (segCx - x) + (segCy - y) * (segCy - y));
    const swallowed = k < 32 && (probeFree & (1 << k)) != 0 && !probePixelFree(k);
    if (swallowed && load<f64>(q, PR_SCORE << 3) > -1) {
      probeAnswer(q, -1, code);
      continue;
    }
    if (d > r) continue;
    const score = d / r + Math.abs(Math.log(Math.max(0.5, segR) / r));
    if (score < load<f64>(q, PR_SCORE << 3)) probeAnswer(q, score, code);
  }
}

/** Writes the current segment as probe record q's answer, with its match score (-1: it swallowed the probe's pixel). */
@inline function probeAnswer(q: usize, score: f64, code: i32): void {
  store<f64>(q, score, PR_SCORE << 3);
  store<f64>(q, <f64>code, PR_CODE << 3);
  store<f64>(q, segCx, PR_SEG_CX << 3);
  store<f64>(q, segCy, PR_SEG_CY << 3);
  store<f64>(q, segR, PR_SEG_R << 3);
}
