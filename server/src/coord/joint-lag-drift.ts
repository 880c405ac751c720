// Guard rail of registration from passes: a lag that changed while collecting (a phone that got busy, a capture
// pipeline that restarted) fits no single lag, and a registration solved over it is off along the travel by speed ×
// the change. The collection's crossings are split at their middle time and each half solved on its own; a lag that
// differs between the halves by more than the registration may be off (and more than the halves' own uncertainty
// explains) refuses the result. Pure math.
import { type CamParams, type Segment, solveJoint, type SolveOptions } from './joint-solve.ts';

/** The two halves' lags may differ by this before it counts as a change, ms (a registered lag must be within 10 ms). */
export const LAG_DRIFT_MS = 10;
/** … and by this many standard deviations of their difference. */
const DRIFT_SIGMAS = 4;

export interface LagDrift {
  cam: number;
  firstMs: number;
  secondMs: number;
  stdMs: number;
}

const copy = (segs: Segment[]): Segment[] =>
  segs.map((g) => ({ ...g, p0: [g.p0[0], g.p0[1]], v: [g.v[0], g.v[1]], views: g.views.map((v) => ({ ...v, inlier: true })) }));

/** Free cameras whose lag (relative to the fixed origin) changed between the first and the second half of the crossings. */
export function lagDrifts(segs: Segment[], est: CamParams[], prior: CamParams[], free: boolean[], o: SolveOptions): LagDrift[] {
  if (segs.length < 4) return [];
  const mid = [...segs.map((g) => g.tcS)].sort((a, b) => a - b)[segs.length >> 1];
  const halves = [segs.filter((g) => g.tcS < mid), segs.filter((g) => g.tcS >= mid)];
  if (halves.some((h) => h.length < 2)) return [];
  let sols;
  try {
    sols = halves.map((h) => solveJoint(copy(h), est, prior, free, o));
  } catch {
    return []; // a half that cannot be solved on its own tells nothing
  }
  const out: LagDrift[] = [];
  for (let i = 0; i < est.length; i++) {
    const c1 = sols[0].cov[i],
      c2 = sols[1].cov[i];
    if (!free[i] || !c1 || !c2) continue;
    const a = sols[0].params[i].lagS * 1000,
      b = sols[1].params[i].lagS * 1000;
    const std = Math.sqrt(c1[15] + c2[15]) * 1000;
    // a half that does not know the lag (one direction of travel only) cannot tell a change
    if (Math.sqrt(c1[15]) * 1000 > LAG_DRIFT_MS || Math.sqrt(c2[15]) * 1000 > LAG_DRIFT_MS) continue;
    if (Math.abs(a - b) > Math.max(LAG_DRIFT_MS, DRIFT_SIGMAS * std)) out.push({ cam: i, firstMs: a, secondMs: b, stdMs: std });
  }
  return out;
}
