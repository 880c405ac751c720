// One automatic-registration run as the hub sees it: frames in, throttled `registration` progress messages out,
// and on accept the `world ← camera` poses to store as the slots' registrations. Pure (clock injected).
import type { Detections, GridConfig, Pose2, RegistrationMessage } from '@roundel/protocol';
import { composePose, pose2To3 } from './grid.ts';
import { invertPose, type Pose3 } from '@roundel/geometry';
import { Registration, type RegistrationResult } from './registration.ts';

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
}

/** Wire form of a result (NaN → null). */
export function toRegistrationMessage(r: RegistrationResult, state: RegistrationMessage['state']): RegistrationMessage {
  const num = (x: number) => (Number.isFinite(x) ? x : null);
  return {
    type: 'registration', timeMs: r.timeMs, state, originSlot: r.originSlot, ready: r.ready, outliers: r.outliers,
    overlaps: r.overlaps.map((o) => ({
      a: o.a, b: o.b, pairs: o.pairs, inliers: o.inliers, spreadM: o.spreadM, residualRmsM: num(o.residualRmsM), yawStdDeg: num(o.yawStdDeg),
      ready: o.ready, reason: o.reason.slice(0, 500),
    })),
    cameras: r.cameras.map((c) => ({
      slot: c.slot, registered: c.registered, deltaYawDeg: c.deltaYawDeg, deltaM: [c.deltaM[0], c.deltaM[1]], residualRmsM: num(c.residualRmsM), pairs: c.pairs,
      worldFromCamera: c.worldFromCamera,
    })),
  };
}

export class RegistrationNotReadyError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'RegistrationNotReadyError';
  }
}

export class RegistrationSession {
  readonly registration: Registration;
  private readonly worldFromGrid: Pose3 | undefined;
  private readonly intervalMs: number;
  private readonly now: () => number;
  private lastSentMs = -Infinity;

  constructor(o: RegistrationSessionOptions) {
    this.worldFromGrid = o.worldTransform ? pose2To3(o.worldTransform) : undefined;
    const gridFromWorld = this.worldFromGrid ? invertPose(this.worldFromGrid) : undefined;
    const initialPoses: Record<string, Pose3> = {};
    for (const [slot, pose] of Object.entries(o.registrations ?? {})) initialPoses[slot] = gridFromWorld ? composePose(gridFromWorld, pose) : pose;
    this.intervalMs = o.progressIntervalMs ?? 500;
    this.now = o.now;
    this.registration = new Registration({ grid: o.grid, slots: o.slots, initialPoses, minPairs: o.minPairs, minSpreadM: o.minSpreadM, now: o.now });
  }

  /** A camera frame (capture time in hub clock); returns a progress message when one is due. */
  observe(slot: string, msg: Detections, captureHubMs: number): RegistrationMessage | null {
    this.registration.observe(slot, msg, captureHubMs);
    const t = this.now();
    if (t - this.lastSentMs < this.intervalMs) return null;
    this.lastSentMs = t;
    return this.message('collecting');
  }

  message(state: RegistrationMessage['state']): RegistrationMessage {
    const m = toRegistrationMessage(this.registration.progress(), state);
    // Report poses in the world frame, as they will be stored.
    if (this.worldFromGrid) for (const c of m.cameras) c.worldFromCamera = composePose(this.worldFromGrid, c.worldFromCamera);
    return m;
  }

  /** Poses to store (world frame) and the final message; throws RegistrationNotReadyError naming what is missing. */
  accept(): { poses: Record<string, Pose3>; message: RegistrationMessage } {
    const r = this.registration.progress();
    if (!r.ready) {
      const missing = r.cameras.filter((c) => !c.registered).map((c) => c.slot);
      const why = r.overlaps.filter((o) => !o.ready).map((o) => `${o.a}|${o.b}: ${o.reason}`).join('; ');
      throw new RegistrationNotReadyError(`registration not ready: ${missing.join(', ')} not registered (${why})`.slice(0, 1900));
    }
    return { poses: this.registration.poses(r, this.worldFromGrid), message: this.message('accepted') };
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
  /** Capture time (camera clock) → hub clock. */
  captureHubTime: (slot: string, captureTimeMs: number) => number;
}

export type RegistrationRequest =
  | { type: 'startRegistration'; slots?: string[]; minPairs?: number; minSpreadM?: number }
  | { type: 'acceptRegistration' }
  | { type: 'cancelRegistration' };

/** The hub side of start → collect → accept/cancel; `handle` returns an error message to send back, or null. */
export function createRegistrationControl(deps: RegistrationHubDeps) {
  let session: RegistrationSession | null = null;
  const end = (state: 'accepted' | 'cancelled', msg?: RegistrationMessage) => {
    const s = session;
    session = null;
    deps.holdCameras(false);
    if (s) deps.broadcast(msg ?? s.message(state));
  };
  return {
    get active(): boolean { return session !== null; },
    handle(m: RegistrationRequest): string | null {
      if (m.type === 'startRegistration') {
        const slots = m.slots ?? deps.cameraSlots();
        try {
          session = new RegistrationSession({
            grid: deps.grid(), slots, registrations: deps.registrations(), worldTransform: deps.worldTransform(),
            minPairs: m.minPairs, minSpreadM: m.minSpreadM, now: deps.now,
          });
        } catch (err) {
          return `startRegistration: ${(err as Error).message}`;
        }
        deps.holdCameras(true);
        deps.broadcast(session.message('collecting'));
        return null;
      }
      if (!session) return `${m.type}: no registration is running (send startRegistration first)`;
      if (m.type === 'cancelRegistration') { end('cancelled'); return null; }
      try {
        const { poses, message } = session.accept();
        deps.store(poses);
        end('accepted', message);
        return null;
      } catch (err) {
        return `acceptRegistration: ${(err as Error).message}`;
      }
    },
    /** Every camera `detections` while a registration runs. */
    onDetections(slot: string, msg: Detections): void {
      if (!session) return;
      const out = session.observe(slot, msg, deps.captureHubTime(slot, msg.captureTimeMs));
      if (out) deps.broadcast(out);
    },
    /** The grid changed: a running registration no longer applies. */
    cancel(): void { if (session) end('cancelled'); },
  };
}
