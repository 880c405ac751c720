// Reading the wasm core's records (src/layout.ts) out of its memory into the public shapes (src/types.ts).

import {
  B_A,
  B_ANGLE,
  B_B,
  B_BBOX_X0,
  B_BBOX_X1,
  B_BBOX_Y0,
  B_BBOX_Y1,
  B_CX,
  B_CY,
  B_MEAN,
  B_PIXELS,
  B_REFINED,
  B_THRESHOLD,
  BF,
  PR_CODE,
  PR_R,
  PR_SEG_CX,
  PR_SEG_CY,
  PR_SEG_R,
  PR_X,
  PR_Y,
  PRF,
  PROBE_NONE,
  R_BBOX_X0,
  R_BBOX_X1,
  R_BBOX_Y0,
  R_BBOX_Y1,
  R_BLUR_SIGMA,
  R_DISC_BRIGHTNESS,
  R_INNER_A,
  R_INNER_ANGLE,
  R_INNER_B,
  R_INNER_CX,
  R_INNER_CY,
  R_INNER_PIXELS,
  R_OUTER_A,
  R_OUTER_ANGLE,
  R_OUTER_B,
  R_OUTER_CX,
  R_OUTER_CY,
  R_OUTER_PIXELS,
  R_RING_BRIGHTNESS,
  R_ROUNDNESS,
  R_SCORE,
  R_THRESHOLD,
  RF,
} from './layout.ts';
import { rejectionReasons, type Blob, type Explanation, type Target } from './types.ts';

/** The count target records at f64 index base (ids not decoded yet). */
export function readTargets(f: Float64Array, base: number, count: number): Target[] {
  const out: Target[] = [];
  for (let i = 0; i < count; i++) {
    const r = base + i * RF;
    out.push({
      outer: { cx: f[r + R_OUTER_CX], cy: f[r + R_OUTER_CY], a: f[r + R_OUTER_A], b: f[r + R_OUTER_B], angle: f[r + R_OUTER_ANGLE] },
      inner: { cx: f[r + R_INNER_CX], cy: f[r + R_INNER_CY], a: f[r + R_INNER_A], b: f[r + R_INNER_B], angle: f[r + R_INNER_ANGLE] },
      outerPixels: f[r + R_OUTER_PIXELS],
      innerPixels: f[r + R_INNER_PIXELS],
      ringBrightness: f[r + R_RING_BRIGHTNESS],
      discBrightness: f[r + R_DISC_BRIGHTNESS],
      threshold: f[r + R_THRESHOLD],
      score: f[r + R_SCORE],
      bbox: { x0: f[r + R_BBOX_X0], y0: f[r + R_BBOX_Y0], x1: f[r + R_BBOX_X1], y1: f[r + R_BBOX_Y1] },
      blurSigmaPx: f[r + R_BLUR_SIGMA],
      innerRoundness: f[r + R_ROUNDNESS],
    });
  }
  return out;
}

/** The n blob records at f64 index base; dark = false: the scan ran on the inverted frame, so grey levels are turned back. */
export function readBlobs(f: Float64Array, base: number, n: number, dark: boolean): Blob[] {
  const out: Blob[] = [];
  for (let i = 0; i < n; i++) {
    const r = base + i * BF;
    out.push({
      cx: f[r + B_CX],
      cy: f[r + B_CY],
      pixels: f[r + B_PIXELS],
      a: f[r + B_A],
      b: f[r + B_B],
      angle: f[r + B_ANGLE],
      mean: dark ? f[r + B_MEAN] : 255 - f[r + B_MEAN],
      bbox: { x0: f[r + B_BBOX_X0], y0: f[r + B_BBOX_Y0], x1: f[r + B_BBOX_X1], y1: f[r + B_BBOX_Y1] },
      refined: f[r + B_REFINED] > 0,
      threshold: dark ? f[r + B_THRESHOLD] : 256 - f[r + B_THRESHOLD],
    });
  }
  return out;
}

/** Writes probe records (the points explain() asks about) at f64 index base. */
export function writeProbes(f: Float64Array, base: number, points: { u: number; v: number; rPx: number }[]): void {
  points.forEach((q, k) => {
    const r = base + k * PRF;
    f[r + PR_X] = q.u;
    f[r + PR_Y] = q.v;
    f[r + PR_R] = q.rPx;
  });
}

/** The answers of the n probe records at f64 index base. */
export function readProbes(f: Float64Array, base: number, n: number): Explanation[] {
  const out: Explanation[] = [];
  for (let k = 0; k < n; k++) {
    const r = base + k * PRF,
      code = f[r + PR_CODE];
    if (code === PROBE_NONE) out.push({ code: null, reason: 'no segment', segment: null });
    else
      out.push({
        code,
        reason: rejectionReasons[code] ?? `code ${code}`,
        segment: { cx: f[r + PR_SEG_CX], cy: f[r + PR_SEG_CY], radiusPx: f[r + PR_SEG_R] },
      });
  }
  return out;
}
