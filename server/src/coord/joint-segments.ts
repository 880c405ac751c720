// The segments registration from passes solves over: two neighbouring cameras seeing one marker at once, or one just
// before the other (a hand-off), each camera's views steady (straight, no acceleration) within the segment's window.
import { solveLinear } from '@roundel/geometry';
import { type CamParams, fitSegmentLine, type Segment, type SegView, viewWorld, type Vec2 } from './joint-solve.ts';

/** One camera's view of a marker on its own floor: hub-clock time, floor point, variance, tracklet. */
export interface View {
  tMs: number;
  q: Vec2;
  varM2: number;
  track: string;
  /** A coded marker's heading in the camera's floor frame, rad (joint-yaw.ts ties cameras' yaws with it). */
  yaw?: number;
  /** The camera's clock offset (hub − camera, ms) tMs was mapped with (JointRegistration.retimeWith). */
  offMs?: number;
}

/** Each camera's views in a segment must lie on a constant-velocity line to this RMS, m … */
const STRAIGHT_RMS_M = 0.004;
/** … and accelerate by less than this (a quadratic fit), m/s². */
const STEADY_ACCEL_MPS2 = 0.15;

/** What the segments are built from: the overlapping camera pairs (indices), each camera's views, the windows. */
export interface SegmentInput {
  overlaps: [number, number][];
  views: View[][];
  slotIds: string[];
  halfWindowMs: number;
  maxGapMs: number;
  matchRadiusM: number;
}

export function buildSegments(input: SegmentInput, params: CamParams[]): Segment[] {
  const W = input.halfWindowMs / 1000,
    gap = input.maxGapMs / 1000;
  const out: Segment[] = [];
  for (const [ia, ib] of input.overlaps) {
    const byTrack = (i: number) => {
      const m = new Map<string, SegView[]>();
      for (const v of input.views[i]) {
        let l = m.get(v.track);
        if (!l) m.set(v.track, (l = []));
        l.push({ cam: i, tS: v.tMs / 1000, q: v.q, varM2: v.varM2, inlier: true });
      }
      return m;
    };
    const A = byTrack(ia),
      B = byTrack(ib);
    for (const [ka, va] of A)
      for (const [kb, vb] of B) {
        if ((ka.startsWith('m') || kb.startsWith('m')) && ka !== kb) continue;
        const wt = (v: SegView) => v.tS - params[v.cam].lagS;
        if (wt(va[0]) > wt(vb[vb.length - 1]) + gap || wt(vb[0]) > wt(va[va.length - 1]) + gap) continue;
        const all = [...va, ...vb].sort((x, y) => wt(x) - wt(y));
        const times = all.map(wt);
        // the views within ±half of t: a binary search narrows the range, the exact test decides (O(log n), not O(n),
        // per window: a coded marker's one track can hold every view of a long collection)
        const near = (t: number, half: number): SegView[] => {
          const first = (x: number) => {
            let a = 0,
              b = times.length;
            while (a < b) {
              const m = (a + b) >> 1;
              if (times[m] < x) a = m + 1;
              else b = m;
            }
            return a;
          };
          return all.slice(first(t - half - 1e-6), first(t + half + 1e-6)).filter((v) => Math.abs(wt(v) - t) <= half);
        };
        // candidate windows centred on each view: score = fewer of the two cameras' views in it
        const cand: { c: number; score: number }[] = [];
        let lo = 0,
          hi = 0;
        const cnt = [0, 0];
        for (let c = 0; c < all.length; c++) {
          const t = wt(all[c]);
          while (hi < all.length && wt(all[hi]) <= t + W) {
            cnt[all[hi].cam === ia ? 0 : 1]++;
            hi++;
          }
          while (wt(all[lo]) < t - W) {
            cnt[all[lo].cam === ia ? 0 : 1]--;
            lo++;
          }
          const score = Math.min(cnt[0], cnt[1]);
          if (score >= 3) cand.push({ c, score });
        }
        cand.sort((x, y) => y.score - x.score);
        const picked: number[] = [];
        for (const { c } of cand) {
          const t = wt(all[c]);
          if (picked.some((p) => Math.abs(p - t) < 2 * W)) continue;
          // the window shrinks (to 250 ms at least) until the marker moves on a straight line at constant speed in
          // it (a robot turning, accelerating or braking near the hand-off); a window that never does is not used
          let half = W,
            vs = near(t, half),
            steady = false;
          for (;;) {
            if (isSteady(vs, params, t)) {
              steady = true;
              break;
            }
            if (half <= 0.25) break;
            half = Math.max(0.25, half * 0.7);
            vs = near(t, half);
          }
          if (!steady) continue;
          if (vs.filter((v) => v.cam === ia).length < 3 || vs.filter((v) => v.cam === ib).length < 3) continue;
          // the two cameras must agree on where the marker is at the window's centre (plain markers: the same one;
          // two robots that pass one after the other are not), each camera's views carried there along their own line
          const at = (cam: number): Vec2 => {
            const seg: Segment = { views: vs.filter((v) => v.cam === cam), tcS: t, p0: [0, 0], v: [0, 0], overlap: '' };
            fitSegmentLine(seg, params);
            return seg.p0;
          };
          const pa = at(ia),
            pb = at(ib);
          if (!(Math.hypot(pa[0] - pb[0], pa[1] - pb[1]) <= input.matchRadiusM)) continue;
          picked.push(t);
          out.push({
            views: vs.map((v) => ({ ...v, inlier: true })),
            tcS: t,
            p0: [0, 0],
            v: [0, 0],
            overlap: `${input.slotIds[ia]}|${input.slotIds[ib]}`,
          });
        }
      }
  }
  return out;
}

/**
 * Each camera's views of the window lie on a straight line at constant speed (little acceleration in a quadratic fit,
 * a small residual from a line). Checked per camera: before the fit, two cameras disagree by their placement and lag.
 */
function isSteady(vs: SegView[], params: CamParams[], tc: number): boolean {
  for (const cam of new Set(vs.map((v) => v.cam))) {
    const pts = vs
      .filter((v) => v.cam === cam)
      .map((v) => {
        const w = viewWorld(params[v.cam], v);
        return { x: w.x, tau: w.tS - tc };
      });
    if (pts.length < 5) continue; // too few to tell (the other camera's views decide)
    const A = new Array<number>(9).fill(0),
      bx = [0, 0, 0],
      by = [0, 0, 0];
    for (const { x, tau } of pts) {
      const f = [1, tau, tau * tau];
      for (let i = 0; i < 3; i++) {
        bx[i] += f[i] * x[0];
        by[i] += f[i] * x[1];
        for (let j = 0; j < 3; j++) A[i * 3 + j] += f[i] * f[j];
      }
    }
    let cx: number[], cy: number[];
    try {
      cx = solveLinear(A, bx, 3);
      cy = solveLinear(A, by, 3);
    } catch {
      return false;
    }
    if (2 * Math.hypot(cx[2], cy[2]) > STEADY_ACCEL_MPS2) return false;
    const n = A[0],
      st = A[1],
      stt = A[4],
      den = n * stt - st * st;
    if (!(den > 0)) continue;
    let ss = 0;
    for (const k of [0, 1]) {
      const b = k ? by : bx,
        v = (n * b[1] - st * b[0]) / den,
        p0 = (b[0] - v * st) / n;
      for (const { x, tau } of pts) ss += (x[k] - p0 - v * tau) ** 2;
    }
    if (Math.sqrt(ss / pts.length) > STRAIGHT_RMS_M) return false;
  }
  return true;
}

/** The newest `max` segments of each overlap (by window time), in their order. */
export function newestPerOverlap(segs: Segment[], max: number): Segment[] {
  const count = new Map<string, number>();
  for (const g of segs) count.set(g.overlap, (count.get(g.overlap) ?? 0) + 1);
  if ([...count.values()].every((c) => c <= max)) return segs;
  const keep = new Set<Segment>();
  for (const key of count.keys())
    segs
      .filter((g) => g.overlap === key)
      .sort((a, b) => b.tcS - a.tcS)
      .slice(0, max)
      .forEach((g) => keep.add(g));
  return segs.filter((g) => keep.has(g));
}
