// The wand registration's solve: a weighted rigid 2D fit per overlap with MAD rejection, breadth-first chaining from
// the origin through ready overlaps, then Gauss-Newton over every camera's floor pose; and each overlap's readiness.
import { fitRigid2D, type Pose3, solveLinear } from '@roundel/geometry';
import { apply, compose, type FloorPose, invert, pose3Of, rot, type Vec2, wrap } from './floor-pose.ts';

export interface OverlapProgress {
  /** Slots of the overlap, in grid order. */
  a: string;
  b: string;
  pairs: number;
  inliers: number;
  /** RMS distance of the pair points from their centroid, m (a fit needs points across the overlap, not one spot). */
  spreadM: number;
  /** Smaller and larger standard deviation of the points along their principal axes, m. */
  spreadMinorM: number;
  spreadMajorM: number;
  /** RMS residual of the inliers after the global refinement (after the pairwise fit before a solve), m; NaN until fitted. */
  residualRmsM: number;
  /** Predicted 1-σ yaw error of this overlap alone, degrees (NaN until fitted). */
  yawStdDeg: number;
  ready: boolean;
  /** Why it is not ready ('' when ready). */
  reason: string;
}

export interface CameraRegistration {
  slot: string;
  /** `grid ← camera` floor pose (origin camera floor frame). */
  pose: FloorPose;
  /** Same as a Pose3 `grid ← camera` (camera looking down at the registration height). */
  worldFromCamera: Pose3;
  /** Change from the starting (grid) pose: yaw in degrees, position in metres. */
  deltaYawDeg: number;
  deltaM: Vec2;
  /** RMS residual over every inlier pair this camera is in, m (NaN without pairs). */
  residualRmsM: number;
  pairs: number;
  /** Reached from the origin through ready overlaps. */
  registered: boolean;
}

export interface RegistrationResult {
  timeMs: number;
  originSlot: string;
  overlaps: OverlapProgress[];
  cameras: CameraRegistration[];
  /** Every slot registered through ready overlaps. */
  ready: boolean;
  /** Pairs rejected as outliers over all overlaps. */
  outliers: number;
  /** Gauss-Newton iterations of the last solve. */
  iterations: number;
}

export interface Pair {
  a: Vec2;
  b: Vec2;
  w: number;
  timeMs: number;
  inlier: boolean;
}

export interface Overlap {
  a: string;
  b: string;
  pairs: Pair[];
  pairFit?: FloorPose & { rms: number };
  residualRmsM: number;
}

/** The solve's thresholds (RegistrationOptions with defaults applied). */
export interface SolveOptions {
  minPairs: number;
  minSpreadM: number;
  outlierK: number;
  minRejectM: number;
  maxResidualM: number;
}

/** What a solve reads from the Registration. */
export interface SolveInput {
  o: SolveOptions;
  overlaps: ReadonlyMap<string, Overlap>;
  initial: ReadonlyMap<string, FloorPose>;
  originSlot: string;
  slotIds: readonly string[];
  heightM: number;
  now: () => number;
}

/** Pairwise robust fits, chaining from the origin, then Gauss-Newton over all cameras; returns the report. */
export function solveRegistration(reg: SolveInput): { result: RegistrationResult; estimate: Map<string, FloorPose> } {
  const o = reg.o;
  let outliers = 0;
  // 1. Per overlap: weighted rigid fit b → a with MAD rejection.
  for (const ov of reg.overlaps.values()) {
    ov.pairFit = undefined;
    ov.residualRmsM = NaN;
    for (const p of ov.pairs) p.inlier = true;
    if (ov.pairs.length < 3 || spreadOf(ov.pairs).rms < 1e-4) continue;
    for (let iter = 0; iter < 4; iter++) {
      const inl = ov.pairs.filter((p) => p.inlier);
      if (inl.length < 3) break;
      const f = fitRigid2D(
        inl.map((p) => p.b),
        inl.map((p) => p.a),
        inl.map((p) => p.w),
      );
      ov.pairFit = { theta: f.theta, tx: f.tx, ty: f.ty, rms: f.rms };
      const res = ov.pairs.map((p) => dist(apply(ov.pairFit!, p.b), p.a));
      const limit = Math.max(o.minRejectM, o.outlierK * 1.4826 * median(res.filter((_, i) => ov.pairs[i].inlier)));
      let changed = false;
      ov.pairs.forEach((p, i) => {
        const inl2 = res[i] <= limit;
        if (inl2 !== p.inlier) changed = true;
        p.inlier = inl2;
      });
      if (!changed) break;
    }
    ov.residualRmsM = rmsOf(ov.pairs.filter((p) => p.inlier).map((p) => dist(apply(ov.pairFit!, p.b), p.a)));
  }
  const readyOverlap = (ov: Overlap) => overlapState(ov, o).ready;

  // 2. Initial poses: breadth-first from the origin through ready overlaps (grid offsets elsewhere).
  const est = new Map<string, FloorPose>();
  est.set(reg.originSlot, reg.initial.get(reg.originSlot)!);
  const queue = [reg.originSlot];
  while (queue.length) {
    const s = queue.shift()!;
    for (const ov of reg.overlaps.values()) {
      if (!ov.pairFit || !readyOverlap(ov)) continue;
      const other = ov.a === s ? ov.b : ov.b === s ? ov.a : null;
      if (!other || est.has(other)) continue;
      // pairFit maps b's floor frame into a's: grid←b = grid←a ∘ a←b; grid←a = grid←b ∘ (a←b)⁻¹.
      const ab = ov.pairFit;
      est.set(other, ov.a === s ? compose(est.get(s)!, ab) : compose(est.get(s)!, invert(ab)));
      queue.push(other);
    }
  }
  const registered = new Set(est.keys());
  for (const id of reg.slotIds) if (!est.has(id)) est.set(id, reg.initial.get(id)!);

  // 3. Gauss-Newton over (theta, tx, ty) of every registered non-origin camera, origin fixed; MAD rejection between rounds.
  const free = reg.slotIds.filter((id) => id !== reg.originSlot && registered.has(id));
  const index = new Map(free.map((id, i) => [id, i]));
  const used = [...reg.overlaps.values()].filter((ov) => ov.pairFit && readyOverlap(ov) && registered.has(ov.a) && registered.has(ov.b));
  let iterations = 0;
  for (let round = 0; round < 3 && free.length; round++) {
    for (let it = 0; it < 10; it++) {
      iterations++;
      const n = free.length * 3;
      const H = new Float64Array(n * n),
        g = new Float64Array(n);
      for (const ov of used) {
        const PA = est.get(ov.a)!,
          PB = est.get(ov.b)!;
        const ia = index.get(ov.a),
          ib = index.get(ov.b);
        for (const p of ov.pairs) {
          if (!p.inlier) continue;
          const ra = rot(PA.theta, p.a),
            rb = rot(PB.theta, p.b);
          const r: Vec2 = [ra[0] + PA.tx - rb[0] - PB.tx, ra[1] + PA.ty - rb[1] - PB.ty];
          // d r / d(theta, tx, ty) for A: [-(Ra)_y, 1, 0; (Ra)_x, 0, 1]; for B the negative with Rb.
          const J: { i: number; c: [number, number] }[] = [];
          if (ia !== undefined) J.push({ i: ia * 3, c: [-ra[1], ra[0]] }, { i: ia * 3 + 1, c: [1, 0] }, { i: ia * 3 + 2, c: [0, 1] });
          if (ib !== undefined) J.push({ i: ib * 3, c: [rb[1], -rb[0]] }, { i: ib * 3 + 1, c: [-1, 0] }, { i: ib * 3 + 2, c: [0, -1] });
          for (const x of J) {
            g[x.i] += p.w * (x.c[0] * r[0] + x.c[1] * r[1]);
            for (const y of J) H[x.i * n + y.i] += p.w * (x.c[0] * y.c[0] + x.c[1] * y.c[1]);
          }
        }
      }
      for (let i = 0; i < n; i++) H[i * n + i] += 1e-9 * (H[i * n + i] + 1);
      let d: number[];
      try {
        d = solveLinear(Array.from(H), Array.from(g), n);
      } catch {
        break;
      } // singular: keep the estimate
      let step = 0;
      for (const id of free) {
        const k = index.get(id)! * 3,
          p = est.get(id)!;
        est.set(id, { theta: wrap(p.theta - d[k]), tx: p.tx - d[k + 1], ty: p.ty - d[k + 2] });
        step = Math.max(step, Math.abs(d[k]) * 2, Math.abs(d[k + 1]), Math.abs(d[k + 2]));
      }
      if (step < 1e-9) break;
    }
    // Reject outliers against the joint solution.
    let changed = false;
    for (const ov of used) {
      const res = ov.pairs.map((p) => dist(apply(est.get(ov.a)!, p.a), apply(est.get(ov.b)!, p.b)));
      const limit = Math.max(o.minRejectM, o.outlierK * 1.4826 * median(res.filter((_, i) => ov.pairs[i].inlier)));
      ov.pairs.forEach((p, i) => {
        const k = res[i] <= limit;
        if (k !== p.inlier) changed = true;
        p.inlier = k;
      });
    }
    if (!changed) break;
  }
  for (const ov of reg.overlaps.values()) {
    outliers += ov.pairs.filter((p) => !p.inlier).length;
    if (used.includes(ov))
      ov.residualRmsM = rmsOf(ov.pairs.filter((p) => p.inlier).map((p) => dist(apply(est.get(ov.a)!, p.a), apply(est.get(ov.b)!, p.b))));
  }

  const cameras: CameraRegistration[] = reg.slotIds.map((id) => {
    const p = est.get(id)!,
      i0 = reg.initial.get(id)!;
    const res: number[] = [];
    let pairs = 0;
    for (const ov of used) {
      if (ov.a !== id && ov.b !== id) continue;
      for (const x of ov.pairs) {
        if (!x.inlier) continue;
        pairs++;
        res.push(dist(apply(est.get(ov.a)!, x.a), apply(est.get(ov.b)!, x.b)));
      }
    }
    return {
      slot: id,
      pose: { ...p },
      worldFromCamera: pose3Of(p, reg.heightM),
      deltaYawDeg: (wrap(p.theta - i0.theta) * 180) / Math.PI,
      deltaM: [p.tx - i0.tx, p.ty - i0.ty],
      residualRmsM: rmsOf(res),
      pairs,
      registered: registered.has(id),
    };
  });
  const overlaps = [...reg.overlaps.values()].map((ov) => overlapState(ov, o));
  const result: RegistrationResult = {
    timeMs: reg.now(),
    originSlot: reg.originSlot,
    overlaps,
    cameras,
    ready: cameras.every((c) => c.registered),
    outliers,
    iterations,
  };
  return { result, estimate: est };
}

/** Readiness of one overlap and why not. */
export function overlapState(ov: Overlap, o: SolveOptions): OverlapProgress {
  const inl = ov.pairs.filter((p) => p.inlier);
  const sp = spreadOf(inl.length ? inl : ov.pairs);
  let yawStdDeg = NaN;
  if (ov.pairFit && inl.length > 1) {
    const sigma = Math.max(ov.residualRmsM, 1e-5) / Math.SQRT2;
    yawStdDeg = ((sigma / (sp.rms * Math.sqrt(inl.length))) * 180) / Math.PI;
  }
  let reason = '';
  if (ov.pairs.length < o.minPairs) reason = `${ov.pairs.length} of ${o.minPairs} pairs`;
  else if (sp.rms < o.minSpreadM)
    reason = `points too close together (spread ${(sp.rms * 1000).toFixed(1)} mm < ${(o.minSpreadM * 1000).toFixed(0)} mm): move the marker across the overlap`;
  else if (!ov.pairFit) reason = 'no fit';
  else if (!(ov.residualRmsM <= o.maxResidualM))
    reason = `residual ${(ov.residualRmsM * 1000).toFixed(1)} mm > ${(o.maxResidualM * 1000).toFixed(1)} mm`;
  return {
    a: ov.a,
    b: ov.b,
    pairs: ov.pairs.length,
    inliers: inl.length,
    spreadM: sp.rms,
    spreadMinorM: sp.minor,
    spreadMajorM: sp.major,
    residualRmsM: ov.residualRmsM,
    yawStdDeg,
    ready: reason === '',
    reason,
  };
}

function median(xs: number[]): number {
  if (!xs.length) return NaN;
  const s = [...xs].sort((x, y) => x - y);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
}

function dist(a: Vec2, b: Vec2): number {
  return Math.hypot(a[0] - b[0], a[1] - b[1]);
}

function rmsOf(xs: number[]): number {
  if (!xs.length) return NaN;
  let s = 0;
  for (const x of xs) s += x * x;
  return Math.sqrt(s / xs.length);
}

/** Spread of the pairs' points (in a's floor frame): RMS radius and principal standard deviations. */
function spreadOf(pairs: Pair[]): { rms: number; minor: number; major: number } {
  if (!pairs.length) return { rms: 0, minor: 0, major: 0 };
  let mx = 0,
    my = 0;
  for (const p of pairs) {
    mx += p.a[0];
    my += p.a[1];
  }
  mx /= pairs.length;
  my /= pairs.length;
  let xx = 0,
    yy = 0,
    xy = 0;
  for (const p of pairs) {
    const dx = p.a[0] - mx,
      dy = p.a[1] - my;
    xx += dx * dx;
    yy += dy * dy;
    xy += dx * dy;
  }
  xx /= pairs.length;
  yy /= pairs.length;
  xy /= pairs.length;
  const tr = xx + yy,
    det = xx * yy - xy * xy;
  const disc = Math.sqrt(Math.max(0, (tr * tr) / 4 - det));
  return { rms: Math.sqrt(tr), minor: Math.sqrt(Math.max(0, tr / 2 - disc)), major: Math.sqrt(tr / 2 + disc) };
}
