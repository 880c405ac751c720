// Joint solve of every camera's floor pose AND lag from the robots' own passes (see joint-registration.ts for the
// collection, readiness and guard rails). Pure math, no state.
//
// Model. Camera C at floor pose (θ, tx, ty) with lag L (its frames show the world L seconds before the capture time it
// reports, on the hub clock) saw the marker at floor point q at reported time t: the marker was at R(θ)q + t_C at world
// time t − L. A "segment" is a short window (≤ 2·halfWindowS) in which two neighbouring cameras saw the same marker:
// while both see it (an overlap), or one just before and the other just after (a hand-off, bridged by the marker's
// velocity). In it the marker moves at constant velocity: p(τ) = p0 + v·τ, τ = world time − the window's centre, with
// white acceleration σa (a view τ away from the centre gets (σa·τ²/2)² more variance). Every segment has its own
// (p0, v), eliminated by a Schur complement, so what is left are the cameras' (θ, tx, ty, L). A still marker fixes
// the offset; motion in two directions separates an offset along the travel from a lag (one direction alone cannot).
// The origin camera is fixed (its pose and its lag 0: world time is its time). A weak prior on the starting (grid)
// pose keeps cameras without data solvable; their standard deviations then stay at the prior's.
import { solveLinear } from '@roundel/geometry';
import {
  type CamParams,
  fitSegmentLine,
  type Segment,
  type SegView,
  type SolveOptions,
  type SolveResult,
  type Vec2,
  viewWorld,
  type YawTie,
} from './joint-model.ts';

import { readNoise } from './joint-noise.ts';
import { rejectTies, tieResidualOf, tieVarianceFactor } from './joint-yaw.ts';

export { fitSegmentLine, viewWorld } from './joint-model.ts';
export type { CamParams, Segment, SegView, SolveOptions, SolveResult, Vec2, YawTie } from './joint-model.ts';

/** Gauss-Newton stops when no step moves a camera by more than this (m, or rad / 2, or s × 2): a micrometre. */
const CONVERGED = 1e-6;
/** Gauss-Newton steps per solve at most (a solve runs in the hub's tick: its cost must stay bounded); a fit still moving
 * by more than SETTLED after them has not converged. */
const MAX_ITERATIONS = 30;
const SETTLED = 1e-4;

/**
 * Gauss-Newton over the free cameras' (θ, tx, ty, L) and every segment's (p0, v), segments eliminated per block.
 * `free[i]` = camera i is solved (false: fixed, e.g. the origin). `prior` = the starting params the prior pulls to.
 */
export function solveJoint(
  segments: Segment[],
  start: CamParams[],
  prior: CamParams[],
  free: boolean[],
  o: SolveOptions,
  ties: YawTie[] = [],
): SolveResult {
  const params = start.map((p) => ({ ...p }));
  const idx: number[] = [];
  let nf = 0;
  for (let i = 0; i < params.length; i++) idx.push(free[i] ? nf++ : -1);
  const n = nf * 4;
  const priorW = [1 / o.priorYaw ** 2, 1 / o.priorPos ** 2, 1 / o.priorPos ** 2, 1 / o.priorLag ** 2];
  for (const s of segments) fitSegmentLine(s, params);
  let iterations = 0;
  let Hred: number[] = [];
  // 2 × 2 weight of a view: its variance across the track, and along it that plus frame-time jitter × speed
  // the noise model: the views' stated variance × acrossF across the track, plus the frame-time jitter × speed along it;
  // both are read from the residuals when o.estimateNoise (the stated values are where they start)
  let acrossF = 1,
    jitterS = o.timeJitterS;
  const acrossVar = (s: Segment, v: SegView, p: CamParams) => {
    const tau = v.tS - p.lagS - s.tcS;
    return acrossF * (v.varM2 + ((o.accelSigma * tau * tau) / 2) ** 2);
  };
  const weightOf = (s: Segment, v: SegView, p: CamParams): [number, number, number] => {
    const across = acrossVar(s, v, p);
    const sp2 = s.v[0] * s.v[0] + s.v[1] * s.v[1];
    const along = across + jitterS ** 2 * sp2;
    if (!(sp2 > 1e-8)) return [1 / across, 0, 1 / across];
    const ux = s.v[0] ** 2 / sp2,
      uy = s.v[1] ** 2 / sp2,
      uxy = (s.v[0] * s.v[1]) / sp2;
    const wa = 1 / across,
      wl = 1 / along;
    // W = wa (I − u uᵀ) + wl u uᵀ
    return [wa * (1 - ux) + wl * ux, (wl - wa) * uxy, wa * (1 - uy) + wl * uy];
  };
  const quad = (W: [number, number, number], a: number[], b: number[]) =>
    a[0] * (W[0] * b[0] + W[1] * b[1]) + a[1] * (W[1] * b[0] + W[2] * b[1]);
  const step = (): number => {
    const H = new Array<number>(n * n).fill(0),
      g = new Array<number>(n).fill(0);
    const back: { s: Segment; Hss: number[]; Hsc: Map<number, number[]>; gs: number[] }[] = [];
    for (const s of segments) {
      const Hss = new Array<number>(16).fill(0),
        gs = [0, 0, 0, 0];
      const Hsc = new Map<number, number[]>(); // camera column block c → 4×4 (segment rows × camera cols)
      const Hcc = new Map<number, number[]>();
      const gc = new Map<number, number[]>();
      // per view: r = R(θ)q + t − p0 − v·τ; the segment's columns JS = ∂r/∂(p0x, p0y, vx, vy), the camera's JC =
      // ∂r/∂(θ, tx, ty, L) (two rows each, one per floor axis), accumulated as JᵀW r and JᵀW J without temporaries
      const S = new Float64Array(8),
        C = new Float64Array(8),
        WS = new Float64Array(8),
        WC = new Float64Array(8);
      for (const v of s.views) {
        if (!v.inlier) continue;
        const p = params[v.cam],
          ci = idx[v.cam];
        const w = weightOf(s, v, p);
        const c = Math.cos(p.theta),
          sn = Math.sin(p.theta);
        const rq0 = c * v.q[0] - sn * v.q[1],
          rq1 = sn * v.q[0] + c * v.q[1],
          tau = v.tS - p.lagS - s.tcS;
        const r0 = rq0 + p.tx - s.p0[0] - s.v[0] * tau,
          r1 = rq1 + p.ty - s.p0[1] - s.v[1] * tau;
        // column k of JS is (S[2k], S[2k+1]); of JC (C[2k], C[2k+1])
        S.fill(0);
        S[0] = -1;
        S[3] = -1;
        S[4] = -tau;
        S[7] = -tau;
        C[0] = -rq1;
        C[1] = rq0;
        C[2] = 1;
        C[3] = 0;
        C[4] = 0;
        C[5] = 1;
        C[6] = s.v[0];
        C[7] = s.v[1];
        const wr0 = w[0] * r0 + w[1] * r1,
          wr1 = w[1] * r0 + w[2] * r1;
        for (let a = 0; a < 4; a++) {
          WS[2 * a] = w[0] * S[2 * a] + w[1] * S[2 * a + 1];
          WS[2 * a + 1] = w[1] * S[2 * a] + w[2] * S[2 * a + 1];
          gs[a] += S[2 * a] * wr0 + S[2 * a + 1] * wr1;
        }
        for (let a = 0; a < 4; a++) for (let b = 0; b < 4; b++) Hss[a * 4 + b] += S[2 * a] * WS[2 * b] + S[2 * a + 1] * WS[2 * b + 1];
        if (ci >= 0) {
          let sc = Hsc.get(ci);
          if (!sc) Hsc.set(ci, (sc = new Array<number>(16).fill(0)));
          let cc = Hcc.get(ci);
          if (!cc) Hcc.set(ci, (cc = new Array<number>(16).fill(0)));
          let gcc = gc.get(ci);
          if (!gcc) gc.set(ci, (gcc = [0, 0, 0, 0]));
          for (let a = 0; a < 4; a++) {
            WC[2 * a] = w[0] * C[2 * a] + w[1] * C[2 * a + 1];
            WC[2 * a + 1] = w[1] * C[2 * a] + w[2] * C[2 * a + 1];
            gcc[a] += C[2 * a] * wr0 + C[2 * a + 1] * wr1;
          }
          for (let a = 0; a < 4; a++)
            for (let b = 0; b < 4; b++) {
              sc[a * 4 + b] += S[2 * a] * WC[2 * b] + S[2 * a + 1] * WC[2 * b + 1];
              cc[a * 4 + b] += C[2 * a] * WC[2 * b] + C[2 * a + 1] * WC[2 * b + 1];
            }
        }
      }
      // a segment whose views share one time fixes no velocity: a tiny prior (v = its current value) keeps it solvable
      const reg = 1e-9 * (Hss[0] + Hss[5] + 1);
      for (let a = 0; a < 4; a++) Hss[a * 5] += reg;
      for (const [ci, cc] of Hcc) {
        const c = Number(ci);
        for (let a = 0; a < 4; a++) for (let b = 0; b < 4; b++) H[(c * 4 + a) * n + c * 4 + b] += cc[a * 4 + b];
      }
      for (const [c, gcc] of gc) for (let a = 0; a < 4; a++) g[c * 4 + a] += gcc[a];
      // Schur: H −= Hcsᵀ Hss⁻¹ Hsc, g −= Hcsᵀ Hss⁻¹ gs
      const cams = [...Hsc.keys()];
      const X = new Map<number, number[][]>(); // Hss⁻¹ · Hsc[c] columns
      for (const c of cams) {
        const sc = Hsc.get(c)!;
        const cols: number[][] = [];
        for (let b = 0; b < 4; b++)
          cols.push(
            solveLinear(
              Hss,
              [0, 1, 2, 3].map((a) => sc[a * 4 + b]),
              4,
            ),
          );
        X.set(c, cols);
      }
      const y = solveLinear(Hss, gs, 4);
      for (const c1 of cams) {
        const sc1 = Hsc.get(c1)!;
        for (const c2 of cams) {
          const X2 = X.get(c2)!;
          for (let a = 0; a < 4; a++)
            for (let b = 0; b < 4; b++) {
              let s2 = 0;
              for (let k = 0; k < 4; k++) s2 += sc1[k * 4 + a] * X2[b][k];
              H[(c1 * 4 + a) * n + c2 * 4 + b] -= s2;
            }
        }
        for (let a = 0; a < 4; a++) {
          let s2 = 0;
          for (let k = 0; k < 4; k++) s2 += sc1[k * 4 + a] * y[k];
          g[c1 * 4 + a] -= s2;
        }
      }
      back.push({ s, Hss, Hsc, gs });
    }
    // heading ties: r = θ_b − θ_a − d, ∂r/∂θ_b = 1, ∂r/∂θ_a = −1; weighted on the views' footing (tieScale)
    for (const t of ties) {
      if (!t.inlier || !tieScale) continue;
      const w = tieScale / t.varRad2,
        r = tieResidual(t),
        ca = idx[t.a],
        cb = idx[t.b];
      if (ca >= 0) {
        H[ca * 4 * n + ca * 4] += w;
        g[ca * 4] -= w * r;
      }
      if (cb >= 0) {
        H[cb * 4 * n + cb * 4] += w;
        g[cb * 4] += w * r;
      }
      if (ca >= 0 && cb >= 0) {
        H[ca * 4 * n + cb * 4] -= w;
        H[cb * 4 * n + ca * 4] -= w;
      }
    }
    for (let i = 0; i < params.length; i++) {
      const c = idx[i];
      if (c < 0) continue;
      const p = params[i],
        q = prior[i];
      const d = [p.theta - q.theta, p.tx - q.tx, p.ty - q.ty, p.lagS - q.lagS];
      for (let a = 0; a < 4; a++) {
        H[(c * 4 + a) * n + c * 4 + a] += priorW[a];
        g[c * 4 + a] += priorW[a] * d[a];
      }
    }
    Hred = H;
    const dc = n ? solveLinear(H, g, n) : [];
    let biggest = 0;
    for (let i = 0; i < params.length; i++) {
      const c = idx[i];
      if (c < 0) continue;
      const p = params[i];
      // a trust region: at most 1°, 5 cm and 50 ms per step (a wrong match far off cannot throw the fit away at once)
      const k = Math.min(
        1,
        (1 * Math.PI) / 180 / Math.abs(dc[c * 4] || 1e-30),
        0.05 / Math.abs(dc[c * 4 + 1] || 1e-30),
        0.05 / Math.abs(dc[c * 4 + 2] || 1e-30),
        0.05 / Math.abs(dc[c * 4 + 3] || 1e-30),
      );
      for (let a = 0; a < 4; a++) dc[c * 4 + a] *= k;
      p.theta -= dc[c * 4];
      p.tx -= dc[c * 4 + 1];
      p.ty -= dc[c * 4 + 2];
      p.lagS -= dc[c * 4 + 3];
      biggest = Math.max(biggest, Math.abs(dc[c * 4]) * 2, Math.abs(dc[c * 4 + 1]), Math.abs(dc[c * 4 + 2]), Math.abs(dc[c * 4 + 3]) * 0.5);
    }
    for (const { s, Hss, Hsc, gs } of back) {
      const rhs = [...gs];
      for (const [c, sc] of Hsc) for (let a = 0; a < 4; a++) for (let b = 0; b < 4; b++) rhs[a] -= sc[a * 4 + b] * dc[c * 4 + b];
      const ds = solveLinear(Hss, rhs, 4);
      s.p0[0] -= ds[0];
      s.p0[1] -= ds[1];
      s.v[0] -= ds[2];
      s.v[1] -= ds[3];
    }
    return biggest;
  };
  const tieResidual = (t: YawTie) => tieResidualOf(t, params);
  const residuals = () => {
    // r: the residual's length, m; m2: its squared Mahalanobis length under the view's weight
    const out: { v: SegView; r: number; m2: number }[] = [];
    for (const s of segments)
      for (const v of s.views) {
        const p = params[v.cam],
          { x, tS } = viewWorld(p, v),
          tau = tS - s.tcS;
        const d = [x[0] - s.p0[0] - s.v[0] * tau, x[1] - s.p0[1] - s.v[1] * tau];
        out.push({ v, r: Math.hypot(d[0], d[1]), m2: quad(weightOf(s, v, p), d, d) });
      }
    return out;
  };
  // The views' stated variances are a model (the residuals often say they are 10× better or worse); the ties' come from
  // the reads' own scatter. So the ties join once the views' variance factor is known (a first round without them),
  // weighted by it: each kind then counts for what it is really worth.
  let tieScale = 0;
  const viewFactor = (): number => {
    let c2 = 0,
      k = 0;
    for (const x of residuals())
      if (x.v.inlier) {
        c2 += x.m2;
        k++;
      }
    const d = 2 * k - 4 * segments.length - n;
    return d >= 30 ? Math.max(1e-4, c2 / d) : 1;
  };
  // … and the ties' own factor, from their residuals (the reads' noise as the cameras estimated it, and what misreads
  // left in it): with enough of them, each kind's weight follows its own scatter
  const tieFactor = () => tieVarianceFactor(ties, params);
  const estimateNoise = (): boolean => {
    const r = readNoise(segments, params, n, acrossF, jitterS, o);
    if (!r) return false;
    acrossF = r.acrossF;
    jitterS = r.jitterS;
    return r.moved;
  };
  let lastStep = Infinity;
  for (let round = 0; round < 5 && iterations < MAX_ITERATIONS; round++) {
    for (let it = 0; it < 12; it++) {
      iterations++;
      lastStep = step();
      if (lastStep < CONVERGED || iterations >= MAX_ITERATIONS) break;
    }
    const remodelled = o.estimateNoise ? estimateNoise() : false;
    // the ties' factor can only be read once they took part in the fit (before that their residuals are the prior's)
    const joined = tieScale > 0 || !ties.length,
      before = tieScale;
    if (ties.length) tieScale = viewFactor() / (joined ? tieFactor() : 1);
    const settled = joined && Math.abs(tieScale - before) <= 0.1 * before;
    // robust rejection: normalised residuals beyond outlierK · 1.4826 · MAD (and beyond minRejectM)
    const res = residuals();
    const norm = res
      .filter((x) => x.v.inlier)
      .map((x) => Math.sqrt(x.m2))
      .sort((a, b) => a - b);
    const mad = norm.length ? norm[norm.length >> 1] : 0;
    let changed = false;
    for (const x of res) {
      const keep = x.r <= o.minRejectM || Math.sqrt(x.m2) <= o.outlierK * 1.4826 * mad;
      if (keep !== x.v.inlier) {
        x.v.inlier = keep;
        changed = true;
      }
    }
    if (rejectTies(ties, params, o.outlierK)) changed = true;
    if (!changed && settled && !remodelled) break;
    for (const s of segments) fitSegmentLine(s, params);
  }
  if (n && !Hred.length) step();
  const res = residuals();
  let chi2 = 0,
    inl = 0,
    ss = 0;
  for (const x of res)
    if (x.v.inlier) {
      chi2 += x.m2;
      ss += x.r * x.r;
      inl++;
    }
  let tieIn = 0,
    tieSs = 0;
  for (const t of ties)
    if (t.inlier) {
      const r = tieResidual(t);
      chi2 += (tieScale * r * r) / t.varRad2;
      tieSs += r * r;
      tieIn++;
    }
  const dof = Math.max(1, 2 * inl + tieIn - 4 * segments.length - n);
  // a-posteriori variance factor: the views' stated variances (their stdM) are a model; with enough degrees of freedom
  // the residuals say how good they really are (never below a hundredth of the stated variance). It scales what the
  // views know, not the prior: a direction only the prior holds (one camera's lag and its offset along the travel when
  // it saw the marker drive one way only) keeps the prior's spread however small the residuals are
  const scale = dof >= 30 ? Math.max(0.01, chi2 / dof) : Math.max(1, chi2 / dof);
  const cov = cameraCovariances(Hred, idx, scale, priorW);
  return {
    params,
    cov,
    chi2,
    dof,
    rmsM: inl ? Math.sqrt(ss / inl) : NaN,
    inliers: inl,
    outliers: res.length - inl,
    converged: lastStep < SETTLED,
    acrossFactor: acrossF,
    timeJitterS: jitterS,
    yawTies: tieIn,
    yawOutliers: ties.length - tieIn,
    yawRmsRad: tieIn ? Math.sqrt(tieSs / tieIn) : NaN,
    iterations,
  };
}

/**
 * Each free camera's 4 × 4 block of (H_views / scale + H_prior)⁻¹ (row-major), H = H_views + H_prior the normal matrix
 * of the last step (its prior the diagonal priorW per camera) and scale the a-posteriori variance factor; null for a
 * fixed camera.
 */
function cameraCovariances(Hfull: number[], idx: number[], scale: number, priorW: number[]): (number[] | null)[] {
  const n = Math.round(Math.sqrt(Hfull.length));
  const H = Hfull.map((x) => x / scale);
  for (let k = 0; k < n; k++) H[k * n + k] += priorW[k % 4] * (1 - 1 / scale);
  return idx.map((c) => {
    if (c < 0 || !n) return null;
    const block = new Array<number>(16).fill(0);
    for (let b = 0; b < 4; b++) {
      const e = new Array<number>(n).fill(0);
      e[c * 4 + b] = 1;
      const col = solveLinear(H, e, n);
      for (let a = 0; a < 4; a++) block[a * 4 + b] = col[c * 4 + a];
    }
    return block;
  });
}
