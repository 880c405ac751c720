// Automatic camera registration ("wanding"): simultaneous views of one marker from neighbouring cameras tie their
// floor frames together; pairs are collected here, solved in registration-solve.ts (a weighted rigid 2D fit per
// overlap, then a Gauss-Newton refinement over all cameras); floor frames and points in floor-pose.ts.
// Pure: no sockets, no timers; times are hub-clock ms given by the caller, `now` only stamps progress reports.
import type { CameraModel, Detections, GridConfig } from '@roundel/protocol';
import { composePose, type Pose3 } from '@roundel/geometry';
import { buildSlots, DEFAULT_CAMERA_HEIGHT_M } from './grid.ts';
import { apply, type FloorPose, floorPointOfDetection, floorPoseOf, type Vec2 } from './floor-pose.ts';
import { type Overlap, type Pair, type RegistrationResult, solveRegistration } from './registration-solve.ts';

export { type FloorPose, floorPointOfDetection, floorPoseOf, pose3Of, type Vec2 } from './floor-pose.ts';
export type { CameraRegistration, OverlapProgress, RegistrationResult } from './registration-solve.ts';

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

/** One camera's view of a marker at a hub time, in the camera's floor frame. */
interface Obs {
  timeMs: number;
  q: Vec2;
  varM2: number;
  key: string;
}

const HISTORY_MS = 2000;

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
    if (!slots.has(this.originSlot))
      throw new Error(`originSlot ${this.originSlot} is not a slot of the ${options.grid.rows} × ${options.grid.cols} grid`);
    const wanted = options.slots ?? [...slots.keys()];
    for (const id of wanted)
      if (!slots.has(id)) throw new Error(`slots: ${id} is not a slot of the ${options.grid.rows} × ${options.grid.cols} grid`);
    if (!wanted.includes(this.originSlot)) wanted.unshift(this.originSlot);
    this.slotIds = [...slots.keys()].filter((id) => wanted.includes(id));
    const num = (name: keyof RegistrationOptions, def: number, min: number, max: number): number => {
      const v = options[name] ?? def;
      if (typeof v !== 'number' || !Number.isFinite(v) || v < min || v > max)
        throw new Error(`${name} must be a number in [${min}, ${max}], got ${JSON.stringify(v)}`);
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
      this.neighbours.set(
        id,
        s.around.filter((n) => n !== id && this.slotIds.includes(n)),
      );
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
    const initS = this.initial.get(slot)!,
      initN = this.initial.get(nb)!;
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
      q = before.q;
      varM2 = before.varM2;
    } else if (after && after.timeMs - obs.timeMs <= this.o.windowMs) {
      q = after.q;
      varM2 = after.varM2;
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
    const pair: Pair =
      a === slot ? { a: obs.q, b: q, w: 0, timeMs: obs.timeMs, inlier: true } : { a: q, b: obs.q, w: 0, timeMs: obs.timeMs, inlier: true };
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
    for (const ov of this.overlaps.values()) {
      ov.pairs = [];
      ov.pairFit = undefined;
      ov.residualRmsM = NaN;
    }
    this.estimate = new Map(this.initial);
    this.dirty = true;
    this.last = undefined;
  }

  /** Progress and the current solution (solves again only when new pairs arrived). */
  progress(): RegistrationResult {
    return this.dirty || !this.last ? this.solve() : this.last;
  }

  /** Pairwise robust fits, chaining from the origin, then Gauss-Newton over all cameras; returns the report. */
  solve(): RegistrationResult {
    const { result, estimate } = solveRegistration({
      o: this.o,
      overlaps: this.overlaps,
      initial: this.initial,
      originSlot: this.originSlot,
      slotIds: this.slotIds,
      heightM: this.heightM,
      now: this.now,
    });
    this.estimate = estimate;
    this.last = result;
    this.dirty = false;
    return result;
  }

  /** `world ← camera` poses to store (setSlotPose / registrations), composed with the world frame's transform when given. */
  poses(result: RegistrationResult = this.progress(), worldFromGrid?: Pose3): Record<string, Pose3> {
    const out: Record<string, Pose3> = {};
    for (const c of result.cameras) {
      if (!c.registered) continue;
      out[c.slot] = worldFromGrid ? composePose(worldFromGrid, c.worldFromCamera) : c.worldFromCamera;
    }
    return out;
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
