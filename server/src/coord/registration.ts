// Automatic camera registration ("wanding"): simultaneous views of one marker from neighbouring cameras tie their
// floor frames together; a weighted rigid 2D fit per overlap, then a Gauss-Newton refinement over all cameras.
// Pure: no sockets, no timers; times are hub-clock ms given by the caller, `now` only stamps progress reports.
import type { CameraModel, Detections, GridConfig } from '@roundel/protocol';
import { fitRigid2D, undistortPixel } from '@roundel/geometry';
import { buildSlots, DEFAULT_CAMERA_HEIGHT_M, DOWNWARD_R } from './grid.ts';
import type { Pose3 } from '@roundel/geometry';

export type Vec2 = [number, number];

/** Planar pose of a camera's floor frame in the origin camera's floor (grid) frame: p = R(theta)·q + [tx, ty]. */
export interface FloorPose { theta: number; tx: number; ty: number }

export interface RegistrationOptions {
  grid: GridConfig;
  /** Slots to register (default every slot of the grid); the origin stays fixed. */
  slots?: string[];
  /** Fixed slot that defines the frame (default 'r0c0'). */
  originSlot?: string;
  /** Starting poses `grid ← camera` (Pose3, e.g. earlier registrations); default the grid offsets. */
  initialPoses?: Record<string, Pose3>;
  /** Two frames of a neighbour bracketing a capture time are interpolated when at most this far apart, ms (default 80). */
  maxBracketMs?: number;
  /** Without a bracket, a neighbour frame this close in time is used as is, ms (default 3). */
  windowMs?: number;
  /** Unidentified detections of two cameras are the same marker when their floor points (initial poses) are closer, m (default 0.2). */
  matchRadiusM?: number;
  /** Pairs needed before an overlap can be ready (default 40). */
  minPairs?: number;
  /** RMS distance of an overlap's points from their centroid needed before it can be ready, m (default 0.05). */
  minSpreadM?: number;
  /** Pairs with residual > outlierK · 1.4826 · MAD are rejected (default 4). */
  outlierK?: number;
  /** Residuals below this are never rejected, m (default 0.002). */
  minRejectM?: number;
  /** An overlap whose residual RMS exceeds this is not ready, m (default 0.02). */
  maxResidualM?: number;
  /** Pairs kept per overlap (oldest dropped; default 5000). */
  maxPairsPerOverlap?: number;
  /** Hub clock for report times (default Date.now). */
  now?: () => number;
}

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

/** One camera's view of a marker at a hub time, in the camera's floor frame. */
interface Obs { timeMs: number; q: Vec2; varM2: number; key: string }

interface Pair { a: Vec2; b: Vec2; w: number; timeMs: number; inlier: boolean }

interface Overlap { a: string; b: string; pairs: Pair[]; pairFit?: FloorPose & { rms: number }; residualRmsM: number }

const HISTORY_MS = 2000;

function rot(theta: number, q: Vec2): Vec2 {
  const c = Math.cos(theta), s = Math.sin(theta);
  return [c * q[0] - s * q[1], s * q[0] + c * q[1]];
}

function apply(p: FloorPose, q: Vec2): Vec2 {
  const r = rot(p.theta, q);
  return [r[0] + p.tx, r[1] + p.ty];
}

/** a ∘ b: first b, then a. */
function compose(a: FloorPose, b: FloorPose): FloorPose {
  const t = apply(a, [b.tx, b.ty]);
  return { theta: wrap(a.theta + b.theta), tx: t[0], ty: t[1] };
}

function wrap(a: number): number {
  return Math.atan2(Math.sin(a), Math.cos(a));
}

function median(xs: number[]): number {
  if (!xs.length) return NaN;
  const s = [...xs].sort((x, y) => x - y);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
}

/** FloorPose of a downward `grid ← camera` Pose3 (yaw about the vertical). */
export function floorPoseOf(p: Pose3): FloorPose {
  // R = Rz(theta) · diag(1, −1, −1): first column = (cos, sin, 0).
  return { theta: Math.atan2(p.R[3], p.R[0]), tx: p.t[0], ty: p.t[1] };
}

/** Pose3 `grid ← camera` of a camera looking straight down from `heightM` with floor pose `p`. */
export function pose3Of(p: FloorPose, heightM: number): Pose3 {
  const c = Math.cos(p.theta), s = Math.sin(p.theta);
  const Rz = [c, -s, 0, s, c, 0, 0, 0, 1];
  const R = new Array<number>(9);
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) {
    let v = 0;
    for (let k = 0; k < 3; k++) v += Rz[i * 3 + k] * DOWNWARD_R[k * 3 + j];
    R[i * 3 + j] = v;
  }
  return { R, t: [p.tx, p.ty, heightM] };
}

/** Floor point of a detection in the camera's floor frame (origin below the camera, x = image u, y = −image v): the bearing of positionCam (or of the pixel, with a model) cut with the floor `heightM` below. */
export function floorPointOfDetection(
  t: Detections['targets'][number], heightM: number, model?: CameraModel,
): { q: Vec2; varM2: number } | null {
  let dir: [number, number, number] | null = null;
  if (t.positionCam && t.positionCam[2] > 0) dir = [t.positionCam[0], t.positionCam[1], t.positionCam[2]];
  else if (model) {
    const [x, y] = undistortPixel(model, t.u, t.v);
    dir = [x, y, 1];
  }
  if (!dir) return null;
  const k = heightM / dir[2];
  const q: Vec2 = [dir[0] * k, -dir[1] * k];
  // Bearing error only (the range is replaced by the known height): lateral std scaled to the floor.
  let varM2 = 1e-6;
  if (t.stdM && t.positionCam) {
    const d = Math.hypot(dir[0], dir[1], dir[2]);
    const lat = Math.min(t.stdM[0], t.stdM[1]);
    const s = lat * (heightM / dir[2]) * (d / dir[2]);
    varM2 = Math.max(s * s, 1e-10);
  }
  return { q, varM2 };
}

/**
 * Collects simultaneous views of a marker from neighbouring cameras and solves every camera's floor pose relative to
 * the origin camera. Feed it every `detections` with its capture time in hub clock (`observe`), read `progress()`
 * while the user wands, and `solve()` (or `progress()`) for the result to accept.
 */
export class Registration {
  readonly originSlot: string;
  readonly heightM: number;
  readonly slotIds: string[];
  private readonly o: Required<Omit<RegistrationOptions, 'grid' | 'slots' | 'originSlot' | 'initialPoses' | 'now'>>;
  private readonly now: () => number;
  private readonly initial = new Map<string, FloorPose>();
  private readonly neighbours = new Map<string, string[]>();
  private readonly order = new Map<string, number>();
  private readonly history = new Map<string, Obs[]>();
  private readonly overlaps = new Map<string, Overlap>();
  private estimate = new Map<string, FloorPose>();
  private last: RegistrationResult | undefined;
  private dirty = true;

  constructor(options: RegistrationOptions) {
    if (!options || typeof options !== 'object' || !options.grid) throw new Error('Registration options must be { grid, ... }');
    const slots = buildSlots(options.grid);
    this.heightM = options.grid.cameraHeightM ?? DEFAULT_CAMERA_HEIGHT_M;
    this.originSlot = options.originSlot ?? 'r0c0';
    if (!slots.has(this.originSlot)) throw new Error(`originSlot ${this.originSlot} is not a slot of the ${options.grid.rows} × ${options.grid.cols} grid`);
    const wanted = options.slots ?? [...slots.keys()];
    for (const id of wanted) if (!slots.has(id)) throw new Error(`slots: ${id} is not a slot of the ${options.grid.rows} × ${options.grid.cols} grid`);
    if (!wanted.includes(this.originSlot)) wanted.unshift(this.originSlot);
    this.slotIds = [...slots.keys()].filter((id) => wanted.includes(id));
    const num = (name: keyof RegistrationOptions, def: number, min: number, max: number): number => {
      const v = options[name] ?? def;
      if (typeof v !== 'number' || !Number.isFinite(v) || v < min || v > max) throw new Error(`${name} must be a number in [${min}, ${max}], got ${JSON.stringify(v)}`);
      return v;
    };
    this.o = {
      maxBracketMs: num('maxBracketMs', 80, 0, 10_000),
      windowMs: num('windowMs', 3, 0, 1000),
      matchRadiusM: num('matchRadiusM', 0.2, 0, 10),
      minPairs: num('minPairs', 40, 3, 1e6),
      minSpreadM: num('minSpreadM', 0.05, 0, 100),
      outlierK: num('outlierK', 4, 1, 100),
      minRejectM: num('minRejectM', 0.002, 0, 1),
      maxResidualM: num('maxResidualM', 0.02, 0, 10),
      maxPairsPerOverlap: num('maxPairsPerOverlap', 5000, 10, 1e7),
    };
    this.now = options.now ?? Date.now;
    this.slotIds.forEach((id, i) => this.order.set(id, i));
    for (const id of this.slotIds) {
      const s = slots.get(id)!;
      const init = options.initialPoses?.[id];
      this.initial.set(id, init ? floorPoseOf(init) : { theta: 0, tx: s.offsetM[0], ty: s.offsetM[1] });
      this.neighbours.set(id, s.around.filter((n) => n !== id && this.slotIds.includes(n)));
      this.history.set(id, []);
    }
    for (const id of this.slotIds)
      for (const n of this.neighbours.get(id)!)
        if (this.order.get(id)! < this.order.get(n)!) this.overlaps.set(`${id}|${n}`, { a: id, b: n, pairs: [], residualRmsM: NaN });
    this.estimate = new Map(this.initial);
  }

  /** One camera frame: `captureHubMs` = its capture time in hub clock (Coordinator.clockOf(id).toHubTime(msg.captureTimeMs)). */
  observe(slotId: string, msg: Detections, captureHubMs: number, model?: CameraModel): void {
    const hist = this.history.get(slotId);
    if (!hist) return; // not a slot being registered
    const here: Obs[] = [];
    for (const t of msg.targets) {
      const f = floorPointOfDetection(t, this.heightM, model);
      if (!f) continue;
      here.push({ timeMs: captureHubMs, q: f.q, varM2: f.varM2, key: t.id !== undefined ? `m${t.id}` : '' });
    }
    for (const obs of here) {
      for (const nb of this.neighbours.get(slotId)!) this.pairWith(slotId, obs, nb);
      insertSorted(hist, obs);
    }
    // Older neighbour frames still waiting for a later bracket: this frame may be it.
    for (const obs of here)
      for (const nb of this.neighbours.get(slotId)!) {
        for (const other of this.history.get(nb)!) {
          if (other.timeMs > obs.timeMs || other.timeMs < obs.timeMs - this.o.maxBracketMs) continue;
          if (pendingFor(other, slotId)) this.pairWith(nb, other, slotId);
        }
      }
    while (hist.length && hist[0].timeMs < captureHubMs - HISTORY_MS) hist.shift();
  }

  /** Pairs `obs` (camera `slot`) with camera `nb`'s view at the same time, interpolated between its frames around it. */
  /** Unidentified markers (key '') are the same one when their floor points under the starting poses are within matchRadiusM. */
  private pairWith(slot: string, obs: Obs & { waiting?: Set<string> }, nb: string): void {
    const hist = this.history.get(nb)!;
    const initS = this.initial.get(slot)!, initN = this.initial.get(nb)!;
    const pS = apply(initS, obs.q);
    const same = (x: Obs) => {
      if (obs.key || x.key) return x.key === obs.key;
      const p = apply(initN, x.q);
      return Math.hypot(p[0] - pS[0], p[1] - pS[1]) < this.o.matchRadiusM;
    };
    let before: Obs | undefined, after: Obs | undefined;
    for (const x of hist) {
      if (!same(x)) continue;
      if (x.timeMs <= obs.timeMs) before = x;
      else if (!after) after = x;
    }
    let q: Vec2 | null = null;
    let varM2 = 0;
    if (before && after && after.timeMs - before.timeMs <= this.o.maxBracketMs) {
      const f = after.timeMs > before.timeMs ? (obs.timeMs - before.timeMs) / (after.timeMs - before.timeMs) : 0;
      q = [before.q[0] + f * (after.q[0] - before.q[0]), before.q[1] + f * (after.q[1] - before.q[1])];
      varM2 = (1 - f) * before.varM2 + f * after.varM2;
    } else if (before && obs.timeMs - before.timeMs <= this.o.windowMs) {
      q = before.q; varM2 = before.varM2;
    } else if (after && after.timeMs - obs.timeMs <= this.o.windowMs) {
      q = after.q; varM2 = after.varM2;
    }
    if (!q) {
      // No later neighbour frame yet: wait for it (observe() retries when it arrives).
      if (before && !after) (obs.waiting ??= new Set()).add(nb);
      return;
    }
    obs.waiting?.delete(nb);
    (obs as Obs & { done?: Set<string> }).done ??= new Set();
    const done = (obs as Obs & { done: Set<string> }).done;
    if (done.has(nb)) return;
    done.add(nb);
    const [a, b] = this.order.get(slot)! < this.order.get(nb)! ? [slot, nb] : [nb, slot];
    const ov = this.overlaps.get(`${a}|${b}`)!;
    const pair: Pair = a === slot ? { a: obs.q, b: q, w: 0, timeMs: obs.timeMs, inlier: true } : { a: q, b: obs.q, w: 0, timeMs: obs.timeMs, inlier: true };
    pair.w = 1 / Math.max(obs.varM2 + varM2, 1e-12);
    ov.pairs.push(pair);
    if (ov.pairs.length > this.o.maxPairsPerOverlap) ov.pairs.shift();
    this.dirty = true;
  }

  /** Pairs collected per overlap. */
  pairCount(a: string, b: string): number {
    const [x, y] = this.order.get(a)! < this.order.get(b)! ? [a, b] : [b, a];
    return this.overlaps.get(`${x}|${y}`)?.pairs.length ?? 0;
  }

  /** Forget every observation (start again). */
  reset(): void {
    for (const h of this.history.values()) h.length = 0;
    for (const ov of this.overlaps.values()) { ov.pairs = []; ov.pairFit = undefined; ov.residualRmsM = NaN; }
    this.estimate = new Map(this.initial);
    this.dirty = true;
    this.last = undefined;
  }

  /** Progress and the current solution (solves again only when new pairs arrived). */
  progress(): RegistrationResult { return this.dirty || !this.last ? this.solve() : this.last; }

  /** Pairwise robust fits, chaining from the origin, then Gauss-Newton over all cameras; returns the report. */
  solve(): RegistrationResult {
    const o = this.o;
    let outliers = 0;
    // 1. Per overlap: weighted rigid fit b → a with MAD rejection.
    for (const ov of this.overlaps.values()) {
      ov.pairFit = undefined;
      ov.residualRmsM = NaN;
      for (const p of ov.pairs) p.inlier = true;
      if (ov.pairs.length < 3 || spreadOf(ov.pairs).rms < 1e-4) continue;
      for (let iter = 0; iter < 4; iter++) {
        const inl = ov.pairs.filter((p) => p.inlier);
        if (inl.length < 3) break;
        const f = fitRigid2D(inl.map((p) => p.b), inl.map((p) => p.a), inl.map((p) => p.w));
        ov.pairFit = { theta: f.theta, tx: f.tx, ty: f.ty, rms: f.rms };
        const res = ov.pairs.map((p) => dist(apply(ov.pairFit!, p.b), p.a));
        const limit = Math.max(o.minRejectM, o.outlierK * 1.4826 * median(res.filter((_, i) => ov.pairs[i].inlier)));
        let changed = false;
        ov.pairs.forEach((p, i) => { const inl2 = res[i] <= limit; if (inl2 !== p.inlier) changed = true; p.inlier = inl2; });
        if (!changed) break;
      }
      ov.residualRmsM = rmsOf(ov.pairs.filter((p) => p.inlier).map((p) => dist(apply(ov.pairFit!, p.b), p.a)));
    }
    const readyOverlap = (ov: Overlap) => this.overlapState(ov).ready;

    // 2. Initial poses: breadth-first from the origin through ready overlaps (grid offsets elsewhere).
    const est = new Map<string, FloorPose>();
    est.set(this.originSlot, this.initial.get(this.originSlot)!);
    const queue = [this.originSlot];
    while (queue.length) {
      const s = queue.shift()!;
      for (const ov of this.overlaps.values()) {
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
    for (const id of this.slotIds) if (!est.has(id)) est.set(id, this.initial.get(id)!);

    // 3. Gauss-Newton over (theta, tx, ty) of every registered non-origin camera, origin fixed; MAD rejection between rounds.
    const free = this.slotIds.filter((id) => id !== this.originSlot && registered.has(id));
    const index = new Map(free.map((id, i) => [id, i]));
    const used = [...this.overlaps.values()].filter((ov) => ov.pairFit && readyOverlap(ov) && registered.has(ov.a) && registered.has(ov.b));
    let iterations = 0;
    for (let round = 0; round < 3 && free.length; round++) {
      for (let it = 0; it < 10; it++) {
        iterations++;
        const n = free.length * 3;
        const H = new Float64Array(n * n), g = new Float64Array(n);
        for (const ov of used) {
          const PA = est.get(ov.a)!, PB = est.get(ov.b)!;
          const ia = index.get(ov.a), ib = index.get(ov.b);
          for (const p of ov.pairs) {
            if (!p.inlier) continue;
            const ra = rot(PA.theta, p.a), rb = rot(PB.theta, p.b);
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
        const d = solveDense(H, g, n);
        if (!d) break;
        let step = 0;
        for (const id of free) {
          const k = index.get(id)! * 3, p = est.get(id)!;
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
        ov.pairs.forEach((p, i) => { const k = res[i] <= limit; if (k !== p.inlier) changed = true; p.inlier = k; });
      }
      if (!changed) break;
    }
    for (const ov of this.overlaps.values()) {
      outliers += ov.pairs.filter((p) => !p.inlier).length;
      if (used.includes(ov)) ov.residualRmsM = rmsOf(ov.pairs.filter((p) => p.inlier).map((p) => dist(apply(est.get(ov.a)!, p.a), apply(est.get(ov.b)!, p.b))));
    }
    this.estimate = est;

    const cameras: CameraRegistration[] = this.slotIds.map((id) => {
      const p = est.get(id)!, i0 = this.initial.get(id)!;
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
        slot: id, pose: { ...p }, worldFromCamera: pose3Of(p, this.heightM),
        deltaYawDeg: (wrap(p.theta - i0.theta) * 180) / Math.PI, deltaM: [p.tx - i0.tx, p.ty - i0.ty],
        residualRmsM: rmsOf(res), pairs, registered: registered.has(id),
      };
    });
    const overlaps = [...this.overlaps.values()].map((ov) => this.overlapState(ov));
    this.last = {
      timeMs: this.now(), originSlot: this.originSlot, overlaps, cameras,
      ready: cameras.every((c) => c.registered), outliers, iterations,
    };
    this.dirty = false;
    return this.last;
  }

  /** `world ← camera` poses to store (setSlotPose / registrations), composed with the world frame's transform when given. */
  poses(result: RegistrationResult = this.progress(), worldFromGrid?: Pose3): Record<string, Pose3> {
    const out: Record<string, Pose3> = {};
    for (const c of result.cameras) {
      if (!c.registered) continue;
      out[c.slot] = worldFromGrid ? composePose3(worldFromGrid, c.worldFromCamera) : c.worldFromCamera;
    }
    return out;
  }

  private overlapState(ov: Overlap): OverlapProgress {
    const inl = ov.pairs.filter((p) => p.inlier);
    const sp = spreadOf(inl.length ? inl : ov.pairs);
    let yawStdDeg = NaN;
    if (ov.pairFit && inl.length > 1) {
      const sigma = Math.max(ov.residualRmsM, 1e-5) / Math.SQRT2;
      yawStdDeg = (sigma / (sp.rms * Math.sqrt(inl.length)) * 180) / Math.PI;
    }
    let reason = '';
    if (ov.pairs.length < this.o.minPairs) reason = `${ov.pairs.length} of ${this.o.minPairs} pairs`;
    else if (sp.rms < this.o.minSpreadM) reason = `points too close together (spread ${(sp.rms * 1000).toFixed(1)} mm < ${(this.o.minSpreadM * 1000).toFixed(0)} mm): move the marker across the overlap`;
    else if (!ov.pairFit) reason = 'no fit';
    else if (!(ov.residualRmsM <= this.o.maxResidualM)) reason = `residual ${(ov.residualRmsM * 1000).toFixed(1)} mm > ${(this.o.maxResidualM * 1000).toFixed(1)} mm`;
    return {
      a: ov.a, b: ov.b, pairs: ov.pairs.length, inliers: inl.length, spreadM: sp.rms, spreadMinorM: sp.minor, spreadMajorM: sp.major,
      residualRmsM: ov.residualRmsM, yawStdDeg, ready: reason === '', reason,
    };
  }
}

function pendingFor(o: Obs, slot: string): boolean {
  return !!(o as Obs & { waiting?: Set<string> }).waiting?.has(slot);
}

function insertSorted(xs: Obs[], x: Obs): void {
  let i = xs.length;
  while (i > 0 && xs[i - 1].timeMs > x.timeMs) i--;
  xs.splice(i, 0, x);
}

function invert(p: FloorPose): FloorPose {
  const t = rot(-p.theta, [p.tx, p.ty]);
  return { theta: -p.theta, tx: -t[0], ty: -t[1] };
}

function dist(a: Vec2, b: Vec2): number { return Math.hypot(a[0] - b[0], a[1] - b[1]); }

function rmsOf(xs: number[]): number {
  if (!xs.length) return NaN;
  let s = 0;
  for (const x of xs) s += x * x;
  return Math.sqrt(s / xs.length);
}

/** Spread of the pairs' points (in a's floor frame): RMS radius and principal standard deviations. */
function spreadOf(pairs: Pair[]): { rms: number; minor: number; major: number } {
  if (!pairs.length) return { rms: 0, minor: 0, major: 0 };
  let mx = 0, my = 0;
  for (const p of pairs) { mx += p.a[0]; my += p.a[1]; }
  mx /= pairs.length; my /= pairs.length;
  let xx = 0, yy = 0, xy = 0;
  for (const p of pairs) { const dx = p.a[0] - mx, dy = p.a[1] - my; xx += dx * dx; yy += dy * dy; xy += dx * dy; }
  xx /= pairs.length; yy /= pairs.length; xy /= pairs.length;
  const tr = xx + yy, det = xx * yy - xy * xy;
  const disc = Math.sqrt(Math.max(0, tr * tr / 4 - det));
  return { rms: Math.sqrt(tr), minor: Math.sqrt(Math.max(0, tr / 2 - disc)), major: Math.sqrt(tr / 2 + disc) };
}

function composePose3(a: Pose3, b: Pose3): Pose3 {
  const R = new Array<number>(9);
  for (let i = 0; i < 3; i++)
    for (let j = 0; j < 3; j++) R[i * 3 + j] = a.R[i * 3] * b.R[j] + a.R[i * 3 + 1] * b.R[3 + j] + a.R[i * 3 + 2] * b.R[6 + j];
  const t: [number, number, number] = [0, 0, 0];
  for (let i = 0; i < 3; i++) t[i] = a.R[i * 3] * b.t[0] + a.R[i * 3 + 1] * b.t[1] + a.R[i * 3 + 2] * b.t[2] + a.t[i];
  return { R, t };
}

/** Solves H x = g (symmetric positive definite, small) by Gaussian elimination with partial pivoting; null when singular. */
function solveDense(H: Float64Array, g: Float64Array, n: number): Float64Array | null {
  const A = Float64Array.from(H), b = Float64Array.from(g);
  for (let c = 0; c < n; c++) {
    let piv = c;
    for (let r = c + 1; r < n; r++) if (Math.abs(A[r * n + c]) > Math.abs(A[piv * n + c])) piv = r;
    if (!(Math.abs(A[piv * n + c]) > 1e-300)) return null;
    if (piv !== c) {
      for (let k = 0; k < n; k++) { const t = A[c * n + k]; A[c * n + k] = A[piv * n + k]; A[piv * n + k] = t; }
      const t = b[c]; b[c] = b[piv]; b[piv] = t;
    }
    for (let r = c + 1; r < n; r++) {
      const f = A[r * n + c] / A[c * n + c];
      if (!f) continue;
      for (let k = c; k < n; k++) A[r * n + k] -= f * A[c * n + k];
      b[r] -= f * b[c];
    }
  }
  const x = new Float64Array(n);
  for (let r = n - 1; r >= 0; r--) {
    let s = b[r];
    for (let k = r + 1; k < n; k++) s -= A[r * n + k] * x[k];
    x[r] = s / A[r * n + r];
  }
  return x;
}
