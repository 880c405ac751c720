// The noise of registration from passes read from its own residuals (joint-solve.ts calls it after each round): across
// the track the residuals say how good the views' stated variances are; along a moving track, what is left beyond that
// is the frame times' jitter × speed. Pure math.
import { type CamParams, type Segment, type SolveOptions, viewWorld } from './joint-model.ts';

/** The frame-time jitter read from the residuals stays under this, s. */
const MAX_JITTER_S = 0.1;
/** Views of a marker slower than this tell nothing of the jitter, m/s. */
const MIN_JITTER_SPEED = 0.2;

/**
 * The noise model from the residuals of the current fit (`acrossF` × the stated variances across the track, `jitterS`
 * along it), or null with too few views to tell. The jitter never goes below the stated one (o.timeJitterS): a few
 * crossings' along-track errors are not independent per view. `moved`: the model changed by more than a tenth.
 */
export function readNoise(
  segments: Segment[],
  params: CamParams[],
  freeParams: number,
  acrossF: number,
  jitterS: number,
  o: SolveOptions,
): { acrossF: number; jitterS: number; moved: boolean } | null {
  let c2 = 0,
    k = 0,
    jw = 0,
    js = 0;
  for (const s of segments) {
    const sp2 = s.v[0] * s.v[0] + s.v[1] * s.v[1],
      sp = Math.sqrt(sp2);
    for (const v of s.views) {
      if (!v.inlier) continue;
      const p = params[v.cam],
        { x, tS } = viewWorld(p, v),
        tau = tS - s.tcS;
      const d = [x[0] - s.p0[0] - s.v[0] * tau, x[1] - s.p0[1] - s.v[1] * tau];
      // the stated variance across the track (the view's own and the segment's acceleration)
      const a = v.varM2 + ((o.accelSigma * tau * tau) / 2) ** 2;
      if (sp < 0.05) {
        c2 += (d[0] * d[0] + d[1] * d[1]) / a / 2;
        k++;
        continue;
      }
      const al = (d[0] * s.v[0] + d[1] * s.v[1]) / sp,
        ac = (d[1] * s.v[0] - d[0] * s.v[1]) / sp;
      c2 += (ac * ac) / a;
      k++;
      if (sp >= MIN_JITTER_SPEED) {
        jw += 1;
        js += (al * al - acrossF * a) / sp2;
      }
    }
  }
  if (k < 30) return null;
  // each segment's line takes 2 of its 2·n coordinates' freedom per axis; the cameras a few more
  const frac = Math.max(0.25, 1 - (4 * segments.length + freeParams) / Math.max(1, 2 * k));
  const f = Math.max(1e-4, c2 / (k * frac));
  const j = jw >= 30 ? Math.min(MAX_JITTER_S, Math.max(o.timeJitterS, Math.sqrt(Math.max(0, js / (jw * frac))))) : jitterS;
  return { acrossF: f, jitterS: j, moved: Math.abs(f - acrossF) > 0.1 * acrossF || Math.abs(j - jitterS) > 0.1 * jitterS };
}
