// Heading ties for registration from passes: a coded marker's heading is read by every camera that sees it, so two
// neighbouring cameras seeing it at the same world time agree on it only at the right relative yaw: θ_b − θ_a =
// ψ_a − ψ_b (ψ: the heading each camera reads in its own floor frame). One simultaneous view fixes the relative yaw that
// position views of a short overlap (or a still marker) leave loose. Pure: times are hub-clock ms.
import type { CamParams, YawTie } from './joint-model.ts';
import type { View } from './joint-segments.ts';
import { wrap } from './floor-pose.ts';

/** A view of the other camera bridges this camera's view when their world times are at most this far apart, ms. */
const MAX_TIE_DT_MS = 70;
/** A heading read noise below this is not believed (a still marker's reads are not independent to finer than that), rad. */
const MIN_YAW_STD = (0.05 * Math.PI) / 180;
/**
 * What every tie of one overlap shares and no number of reads averages away (the print, the lens, a marker not quite
 * flat), rad: together they never know the relative yaw better than this.
 */
const SHARED_YAW_STD = (0.02 * Math.PI) / 180;
/** Without enough of a camera's own reads to tell its noise, rad. */
const DEFAULT_YAW_STD = (0.5 * Math.PI) / 180;

/**
 * 1-σ noise of one camera's heading reads, rad: from the second differences of consecutive reads of one marker (a
 * steady turn cancels out; a read's noise enters a second difference √6 times), robust (median absolute value).
 */
export function headingNoise(views: readonly View[]): number {
  const byTrack = new Map<string, View[]>();
  for (const v of views)
    if (v.yaw !== undefined) {
      let l = byTrack.get(v.track);
      if (!l) byTrack.set(v.track, (l = []));
      l.push(v);
    }
  const d2: number[] = [];
  for (const l of byTrack.values())
    for (let i = 1; i + 1 < l.length; i++) {
      const a = l[i - 1],
        b = l[i],
        c = l[i + 1];
      if (c.tMs - a.tMs > 200) continue;
      const w = (b.tMs - a.tMs) / (c.tMs - a.tMs || 1);
      d2.push(Math.abs(wrap(b.yaw! - a.yaw! - w * wrap(c.yaw! - a.yaw!))));
    }
  if (d2.length < 20) return DEFAULT_YAW_STD;
  d2.sort((x, y) => x - y);
  // |e_b − (1−w)e_a − w e_c| has σ·√(1 + (1−w)² + w²) = σ·√1.5 at w = ½; the median of |N(0, s²)| is 0.6745 s
  return Math.max(MIN_YAW_STD, d2[d2.length >> 1] / 0.6745 / Math.sqrt(1.5));
}

/** Heading of a camera's coded-marker views at world time t, interpolated between the views around it (both within reach). */
function headingAt(list: readonly View[], times: readonly number[], t: number): { yaw: number; rate: number } | null {
  let lo = 0,
    hi = times.length;
  while (lo < hi) {
    const m = (lo + hi) >> 1;
    if (times[m] < t) lo = m + 1;
    else hi = m;
  }
  const after = lo < list.length ? lo : -1,
    before = lo - 1;
  const near = (k: number) => k >= 0 && Math.abs(times[k] - t) <= MAX_TIE_DT_MS;
  if (near(before) && near(after) && times[after] > times[before]) {
    const w = (t - times[before]) / (times[after] - times[before]);
    const d = wrap(list[after].yaw! - list[before].yaw!);
    return { yaw: list[before].yaw! + w * d, rate: (d / (times[after] - times[before])) * 1000 };
  }
  const k =
    near(before) && near(after)
      ? t - times[before] < times[after] - t
        ? before
        : after
      : near(before)
        ? before
        : near(after)
          ? after
          : -1;
  // one view on one side only: usable when it is close (a still or slowly turning marker)
  return k >= 0 && Math.abs(times[k] - t) <= MAX_TIE_DT_MS / 2 ? { yaw: list[k].yaw!, rate: 0 } : null;
}

export interface YawTieInput {
  overlaps: [number, number][];
  views: View[][];
  /** Heading noise of each camera's reads, rad (headingNoise). */
  noise: number[];
  /** Jitter of the reported frame times, s: a turning marker's heading moves by its rate × that. */
  timeJitterS: number;
}

/** Every view of a coded marker by camera b with camera a's heading read at the same world time (lags from params). */
export function buildYawTies(input: YawTieInput, params: CamParams[]): YawTie[] {
  const ties: YawTie[] = [];
  for (const [ia, ib] of input.overlaps) {
    const first = ties.length;
    const coded = (i: number) => {
      const m = new Map<string, View[]>();
      for (const v of input.views[i])
        if (v.yaw !== undefined && v.track.startsWith('m')) {
          let l = m.get(v.track);
          if (!l) m.set(v.track, (l = []));
          l.push(v);
        }
      return m;
    };
    const A = coded(ia),
      B = coded(ib);
    for (const [key, la] of A) {
      const lb = B.get(key);
      if (!lb) continue;
      const ta = la.map((v) => v.tMs - params[ia].lagS * 1000);
      for (const vb of lb) {
        const t = vb.tMs - params[ib].lagS * 1000;
        const h = headingAt(la, ta, t);
        if (!h) continue;
        const turn = h.rate * input.timeJitterS;
        ties.push({
          a: ia,
          b: ib,
          d: wrap(h.yaw - vb.yaw!),
          varRad2: input.noise[ia] ** 2 + input.noise[ib] ** 2 + 2 * turn * turn,
          inlier: true,
        });
      }
    }
    // the shared part: n ties each carrying n·σ² of it add up to at most 1/σ² of information
    const n = ties.length - first;
    for (let k = first; k < ties.length; k++) ties[k].varRad2 += n * SHARED_YAW_STD ** 2;
  }
  return ties;
}

/** A heading tie this close is never an outlier, rad (0.1°). */
const MIN_REJECT_YAW = (0.1 * Math.PI) / 180;

/** θ_b − θ_a − d under the params, wrapped to ±π, rad. */
export function tieResidualOf(t: YawTie, params: CamParams[]): number {
  return wrap(params[t.b].theta - params[t.a].theta - t.d);
}

/** The ties' own variance factor from their residuals (their reads' noise as the cameras estimated it): 1 with under 30. */
export function tieVarianceFactor(ties: YawTie[], params: CamParams[]): number {
  let c2 = 0,
    k = 0;
  for (const t of ties)
    if (t.inlier) {
      const r = tieResidualOf(t, params);
      c2 += (r * r) / t.varRad2;
      k++;
    }
  return k >= 30 ? Math.max(0.01, c2 / k) : 1;
}

/** Marks misread ties (a misread or a mismatched marker) beyond outlierK robust σ, never within 0.1°; true when any changed. */
export function rejectTies(ties: YawTie[], params: CamParams[], outlierK: number): boolean {
  const norm = ties
    .filter((t) => t.inlier)
    .map((t) => Math.abs(tieResidualOf(t, params)) / Math.sqrt(t.varRad2))
    .sort((a, b) => a - b);
  const mad = norm.length ? norm[norm.length >> 1] : 0;
  let changed = false;
  for (const t of ties) {
    const r = Math.abs(tieResidualOf(t, params));
    const keep = r <= MIN_REJECT_YAW || r / Math.sqrt(t.varRad2) <= outlierK * 1.4826 * mad;
    if (keep !== t.inlier) {
      t.inlier = keep;
      changed = true;
    }
  }
  return changed;
}
