// The model of registration from passes (joint-solve.ts solves it): a camera's floor pose and lag, its views, the
// segments they form, coded markers' heading ties, and a segment's own straight line. Pure math.
import type { Vec2 } from '@roundel/geometry';
export type { Vec2 };

/** Floor pose `grid ← camera`: p = R(θ)·q + (tx, ty), and lag, s. */
export interface CamParams {
  theta: number;
  tx: number;
  ty: number;
  lagS: number;
}

/** One view: camera index into the solve's camera list, reported time (s), floor point in the camera's floor frame, variance (m²). */
export interface SegView {
  cam: number;
  tS: number;
  q: Vec2;
  varM2: number;
  inlier: boolean;
}

export interface Segment {
  views: SegView[];
  /** Window centre, world time (s). */
  tcS: number;
  /** Nuisance: position at tcS and velocity, world floor frame. */
  p0: Vec2;
  v: Vec2;
  /** The overlap it belongs to ('a|b') and the track it follows. */
  overlap: string;
}

/**
 * A coded marker's heading read by cameras a and b at one world time: θ_b − θ_a = d (joint-yaw.ts), with the variance
 * of that difference, rad².
 */
export interface YawTie {
  a: number;
  b: number;
  d: number;
  varRad2: number;
  inlier: boolean;
}

export interface SolveOptions {
  /** White acceleration of the marker within a segment, m/s² (1 σ). */
  accelSigma: number;
  /**
   * Jitter of the reported frame times, s (1 σ): it moves a view along the marker's velocity only. With estimateNoise
   * the least the fit assumes: residuals can say it is worse, never better (a few crossings' along-track errors are
   * not independent per view, and the fit must not believe them finer than a phone's stamps are known to be).
   */
  timeJitterS: number;
  /** Prior σ of each free camera's yaw (rad), position (m) and lag (s) about its starting value. */
  priorYaw: number;
  priorPos: number;
  priorLag: number;
  /** Read the views' noise (the stated variances' factor across the track, the frame-time jitter along it) from the residuals. */
  estimateNoise?: boolean;
  /** Views beyond this many robust σ of the residual are outliers (never below minRejectM). */
  outlierK: number;
  minRejectM: number;
}

export interface SolveResult {
  params: CamParams[];
  /** Covariance of the free cameras' (θ, tx, ty, L) (4×4 each, row-major), scaled by the a-posteriori variance factor χ²/dof. */
  cov: (number[] | null)[];
  chi2: number;
  dof: number;
  /** RMS residual of the inlier views, m. */
  rmsM: number;
  inliers: number;
  outliers: number;
  /** The last Gauss-Newton step moved no camera by more than SETTLED (0.1 mm, 0.006°, 0.05 ms). */
  converged: boolean;
  /** The noise model the fit ended with: factor on the stated variances across the track, frame-time jitter, s. */
  acrossFactor: number;
  timeJitterS: number;
  /** Heading ties used and rejected; RMS of the used ones' residuals, rad. */
  yawTies: number;
  yawOutliers: number;
  yawRmsRad: number;
  iterations: number;
}

const rot = (th: number, q: Vec2): Vec2 => {
  const c = Math.cos(th),
    s = Math.sin(th);
  return [c * q[0] - s * q[1], s * q[0] + c * q[1]];
};

/** World floor point and world time (s) of a view under camera params. */
export function viewWorld(p: CamParams, v: SegView): { x: Vec2; tS: number } {
  const r = rot(p.theta, v.q);
  return { x: [r[0] + p.tx, r[1] + p.ty], tS: v.tS - p.lagS };
}

/** Least-squares line (p0 at tc, v) through a segment's inlier views under the params (weights 1/var). */
export function fitSegmentLine(seg: Segment, params: CamParams[]): void {
  let sw = 0,
    st = 0,
    stt = 0;
  const sx = [0, 0],
    stx = [0, 0];
  for (const v of seg.views) {
    if (!v.inlier) continue;
    const w = 1 / v.varM2,
      { x, tS } = viewWorld(params[v.cam], v),
      tau = tS - seg.tcS;
    sw += w;
    st += w * tau;
    stt += w * tau * tau;
    for (let k = 0; k < 2; k++) {
      sx[k] += w * x[k];
      stx[k] += w * tau * x[k];
    }
  }
  const den = sw * stt - st * st;
  if (!(sw > 0)) return;
  if (!(den > 1e-12 * sw * sw)) {
    seg.p0 = [sx[0] / sw, sx[1] / sw];
    seg.v = [0, 0];
    return;
  }
  for (let k = 0; k < 2; k++) {
    const vk = (sw * stx[k] - st * sx[k]) / den;
    seg.v[k] = vk;
    seg.p0[k] = (sx[k] - vk * st) / sw;
  }
}
