// The one seam between the hub (transport) and the Coordinator: cameras are named by their slot id, outputs are wire
// messages (poses, pause/resume by slot, hand-off events). Every method is required; the hub calls each directly.
import type {
  CameraInfo,
  Calibration,
  Detections,
  GridConfig,
  HandoffEvent,
  HubSettings,
  Pause,
  Pose,
  Pose2,
  Pose3,
  RegistrationMessage,
  Resume,
  Status,
  WorldFrame,
} from '@roundel/protocol';
import type { ClockSample } from './clock-sync.ts';
import { Coordinator, type StepResult, toHandoffEvent } from './coordinator.ts';
import { buildSlots } from './grid.ts';
import { createRegistrationControl, type RegistrationRequest } from './registration-session.ts';

/** What one coordinator call asks the hub to do: publish poses, send pause/resume to cameras (by slot), log events. */
export interface CoordOutput {
  poses: Pose[];
  commands: { cameraId: string; message: Pause | Resume }[];
  events: HandoffEvent[];
}

export interface CoordinatorInit {
  grid: GridConfig;
  registrations: Record<string, Pose3>;
  settings: HubSettings;
  now: () => number;
  /** What the registration stage needs from the hub; without it (a coordinator alone) its messages go nowhere. */
  registration?: RegistrationHooks;
}

/** The hub's side of automatic registration: its state, and what it does with progress and accepted poses. */
export interface RegistrationHooks {
  grid(): GridConfig;
  /** Current registrations (world frame). */
  registrations(): Record<string, Pose3>;
  worldTransform(): Pose2 | undefined;
  /** Slots that hold a connected camera now. */
  cameraSlots(): string[];
  /** Progress and results, for every dashboard. */
  broadcast(m: RegistrationMessage): void;
  /** Every camera is asked to run while a registration collects. */
  resumeAll(reason: string): void;
  /** Accepted poses become the slots' registrations (the hub persists them and hands them back through setGrid). */
  store(poses: Record<string, Pose3>): void;
  /** Something the user should know that is no error of theirs (the hub's log). */
  warn?(message: string): void;
}

/** The hub's view of the Coordinator; cameras are named by their slot id. */
export interface CoordinatorPort {
  onDetections(slot: string, msg: Detections, receiveTimeMs: number): CoordOutput;
  onCameraJoin(slot: string, info: { deviceId: string; calibration: Calibration | null }, nowMs: number): CoordOutput;
  onCameraLeave(slot: string, nowMs: number): CoordOutput;
  setGrid(grid: GridConfig, registrations: Record<string, Pose3>): void;
  setSettings(settings: HubSettings): void;
  tick(nowMs: number): CoordOutput;
  /** A camera `ping` (clock sync, one-way bound until full samples exist). */
  onPing(slot: string, clientTimeMs: number, receiveTimeMs: number): void;
  /** A full four-timestamp ping exchange of the camera in `slot` (from `ping.lastPong`); returns that sample's offset and round trip. */
  onClockSample(slot: string, sample: ClockSample): { offsetMs: number; rttMs: number };
  /** The clock of the camera in `slot` (offset = hub − camera, ms; rttMs null with one-way bounds only); null without a camera there. */
  cameraClock(slot: string): { offsetMs: number; rttMs: number | null } | null;
  /** A camera `status` (its reported state, fps, battery). */
  onStatus(slot: string, status: Status, receiveTimeMs: number): CoordOutput;
  /** A calibration uploaded by the camera in `slot`. */
  setCalibration(slot: string, calibration: Calibration | null): void;
  /** The world frame changed (transform maps the origin camera's floor frame into the world); throws to reject it. */
  setWorldFrame(worldFrame: WorldFrame): void;
  /** worldFromCamera of a slot as the coordinator uses it (grid, registration and world frame applied). */
  slotPose(slot: string): Pose3 | null;
  /** What the coordinator thinks each camera (by slot) is doing. */
  cameraStates(): Map<string, 'searching' | 'active' | 'paused' | 'offline'>;
  /** By slot: how late the camera's frames show the world behind its overlap neighbours' (CameraInfo.lag). */
  cameraLags(): Map<string, NonNullable<CameraInfo['lag']>>;
  /** By slot: how many targets the camera has in view (from its last frame; 0 while paused). */
  targetsInView(): Map<string, number>;
  /** A lag solved by a registration for the camera in `slot` (applied to its capture times until the overlaps measure one). */
  setCameraLag(slot: string, lag: NonNullable<CameraInfo['lag']>): void;
  /** Confirmed tracks now (for the four-marker world frame). */
  tracks(): { targetId: string; position: [number, number, number] }[];
  /** A dashboard's startRegistration / acceptRegistration / cancelRegistration: the error to send back, or null. */
  /** null, or what is wrong in words; an accept answers once its solve on every view is done (in a worker: a promise). */
  registrationRequest(m: RegistrationRequest): string | null | Promise<string | null>;
  /** The grid was replaced: a running registration no longer applies. */
  cancelRegistration(): void;
}

/** worldFromCamera of every slot from the grid and registrations alone (no world-frame transform). */
export function slotPoses(grid: GridConfig, registrations: Record<string, Pose3>): Map<string, Pose3> {
  const out = new Map<string, Pose3>();
  for (const [id, s] of buildSlots(grid, undefined, new Map(Object.entries(registrations))))
    out.set(id, { R: s.worldFromCamera.R, t: s.worldFromCamera.t });
  return out;
}

const wire = (r: StepResult): CoordOutput => ({
  poses: r.poses,
  commands: r.commands.map((c) => ({ cameraId: c.slot, message: c.message })),
  events: r.events.map(toHandoffEvent),
});

/** The real Coordinator behind the hub's port; automatic registration is its frame stage. */
export function createCoordinator(init: CoordinatorInit): CoordinatorPort {
  const c = new Coordinator({ grid: init.grid, settings: { handoff: init.settings.handoff, fusion: init.settings.fusion }, now: init.now });
  for (const [slot, pose] of Object.entries(init.registrations)) c.setSlotPose(slot, pose);
  const hooks = init.registration;
  const registration = createRegistrationControl({
    grid: () => hooks?.grid() ?? init.grid,
    registrations: () => hooks?.registrations() ?? init.registrations,
    worldTransform: () => hooks?.worldTransform(),
    cameraSlots: () => hooks?.cameraSlots() ?? c.cameraStates().map((x) => x.slot),
    now: init.now,
    broadcast: (m) => hooks?.broadcast(m),
    // Every camera runs while collecting; afterwards the hand-off policy decides again.
    holdCameras: (on) => {
      c.holdAllCameras(on);
      if (on) hooks?.resumeAll('automatic registration: every camera runs');
    },
    store: (poses) => hooks?.store(poses),
    // the hub's registrations solve their fit from passes in a worker thread, off its event loop
    background: { warn: (m) => hooks?.warn?.(m) },
    storeLags: (lags) => {
      for (const [slot, lag] of Object.entries(lags)) if (c.hasCamera(slot)) c.setCameraLag(slot, lag);
    },
    clockOffsetMs: (slot) => (c.hasCamera(slot) ? c.clockOf(slot).offsetMs : undefined),
  });
  c.setFrameStage(registration);
  return {
    onDetections: (slot, msg, receiveTimeMs) => wire(c.onDetections(slot, msg, receiveTimeMs)),
    onCameraJoin: (slot, info) => wire(c.addCamera(slot, info.calibration ?? undefined)),
    onCameraLeave: (slot) => wire(c.removeCamera(slot)),
    setGrid(grid, registrations) {
      c.setGrid(grid);
      for (const slot of Object.keys(registrations)) c.setSlotPose(slot, registrations[slot]);
    },
    setSettings: (next) => void c.setSettings({ handoff: next.handoff, fusion: next.fusion }),
    tick: (nowMs) => {
      const out = wire(c.tick(nowMs));
      registration.tick(); // the registration solves run here, never per frame (their cost is not a camera's)
      return out;
    },
    onPing: (slot, clientTimeMs, receiveTimeMs) => void c.onPing(slot, clientTimeMs, receiveTimeMs),
    onClockSample: (slot, sample) => c.addClockSample(slot, sample),
    cameraClock: (slot) => {
      if (!c.hasCamera(slot)) return null;
      const k = c.clockOf(slot);
      return { offsetMs: k.offsetMs, rttMs: Number.isFinite(k.rttMs) ? k.rttMs : null };
    },
    onStatus: (slot, status, receiveTimeMs) => wire(c.onStatus(slot, status, receiveTimeMs)),
    setCalibration: (slot, calibration) => c.setCameraModel(slot, calibration),
    setWorldFrame: (wf) => c.setWorldFrame(wf),
    slotPose: (slot) => c.slotPose(slot),
    cameraStates: () => new Map(c.cameraStates().map((x) => [x.slot, x.state])),
    cameraLags: () =>
      new Map(
        c
          .cameraStates()
          .flatMap((x) =>
            x.lag
              ? [[x.slot, { ...x.lag, ...(x.lagSource ? { source: x.lagSource } : {}), corrected: x.lagApplied === true }] as const]
              : [],
          ),
      ),
    targetsInView: () => new Map(c.cameraStates().map((x) => [x.slot, x.targetsInView])),
    setCameraLag: (slot, lag) => {
      if (c.hasCamera(slot)) c.setCameraLag(slot, lag);
    },
    tracks: () =>
      c
        .tracks()
        .filter((t) => t.confirmed && !t.lost)
        .map((t) => ({ targetId: t.targetId, position: [t.position[0], t.position[1], t.position[2]] })),
    registrationRequest: (m) => registration.handle(m),
    cancelRegistration: () => registration.cancel(),
  };
}
