// One automatic-registration run as the hub sees it: frames in, throttled `registration` progress messages out,
// and on accept the `world ← camera` poses to store as the slots' registrations. Pure (clock injected).
import type {
  AcceptRegistration,
  CancelRegistration,
  Detections,
  GridConfig,
  Pose2,
  RegistrationMessage,
  StartRegistration,
} from '@roundel/protocol';
import { pose2To3 } from './grid.ts';
import { composePose, invertPose, type Pose3 } from '@roundel/geometry';
import { Registration, type RegistrationResult } from './registration.ts';
import { JointRegistration, type JointRegistrationOptions, type JointResult } from './joint-registration.ts';
import { BackgroundJointSolver } from './joint-background.ts';
import type { CameraLag } from './lag.ts';

export interface RegistrationSessionOptions {
  grid: GridConfig;
  /** Slots to register (the origin is added). */
  slots: string[];
  /** Current registered poses (world frame), used as starting poses. */
  registrations?: Record<string, Pose3>;
  /** The world frame's transform (origin camera floor frame → world), when set. */
  worldTransform?: Pose2;
  minPairs?: number;
  minSpreadM?: number;
  /** Progress messages at most this often, ms (default 500). */
  progressIntervalMs?: number;
  now: () => number;
  /** Solve the fit from passes in a worker thread (joint-background.ts), with where to say it could not; default: in line. */
  background?: { warn: (message: string) => void };
  /** Each camera's clock offset as the hub knows it now (hub − camera, ms): views are re-timed to it before each solve. */
  clockOffsetMs?: (slot: string) => number | undefined;
}

/** Wire form of a result (NaN → null). */
export function toRegistrationMessage(r: RegistrationResult, state: RegistrationMessage['state']): RegistrationMessage {
  const num = (x: number) => (Number.isFinite(x) ? x : null);
  return {
    type: 'registration',
    timeMs: r.timeMs,
    state,
    originSlot: r.originSlot,
    ready: r.ready,
    outliers: r.outliers,
    overlaps: r.overlaps.map((o) => ({
      a: o.a,
      b: o.b,
      pairs: o.pairs,
      inliers: o.inliers,
      spreadM: o.spreadM,
      residualRmsM: num(o.residualRmsM),
      yawStdDeg: num(o.yawStdDeg),
      ready: o.ready,
      reason: o.reason.slice(0, 500),
    })),
    cameras: r.cameras.map((c) => ({
      slot: c.slot,
      registered: c.registered,
      deltaYawDeg: c.deltaYawDeg,
      deltaM: [c.deltaM[0], c.deltaM[1]],
      residualRmsM: num(c.residualRmsM),
      pairs: c.pairs,
      worldFromCamera: c.worldFromCamera,
    })),
  };
}

/**
 * Progress (both solves) is computed in the coordinator's tick, never per frame, and at most every intervalMs or this
 * many times as long as the last one took, whichever is longer: registration takes at most a tenth of the hub's time
 * however many views it holds, and none of a camera's time budget.
 */
const SOLVE_SHARE = 10;

/** A wand fit is refused when the fit from passes knows a camera to be later than this, ms (the wand's pairs then lie that far apart in time: 4 cm at 1 m/s). */
const WAND_MAX_LAG_MS = 40;

export class RegistrationNotReadyError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'RegistrationNotReadyError';
  }
}

/**
 * An accept takes the worker's result when its views are at most this old, ms (else it waits for a solve of them all):
 * less than one pass of a robot (a result a whole pass older was once contradicted by that pass), and about one solve
 * of a busy hub's worker (1-2 s at load 12 in the browser grid rig).
 */
const ACCEPT_MAX_AGE_MS = 3000;

/**
 * One registration run. Every frame feeds two solvers: the wand fit (`Registration`: simultaneous pairs, counts and
 * spreads) and the joint fit from passes (`JointRegistration`: poses and lags together, ready by predicted uncertainty).
 * Accept takes the joint result when it is ready; the wand result only when no guard rail speaks against it (a camera
 * the joint fit finds late pairs the wand's views that far apart; a result beyond what tape placement can be off).
 */
export class RegistrationSession {
  readonly registration: Registration;
  readonly joint: JointRegistration;
  private readonly worldFromGrid: Pose3 | undefined;
  private readonly intervalMs: number;
  private readonly now: () => number;
  private lastSentMs = -Infinity;
  /** How long the last progress took (injected clock), ms. */
  private lastSolveMs = 0;
  private readonly background: BackgroundJointSolver | null;

  constructor(o: RegistrationSessionOptions) {
    this.worldFromGrid = o.worldTransform ? pose2To3(o.worldTransform) : undefined;
    const gridFromWorld = this.worldFromGrid ? invertPose(this.worldFromGrid) : undefined;
    const initialPoses: Record<string, Pose3> = {};
    for (const [slot, pose] of Object.entries(o.registrations ?? {}))
      initialPoses[slot] = gridFromWorld ? composePose(gridFromWorld, pose) : pose;
    this.intervalMs = o.progressIntervalMs ?? 500;
    this.now = o.now;
    this.registration = new Registration({
      grid: o.grid,
      slots: o.slots,
      initialPoses,
      minPairs: o.minPairs,
      minSpreadM: o.minSpreadM,
      now: o.now,
    });
    const jointOptions: JointRegistrationOptions = { grid: o.grid, slots: o.slots, initialPoses };
    this.joint = new JointRegistration(jointOptions);
    if (o.clockOffsetMs) this.joint.retimeWith(o.clockOffsetMs);
    this.background = o.background ? new BackgroundJointSolver(this.joint, jointOptions, o.background.warn) : null;
  }

  /** The fit from passes as it stands: the worker's latest result, or solved here. */
  private jointResult(): JointResult {
    return this.background ? this.background.result() : this.joint.progress();
  }

  /** The session is over: its worker (if any) ends. */
  close(): void {
    this.background?.close();
  }

  /** Why the wand result must not be accepted (empty: nothing against it). */
  private wandRefusals(r: RegistrationResult, j: JointResult): string[] {
    const out: string[] = [];
    for (const c of r.cameras) {
      if (!c.registered) continue;
      const moved = Math.hypot(c.deltaM[0], c.deltaM[1]);
      if (Math.abs(c.deltaYawDeg) > 3 || moved > 0.12)
        out.push(
          `${c.slot} would turn ${c.deltaYawDeg.toFixed(2)}° and move ${(moved * 1000).toFixed(0)} mm from where the grid puts it, more than tape placement can be off (3°, 120 mm): the grid is kept`,
        );
    }
    for (const c of j.cameras)
      if (c.ready && Math.abs(c.lagMs) > WAND_MAX_LAG_MS)
        out.push(
          `${c.slot}'s frames show the world ${c.lagMs.toFixed(0)} ± ${c.lagStdMs.toFixed(0)} ms late, so the wand paired views that far apart: drive through the overlaps until the fit with lags is ready`,
        );
    return out;
  }

  /** What accept would store, or why not. */
  private decision():
    { kind: 'joint'; j: JointResult } | { kind: 'wand'; r: RegistrationResult } | { kind: 'none'; why: string; refused?: boolean } {
    const j = this.jointResult();
    if (j.ready) return { kind: 'joint', j };
    const r = this.registration.progress();
    if (r.ready) {
      const no = this.wandRefusals(r, j);
      if (!no.length) return { kind: 'wand', r };
      return { kind: 'none', why: no.join('; '), refused: true };
    }
    const missing = r.cameras.filter((c) => !c.registered).map((c) => c.slot);
    const wandWhy = r.overlaps
      .filter((o) => !o.ready)
      .map((o) => `${o.a}|${o.b}: ${o.reason}`)
      .join('; ');
    const passWhy = [...j.refusals, ...j.overlaps.filter((o) => o.guidance).map((o) => o.guidance)].join('; ');
    return {
      kind: 'none',
      why: `${missing.join(', ')} not registered (${wandWhy}); from the robots' passes: ${passWhy || 'nothing seen yet'}`,
    };
  }

  /** A camera frame (capture time in hub clock): collected only (cheap); the solves run in `tick`. */
  observe(slot: string, msg: Detections, captureHubMs: number): void {
    this.registration.observe(slot, msg, captureHubMs);
    this.joint.observe(slot, msg, captureHubMs);
  }

  /** The coordinator's tick: a progress message when one is due (the solves run here, throttled by SOLVE_SHARE), else null. */
  tick(): RegistrationMessage | null {
    const t = this.now();
    this.background?.kick(); // a solve in the worker whenever the last one is back (it never blocks the tick)
    if (t - this.lastSentMs < Math.max(this.intervalMs, SOLVE_SHARE * this.lastSolveMs)) return null;
    const m = this.message('collecting');
    const done = this.now();
    this.lastSolveMs = Math.max(0, done - t);
    this.lastSentMs = done;
    return m;
  }

  message(state: RegistrationMessage['state']): RegistrationMessage {
    const m = toRegistrationMessage(this.registration.progress(), state);
    const d = this.decision();
    m.ready = d.kind !== 'none';
    const j = this.jointResult();
    for (const o of m.overlaps) {
      const jo = j.overlaps.find((x) => x.a === o.a && x.b === o.b);
      if (jo?.ready) {
        o.ready = true;
        o.reason = '';
      }
      // once robots have driven through an overlap, say what the fit from passes still needs there
      else if (!m.ready && !o.ready && jo?.guidance && jo.segments > 0) o.reason = `${jo.guidance}; or wand: ${o.reason}`.slice(0, 500);
      // a wand result the guard rails refuse: every overlap it used says why
      if (d.kind === 'none' && d.refused && o.ready && !jo?.ready) {
        o.ready = false;
        o.reason = d.why.slice(0, 500);
      }
    }
    if (d.kind === 'joint')
      m.cameras = d.j.cameras.map((c) => ({
        slot: c.slot,
        registered: true,
        deltaYawDeg: c.deltaYawDeg,
        deltaM: [c.deltaM[0], c.deltaM[1]],
        residualRmsM: Number.isFinite(d.j.rmsM) ? d.j.rmsM : null,
        pairs: c.views,
        worldFromCamera: c.worldFromCamera,
      }));
    // Report poses in the world frame, as they will be stored.
    if (this.worldFromGrid) for (const c of m.cameras) c.worldFromCamera = composePose(this.worldFromGrid, c.worldFromCamera);
    return m;
  }

  /**
   * Solves every view collected so far in the session's worker (null without one: accept solves in line); accept on
   * `solved` once it resolves, and the hub's event loop never waits for the solve.
   */
  solveAll(): Promise<void> | null {
    return this.background ? this.background.solveAll(ACCEPT_MAX_AGE_MS) : null;
  }

  /**
   * Poses to store (world frame), lags (joint result only) and the final message; throws RegistrationNotReadyError naming
   * what is missing. What is stored is decided on every view collected, not on an older result (views may have come
   * since that showed the fit wrong): solved here, or `solved` by solveAll() just before.
   */
  accept(solved = false): { poses: Record<string, Pose3>; lags: Record<string, CameraLag>; message: RegistrationMessage } {
    if (!solved || !this.joint.latest()) this.joint.progress();
    const d = this.decision();
    if (d.kind === 'none') throw new RegistrationNotReadyError(`registration not ready: ${d.why}`.slice(0, 1900));
    if (d.kind === 'wand') return { poses: this.registration.poses(d.r, this.worldFromGrid), lags: {}, message: this.message('accepted') };
    const poses: Record<string, Pose3> = {};
    const lags: Record<string, CameraLag> = {};
    for (const c of d.j.cameras) {
      poses[c.slot] = this.worldFromGrid ? composePose(this.worldFromGrid, c.worldFromCamera) : c.worldFromCamera;
      lags[c.slot] = { ms: c.lagMs, stdMs: c.lagStdMs };
    }
    return { poses, lags, message: this.message('accepted') };
  }
}

/** What the hub gives the registration control (all its state stays in the hub). */
export interface RegistrationHubDeps {
  grid: () => GridConfig;
  /** Current registrations (world frame). */
  registrations: () => Record<string, Pose3>;
  worldTransform: () => Pose2 | undefined;
  /** Slots that hold a camera now. */
  cameraSlots: () => string[];
  now: () => number;
  /** Send to every dashboard. */
  broadcast: (m: RegistrationMessage) => void;
  /** Keep every camera running while collecting (true) or return to the hand-off policy (false). */
  holdCameras: (on: boolean) => void;
  /** Store accepted poses as the slots' registrations (persist, coordinator, config). */
  store: (poses: Record<string, Pose3>) => void;
  /** Lags solved with accepted poses (slot → ms behind the least late camera), applied to capture times. */
  storeLags?: (lags: Record<string, CameraLag>) => void;
  /** A camera's clock offset now (hub − camera, ms; undefined without the camera): views are re-timed to it. */
  clockOffsetMs?: (slot: string) => number | undefined;
  /** Solve the fit from passes in a worker thread (the hub), with where to say it could not. */
  background?: { warn: (message: string) => void };
}

export type RegistrationRequest = StartRegistration | AcceptRegistration | CancelRegistration;

/** The hub side of start → collect → accept/cancel; `handle` returns an error message to send back, or null. */
export function createRegistrationControl(deps: RegistrationHubDeps) {
  let session: RegistrationSession | null = null;
  const end = (state: 'accepted' | 'cancelled', msg?: RegistrationMessage) => {
    const s = session;
    session = null;
    s?.close();
    deps.holdCameras(false);
    if (s) deps.broadcast(msg ?? s.message(state));
  };
  return {
    get active(): boolean {
      return session !== null;
    },
    /** null, or what is wrong in words; an accept with a worker answers once its solve on every view is done. */
    handle(m: RegistrationRequest): string | null | Promise<string | null> {
      if (m.type === 'startRegistration') {
        const slots = m.slots ?? deps.cameraSlots();
        try {
          session?.close(); // a new start replaces a running one
          session = new RegistrationSession({
            grid: deps.grid(),
            slots,
            registrations: deps.registrations(),
            worldTransform: deps.worldTransform(),
            minPairs: m.minPairs,
            minSpreadM: m.minSpreadM,
            now: deps.now,
            ...(deps.background ? { background: deps.background } : {}),
            ...(deps.clockOffsetMs ? { clockOffsetMs: deps.clockOffsetMs } : {}),
          });
        } catch (err) {
          return `startRegistration: ${(err as Error).message}`;
        }
        deps.holdCameras(true);
        deps.broadcast(session.message('collecting'));
        return null;
      }
      if (!session) return `${m.type}: no registration is running (send startRegistration first)`;
      if (m.type === 'cancelRegistration') {
        end('cancelled');
        return null;
      }
      const s = session;
      const finish = (solved: boolean): string | null => {
        if (session !== s) return 'acceptRegistration: the registration ended while it solved (accepted, cancelled or restarted meanwhile)';
        try {
          const { poses, lags, message } = s.accept(solved);
          deps.store(poses);
          if (Object.keys(lags).length) deps.storeLags?.(lags);
          end('accepted', message);
          return null;
        } catch (err) {
          return `acceptRegistration: ${(err as Error).message}`;
        }
      };
      // the solve on every view runs in the worker; the ack (or the refusal) follows it
      const pending = s.solveAll();
      return pending ? pending.then(() => finish(true)) : finish(false);
    },
    /** Every camera `detections` while a registration runs, with its capture time in hub clock (the Coordinator's
     * frame stage): collected only (its cost is the camera's budget). */
    observe(slot: string, msg: Detections, captureHubMs: number): void {
      session?.observe(slot, msg, captureHubMs);
    },
    /** The coordinator's tick: progress to the dashboards when due (the solves run here, not per frame). */
    tick(): void {
      const out = session?.tick();
      if (out) deps.broadcast(out);
    },
    /** The grid changed: a running registration no longer applies. */
    cancel(): void {
      if (session) end('cancelled');
    },
  };
}
