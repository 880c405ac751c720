// How late each camera's frames show the world relative to the capture times it reports (an unreported capture
// latency, a fake camera's file player that fell behind), estimated from views of one moving target by two cameras at
// once, continuously. The hub reports it per camera (CameraInfo.lag) and, once the camera is registered, takes it off
// the camera's capture times (measure.ts appliedLag).
//
// Model, per pair of cameras (a, b) seeing one target: a's floor position at time t is p(t − La), b's is p(t − Lb), so
// a's view minus b's position at t is r ≈ −v·(La − Lb) + d, with v the target's velocity (both from a line through
// b's views around t) and d a constant floor offset between the two. A lag and an offset along the direction of travel
// look alike, so d comes from views of the target standing still (r = d), and is 0 without them (registered cameras;
// before registration a placement error of 1 cm along the travel reads as 29 ms at 0.35 m/s); then
// La − Lb = Σ v·(d − r) / Σ |v|² over the moving views, with exponential forgetting. lags() solves all pairs at once
// (weighted least squares over the overlap graph, the least late camera of each connected group at 0).
import type { Vec3 } from '@roundel/geometry';

/** A view of a target by one camera: hub time, world position (floor x, y used). */
export interface LagView {
  timeMs: number;
  z: Vec3;
}

/** One camera's lag behind the least late camera it is connected with through overlaps, ms, and its standard deviation. */
export interface CameraLag {
  ms: number;
  stdMs: number;
}

/** Another camera's view at t is compared with a line through this camera's views within ± this of t, ms. */
const LINE_HALF_MS = 150;

/** Least-squares line through the floor positions of `views` within ±halfMs of t (at least 3, one on each side): position at t and velocity, m/s. */
function lineAt(views: readonly LagView[], t: number, halfMs: number): { z: Vec3; v: [number, number] } | null {
  let n = 0,
    st = 0,
    stt = 0,
    sx = 0,
    sy = 0,
    stx = 0,
    sty = 0,
    before = false,
    after = false;
  for (const w of views) {
    const dt = (w.timeMs - t) / 1000;
    if (Math.abs(dt) * 1000 > halfMs) continue;
    if (dt < 0) before = true;
    if (dt > 0) after = true;
    n++;
    st += dt;
    stt += dt * dt;
    sx += w.z[0];
    sy += w.z[1];
    stx += dt * w.z[0];
    sty += dt * w.z[1];
  }
  if (n < 3 || !before || !after) return null;
  const den = n * stt - st * st;
  if (!(den > 1e-12)) return null;
  const vx = (n * stx - st * sx) / den,
    vy = (n * sty - st * sy) / den;
  return { z: [(sx - vx * st) / n, (sy - vy * st) / n, 0], v: [vx, vy] };
}

/** Forgetting sums of one pair (one orientation: first id minus second id). */
interface PairFit {
  /** Still views: count, Σ r. */
  nStill: number;
  sStill: [number, number];
  /** Moving views: count, Σ|r|², Σ v·r, Σ|v|², Σ r, Σ v. */
  n: number;
  rr: number;
  vr: number;
  vv: number;
  r: [number, number];
  v: [number, number];
}

/** Per-sample forgetting of a pair's sums: about the last 200 samples count. */
const FORGET = 0.995;
/** Views of a target moving slower than this give the offset, faster than MIN_SPEED_MPS the lag, m/s. */
const STILL_MPS = 0.03;
const MIN_SPEED_MPS = 0.1;
/** Residuals beyond this are a mismatch (another target, a jump), not a lag, m. */
const MAX_RESIDUAL_M = 0.5;
/** The offset is taken from still views once there are this many (weighted by forgetting). */
const MIN_STILL = 10;
/** A pair takes part with at least this many moving samples and a lag difference known to this standard deviation, ms. */
const MIN_SAMPLES = 20;
const MAX_PAIR_STD_MS = 20;
/** Floor on the residual spread used for the standard deviations, m. */
const MIN_SIGMA_M = 0.001;

export class LagEstimator {
  private readonly fits = new Map<string, PairFit>();
  /** The last lags() result, until a sample or a forget changes the sums. */
  private cached: Map<string, CameraLag> | null = null;

  /**
   * One track's recent views by camera (times increasing), just after `cameraId`'s newest one was appended (`prev`: the
   * one before it). Each other camera's view at t is sampled once, against a line through this camera's views around t,
   * when this camera's views first reach past t + LINE_HALF_MS. Keep at least 2 × LINE_HALF_MS of views per camera.
   */
  observe(views: ReadonlyMap<string, readonly LagView[]>, cameraId: string, prev: LagView | undefined): void {
    const mine = views.get(cameraId);
    const newest = mine?.at(-1);
    if (!prev || !mine || !newest) return;
    for (const [other, list] of views) {
      if (other === cameraId) continue;
      for (const o of list) {
        if (!(o.timeMs + LINE_HALF_MS > prev.timeMs && o.timeMs + LINE_HALF_MS <= newest.timeMs)) continue;
        const fit = lineAt(mine, o.timeMs, LINE_HALF_MS);
        if (fit) this.addSample(other, o, cameraId, fit.z, fit.v);
      }
    }
  }

  /**
   * Camera a saw the target at `view`; camera b's views around that moment put it at `bz` then, moving at `bv` (m/s,
   * floor x, y). Returns false when the sample is not usable (the target too slow, the residual too large).
   */
  addSample(a: string, view: LagView, b: string, bz: Vec3, bv: [number, number]): boolean {
    if (a === b) return false;
    this.cached = null;
    const rx0 = view.z[0] - bz[0],
      ry0 = view.z[1] - bz[1];
    if (!(Math.hypot(rx0, ry0) <= MAX_RESIDUAL_M)) return false;
    const speed = Math.hypot(bv[0], bv[1]);
    if (!Number.isFinite(speed) || (speed > STILL_MPS && speed < MIN_SPEED_MPS)) return false;
    // one orientation per pair (first id < second id): a sample of (b, a) has r, and so the lag difference and d, negated
    const flip = a > b;
    const key = flip ? `${b}\u0000${a}` : `${a}\u0000${b}`;
    const rx = flip ? -rx0 : rx0,
      ry = flip ? -ry0 : ry0;
    let f = this.fits.get(key);
    if (!f) this.fits.set(key, (f = { nStill: 0, sStill: [0, 0], n: 0, rr: 0, vr: 0, vv: 0, r: [0, 0], v: [0, 0] }));
    if (speed <= STILL_MPS) {
      f.nStill = f.nStill * FORGET + 1;
      f.sStill = [f.sStill[0] * FORGET + rx, f.sStill[1] * FORGET + ry];
      return true;
    }
    const [vx, vy] = bv;
    f.n = f.n * FORGET + 1;
    f.rr = f.rr * FORGET + rx * rx + ry * ry;
    f.vr = f.vr * FORGET + vx * rx + vy * ry;
    f.vv = f.vv * FORGET + vx * vx + vy * vy;
    f.r = [f.r[0] * FORGET + rx, f.r[1] * FORGET + ry];
    f.v = [f.v[0] * FORGET + vx, f.v[1] * FORGET + vy];
    return true;
  }

  /** Forget a camera's pairs (it left: a new session has a new capture pipeline). */
  forgetCamera(cameraId: string): void {
    this.cached = null;
    for (const k of [...this.fits.keys()]) if (k.split('\u0000').includes(cameraId)) this.fits.delete(k);
  }

  /** Forget everything (the cameras' placements changed). */
  reset(): void {
    this.fits.clear();
    this.cached = null;
  }

  /** Each camera's lag behind the least late camera of its overlap group, ms, with its standard deviation. */
  lags(): Map<string, CameraLag> {
    if (!this.cached) this.cached = this.solve();
    return new Map(this.cached);
  }

  private solve(): Map<string, CameraLag> {
    // neighbours of each camera: (other, lag of this one minus the other's, weight)
    const adj = new Map<string, { m: string; d: number; w: number }[]>();
    const link = (n: string, m: string, d: number, w: number) => {
      let l = adj.get(n);
      if (!l) adj.set(n, (l = []));
      l.push({ m, d, w });
    };
    for (const [key, f] of this.fits) {
      if (f.n < MIN_SAMPLES || !(f.vv > 0)) continue;
      const d = f.nStill >= MIN_STILL ? [f.sStill[0] / f.nStill, f.sStill[1] / f.nStill] : [0, 0];
      const dv = d[0] * f.v[0] + d[1] * f.v[1],
        dr = d[0] * f.r[0] + d[1] * f.r[1];
      const lagS = (dv - f.vr) / f.vv;
      // Σ |r − d + v·lag|², expanded over the sums
      const sse = f.rr + f.n * (d[0] * d[0] + d[1] * d[1]) + lagS * lagS * f.vv - 2 * dr + 2 * lagS * f.vr - 2 * lagS * dv;
      const sigma2 = Math.max(MIN_SIGMA_M ** 2, Math.max(0, sse) / Math.max(1, 2 * f.n - 1));
      const stdMs = Math.sqrt(sigma2 / f.vv) * 1000;
      if (!(stdMs <= MAX_PAIR_STD_MS)) continue;
      const [a, b] = key.split('\u0000');
      const w = 1 / Math.max(stdMs, 0.5) ** 2;
      link(a, b, lagS * 1000, w);
      link(b, a, -lagS * 1000, w);
    }
    const x = new Map([...adj.keys()].map((n) => [n, 0]));
    for (let it = 0; it < 100; it++)
      for (const [n, l] of adj) {
        let sw = 0,
          s = 0;
        for (const { m, d, w } of l) {
          sw += w;
          s += w * (x.get(m)! + d);
        }
        x.set(n, s / sw);
      }
    const out = new Map<string, CameraLag>();
    const seen = new Set<string>();
    for (const start of adj.keys()) {
      if (seen.has(start)) continue;
      const group = [start];
      seen.add(start);
      for (let k = 0; k < group.length; k++)
        for (const { m } of adj.get(group[k])!)
          if (!seen.has(m)) {
            seen.add(m);
            group.push(m);
          }
      const base = Math.min(...group.map((n) => x.get(n)!));
      for (const n of group) out.set(n, { ms: x.get(n)! - base, stdMs: 1 / Math.sqrt(adj.get(n)!.reduce((s, e) => s + e.w, 0)) });
    }
    return out;
  }
}
