// Registration from normal operation: every camera frame is kept (bounded) while robots drive; each solve builds
// segments (two neighbouring cameras seeing one marker at once, or one just before the other: a hand-off) at times
// corrected by the current lag estimates and solves every camera's floor pose and lag together (joint-solve.ts).
// "Ready" comes from the solve's predicted uncertainty (its information matrix) per camera, not from counts; guard
// rails refuse what the residuals, the uncertainty or the lag model say is worse than the grid, in words; each overlap
// says in plain words what is missing. Pure: times are hub-clock ms given by the caller.
import type { CameraModel, Detections } from '@roundel/protocol';
import type { Pose3 } from '@roundel/geometry';
import { buildSlots, DEFAULT_CAMERA_HEIGHT_M } from './grid.ts';
import { floorPointOfDetection, floorPoseOf, pose3Of } from './registration.ts';
import { buildSegments, newestPerOverlap, type View } from './joint-segments.ts';
import { type CamParams, type Segment, solveJoint, type SolveResult, type Vec2, type YawTie } from './joint-solve.ts';
import { buildYawTies, headingNoise } from './joint-yaw.ts';
import { lagDrifts } from './joint-lag-drift.ts';
import { guardRails, lagDriftRefusal, overlapGuidance } from './joint-guidance.ts';
import { worldYaw } from './measure.ts';

export type { JointCamera, JointOverlap, JointRegistrationOptions, JointResult, JointSnapshot } from './joint-types.ts';
import type { JointCamera, JointRegistrationOptions, JointResult, JointSnapshot } from './joint-types.ts';

const DEG = Math.PI / 180;

/** A camera's floor frame seen from the camera looking straight down: x = image u, y = −image v, z up. */
const FLOOR_FROM_CAMERA = [1, 0, 0, 0, -1, 0, 0, 0, -1];

export class JointRegistration {
  readonly originSlot: string;
  readonly heightM: number;
  readonly slotIds: string[];
  private readonly o: Required<Omit<JointRegistrationOptions, 'grid' | 'slots' | 'originSlot' | 'initialPoses' | 'initialLagsMs'>>;
  private readonly start: CamParams[];
  private readonly overlapsList: [number, number][] = [];
  private readonly views: View[][];
  /** Open plain-marker tracklets per slot: last view of each. */
  private readonly open: Map<string, View>[];
  private nextTracklet = 1;
  private est: CamParams[];
  private last: JointResult | undefined;
  private dirty = true;

  constructor(options: JointRegistrationOptions) {
    const slots = buildSlots(options.grid);
    this.heightM = options.grid.cameraHeightM ?? DEFAULT_CAMERA_HEIGHT_M;
    this.originSlot = options.originSlot ?? 'r0c0';
    if (!slots.has(this.originSlot))
      throw new Error(`originSlot ${this.originSlot} is not a slot of the ${options.grid.rows} × ${options.grid.cols} grid`);
    const wanted = options.slots ?? [...slots.keys()];
    for (const id of wanted)
      if (!slots.has(id)) throw new Error(`slots: ${id} is not a slot of the ${options.grid.rows} × ${options.grid.cols} grid`);
    this.slotIds = [...slots.keys()].filter((id) => id === this.originSlot || wanted.includes(id));
    const num = (name: keyof JointRegistrationOptions, def: number, min: number, max: number): number => {
      const v = options[name] ?? def;
      if (typeof v !== 'number' || !Number.isFinite(v) || v < min || v > max)
        throw new Error(`${name} must be a number in [${min}, ${max}], got ${JSON.stringify(v)}`);
      return v;
    };
    this.o = {
      maxYawStdDeg: num('maxYawStdDeg', 0.066, 1e-4, 10),
      maxPosStdM: num('maxPosStdM', 0.00166, 1e-5, 1),
      maxLagStdMs: num('maxLagStdMs', 3.3, 0.01, 1000),
      maxPlacementYawDeg: num('maxPlacementYawDeg', 3, 0.01, 180),
      maxPlacementM: num('maxPlacementM', 0.12, 0.001, 10),
      maxLagMs: num('maxLagMs', 500, 1, 10_000),
      maxResidualM: num('maxResidualM', 0.008, 1e-4, 1),
      halfWindowMs: num('halfWindowMs', 1000, 20, 2000),
      maxGapMs: num('maxGapMs', 350, 0, 2000),
      matchRadiusM: num('matchRadiusM', 0.35, 0.01, 10),
      maxViewsPerSlot: num('maxViewsPerSlot', 30_000, 100, 1e7),
      maxSegmentsPerOverlap: num('maxSegmentsPerOverlap', 80, 4, 10_000),
      accelSigmaMps2: num('accelSigmaMps2', 0.01, 0.001, 100),
      timeJitterMs: num('timeJitterMs', 5, 0, 1000),
      estimateNoise: options.estimateNoise ?? false,
    };
    this.start = this.slotIds.map((id) => {
      const s = slots.get(id)!,
        init = options.initialPoses?.[id];
      const p = init ? floorPoseOf(init) : { theta: 0, tx: s.offsetM[0], ty: s.offsetM[1] };
      return { ...p, lagS: (options.initialLagsMs?.[id] ?? 0) / 1000 };
    });
    this.est = this.start.map((p) => ({ ...p }));
    const index = new Map(this.slotIds.map((id, i) => [id, i]));
    for (const id of this.slotIds)
      for (const nb of slots.get(id)!.around) {
        const i = index.get(id)!,
          j = index.get(nb);
        if (j !== undefined && i < j) this.overlapsList.push([i, j]);
      }
    this.views = this.slotIds.map(() => []);
    this.open = this.slotIds.map(() => new Map());
  }

  /** The cameras' clock offsets now (hub − camera, ms; retimeWith), or null: views keep the hub times they came with. */
  private clockOffsetMs: ((slotId: string) => number | undefined) | null = null;

  /**
   * Re-times every view to its camera's clock offset as it stands at each solve (`offsetMs(slot)`, hub − camera, ms): an
   * offset the hub learns better while collecting (a quicker ping) moves all of that camera's views alike, not only the
   * later ones, so it does not read as a lag that changed. Main thread only (a worker solves the snapshot's times).
   */
  retimeWith(offsetMs: (slotId: string) => number | undefined): void {
    this.clockOffsetMs = offsetMs;
  }

  /** Per camera, the offset its views were last re-timed to. */
  private retimedTo: (number | undefined)[] = [];

  private retime(): void {
    const f = this.clockOffsetMs;
    if (!f) return;
    let moved = false;
    for (let i = 0; i < this.slotIds.length; i++) {
      const now = f(this.slotIds[i]);
      if (now === undefined || !Number.isFinite(now) || now === this.retimedTo[i]) continue;
      this.retimedTo[i] = now;
      for (const v of this.views[i])
        if (v.offMs !== undefined && v.offMs !== now) {
          v.tMs += now - v.offMs;
          v.offMs = now;
          moved = true;
        }
    }
    if (moved) {
      this.dirty = true;
      this.version++;
    }
  }

  /** One camera frame; `captureHubMs` its reported capture time on the hub clock (no lag applied: the solve estimates it). */
  observe(slotId: string, msg: Detections, captureHubMs: number, model?: CameraModel): void {
    const i = this.slotIds.indexOf(slotId);
    if (i < 0 || !Number.isFinite(captureHubMs)) return;
    this.retime(); // the views so far on the offset captureHubMs was mapped with
    const off = this.clockOffsetMs?.(slotId);
    const list = this.views[i],
      open = this.open[i];
    const taken = new Set<string>();
    for (const t of msg.targets) {
      const f = floorPointOfDetection(t, this.heightM, model);
      if (!f) continue;
      let track: string;
      if (t.id !== undefined) track = `m${t.id}`;
      else {
        // plain marker: continue the nearest open tracklet of this camera (a marker moves < 2 m/s), else a new one
        let best = '',
          bestD = Infinity;
        for (const [k, v] of open) {
          const dt = (captureHubMs - v.tMs) / 1000;
          if (taken.has(k) || dt <= 0 || dt > 0.3) continue;
          const d = Math.hypot(f.q[0] - v.q[0], f.q[1] - v.q[1]);
          if (d < 0.05 + 2 * dt && d < bestD) {
            bestD = d;
            best = k;
          }
        }
        track = best || `${slotId}#${this.nextTracklet++}`;
        taken.add(track);
      }
      const v: View = { tMs: captureHubMs, q: f.q, varM2: f.varM2, track };
      if (off !== undefined && Number.isFinite(off)) v.offMs = off;
      // a coded marker's heading in this camera's floor frame (its nominal looking-down pose, as floorPointOfDetection)
      if (t.id !== undefined && t.yaw !== undefined) {
        const h = worldYaw(FLOOR_FROM_CAMERA, t.yaw, t.normalCam ?? null);
        if (h !== undefined) v.yaw = h;
      }
      if (!track.startsWith('m')) open.set(track, v);
      let k = list.length;
      while (k > 0 && list[k - 1].tMs > v.tMs) k--;
      list.splice(k, 0, v);
    }
    for (const [k, v] of open) if (captureHubMs - v.tMs > 1000) open.delete(k);
    if (list.length > this.o.maxViewsPerSlot) list.splice(0, list.length - this.o.maxViewsPerSlot);
    if (msg.targets.length) {
      this.dirty = true;
      this.version++;
    }
  }

  /** Views added since construction (a snapshot names the data a result was solved on), and the latest result's. */
  private version = 0;
  private solvedVersion = -1;

  /** What a solve needs, to solve elsewhere (a worker thread): the views (shared arrays copied), the estimate to start from. */
  snapshot(): JointSnapshot {
    this.retime();
    return { version: this.version, views: this.views.map((l) => l.slice()), est: this.est.map((p) => ({ ...p })) };
  }

  /** Takes a snapshot's views and estimate (in a worker: a JointRegistration made with the same options). */
  load(s: JointSnapshot): void {
    if (s.views.length !== this.views.length)
      throw new Error(`snapshot has ${s.views.length} cameras' views, this registration ${this.views.length}`);
    for (let i = 0; i < s.views.length; i++) this.views[i] = s.views[i];
    this.est = s.est.map((p) => ({ ...p }));
    this.dirty = true;
  }

  /** A result solved elsewhere on `snapshot(version)`: kept as the latest; still dirty when views came since. */
  adopt(r: JointResult, est: CamParams[], version: number): void {
    if (this.last && version < this.solvedVersion) return; // solved here on newer views meanwhile
    this.solvedVersion = version;
    this.last = r;
    this.est = est.map((p) => ({ ...p }));
    this.dirty = version !== this.version;
  }

  /** The estimate a solve ends with (to hand back from a worker). */
  estimate(): CamParams[] {
    return this.est.map((p) => ({ ...p }));
  }

  /** The latest result without solving (undefined before the first). */
  latest(): JointResult | undefined {
    return this.last;
  }

  get stale(): boolean {
    return this.dirty;
  }

  /** Forget every view and start from the starting poses again. */
  reset(): void {
    for (const l of this.views) l.length = 0;
    for (const m of this.open) m.clear();
    this.est = this.start.map((p) => ({ ...p }));
    this.dirty = true;
    this.version++;
    this.last = undefined;
  }

  progress(): JointResult {
    return this.dirty || !this.last ? this.solve() : this.last;
  }

  /** `grid ← camera` poses of a ready result (throws naming the refusals otherwise when `requireReady`). */
  poses(r: JointResult = this.progress()): Record<string, Pose3> {
    return Object.fromEntries(r.cameras.map((c) => [c.slot, c.worldFromCamera]));
  }

  /** Lags behind the least late camera, ms. */
  lagsMs(r: JointResult = this.progress()): Record<string, number> {
    return Object.fromEntries(r.cameras.map((c) => [c.slot, c.lagMs]));
  }

  solve(): JointResult {
    this.retime();
    const o = this.o;
    this.solvedVersion = this.version;
    const free = this.slotIds.map((id) => id !== this.originSlot);
    const solveOpts = {
      accelSigma: o.accelSigmaMps2,
      timeJitterS: o.timeJitterMs / 1000,
      priorYaw: 3 * DEG,
      priorPos: 0.1,
      priorLag: 0.5,
      estimateNoise: o.estimateNoise,
      outlierK: 4,
      minRejectM: 0.002,
    };
    let sol: SolveResult | undefined;
    let segs: Segment[] = [];
    let ties: YawTie[] = [];
    let est = this.est.map((p) => ({ ...p }));
    const yawNoise = this.views.map((l) => headingNoise(l));
    for (let round = 0; round < 3; round++) {
      segs = buildSegments(
        {
          overlaps: this.overlapsList,
          views: this.views,
          slotIds: this.slotIds,
          halfWindowMs: o.halfWindowMs,
          maxGapMs: o.maxGapMs,
          matchRadiusM: o.matchRadiusM,
        },
        est,
      );
      segs = newestPerOverlap(segs, o.maxSegmentsPerOverlap);
      ties = buildYawTies({ overlaps: this.overlapsList, views: this.views, noise: yawNoise, timeJitterS: solveOpts.timeJitterS }, est);
      try {
        sol = solveJoint(segs, est, this.start, free, solveOpts, ties);
      } catch {
        // degenerate views (nothing but one instant): solve again without them next time; report the prior for now
        sol = solveJoint([], est, this.start, free, solveOpts);
        segs = [];
        break;
      }
      const moved = sol.params.some(
        (p, i) => Math.abs(p.lagS - est[i].lagS) > 0.002 || Math.hypot(p.tx - est[i].tx, p.ty - est[i].ty) > 0.01,
      );
      est = sol.params;
      if (!moved) break;
    }
    this.est = est;
    const s = sol!;
    const minLag = Math.min(...est.map((p) => p.lagS));
    const chi2PerDof = s.chi2 / s.dof;
    const cameras: JointCamera[] = this.slotIds.map((slot, i) => {
      const p = est[i],
        c = s.cov[i],
        st = this.start[i];
      const yawStdDeg = c ? Math.sqrt(c[0]) / DEG : 0,
        posStdM = c ? Math.sqrt(c[5] + c[10]) : 0,
        lagStdMs = c ? Math.sqrt(c[15]) * 1000 : 0;
      const deltaYawDeg = (p.theta - st.theta) / DEG,
        deltaM: Vec2 = [p.tx - st.tx, p.ty - st.ty];
      const why: string[] = [];
      const views = this.views[i].length;
      if (!views) why.push(`${slot} has seen no marker yet`);
      else if (free[i]) {
        if (yawStdDeg > o.maxYawStdDeg) why.push(`yaw known to ±${yawStdDeg.toFixed(3)}° (needs ±${o.maxYawStdDeg}°)`);
        if (posStdM > o.maxPosStdM)
          why.push(`position known to ±${(posStdM * 1000).toFixed(1)} mm (needs ±${(o.maxPosStdM * 1000).toFixed(1)} mm)`);
        if (lagStdMs > o.maxLagStdMs) why.push(`lag known to ±${lagStdMs.toFixed(1)} ms (needs ±${o.maxLagStdMs} ms)`);
      }
      return {
        slot,
        pose: { theta: p.theta, tx: p.tx, ty: p.ty },
        worldFromCamera: pose3Of(p, this.heightM),
        lagMs: (p.lagS - minLag) * 1000,
        yawStdDeg,
        posStdM,
        lagStdMs,
        deltaYawDeg,
        deltaM,
        views,
        ready: why.length === 0,
        reason: why.join('; '),
      };
    });
    const refusals = guardRails(cameras, s, o);
    const notReady = cameras.filter((c) => !c.ready);
    // only a result that would otherwise be accepted pays for the two half solves
    if (!notReady.length && !refusals.length)
      for (const d of lagDrifts(segs, est, this.start, free, solveOpts))
        refusals.push(lagDriftRefusal(this.slotIds[d.cam], d, minLag * 1000));
    const overlaps = overlapGuidance(this.overlapsList, this.slotIds, segs, est, cameras, o);
    if (notReady.length)
      refusals.unshift(
        `not ready: ${notReady.map((c) => `${c.slot} ${c.reason}`).join('; ')} (fit: ${(s.rmsM * 1000).toFixed(2)} mm RMS over ${s.inliers} views in ${segs.length} crossings, frame times jitter ±${(s.timeJitterS * 1000).toFixed(1)} ms, χ²/dof ${chi2PerDof.toFixed(2)})`,
      );
    this.last = {
      originSlot: this.originSlot,
      cameras,
      overlaps,
      rmsM: s.rmsM,
      chi2PerDof,
      inliers: s.inliers,
      outliers: s.outliers,
      timeJitterMs: s.timeJitterS * 1000,
      acrossFactor: s.acrossFactor,
      yawTies: s.yawTies,
      yawOutliers: s.yawOutliers,
      ready: refusals.length === 0,
      refusals,
    };
    this.dirty = false;
    return this.last;
  }
}
