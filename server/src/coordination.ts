import type { CameraInfo, Calibration, Detections, GridConfig, HandoffEvent, HubSettings, Pause, Pose, Pose3, Resume, Status, WorldFrame } from '@roundel/protocol';
import { buildSlots, createCoordinatorPort, toHandoffEvent, type ClockSample, type StepResult } from './coord/index.ts';

/** What one coordinator call asks the hub to do: publish poses, send pause/resume to cameras (by slot), log events. */
export interface CoordOutput {
  poses: Pose[];
  commands: { cameraId: string; message: Pause | Resume }[];
  events: HandoffEvent[];
}

/** The hub's view of server/src/coord's Coordinator; cameras are named by their slot id. */
export interface CoordinatorPort {
  onDetections(slot: string, msg: Detections, receiveTimeMs: number): CoordOutput;
  onCameraJoin(slot: string, info: { deviceId: string; calibration: Calibration | null }, nowMs: number): CoordOutput;
  onCameraLeave(slot: string, nowMs: number): CoordOutput;
  setGrid(grid: GridConfig, registrations: Record<string, Pose3>): void;
  setSettings(settings: HubSettings): void;
  tick(nowMs: number): CoordOutput;
  /** A camera `ping` (clock sync, one-way bound until full samples exist). */
  onPing?(slot: string, clientTimeMs: number, receiveTimeMs: number): void;
  /** A full four-timestamp ping exchange of the camera in `slot` (from `ping.lastPong`). */
  onClockSample?(slot: string, sample: ClockSample): void;
  /** A camera `status` (its reported state, fps, battery). */
  onStatus?(slot: string, status: Status, receiveTimeMs: number): CoordOutput;
  /** A camera-clock capture time of the camera in `slot` in hub clock (automatic registration pairs frames by it). */
  captureHubTime?(slot: string, captureTimeMs: number): number;
  /** A calibration uploaded by the camera in `slot`. */
  setCalibration?(slot: string, calibration: Calibration | null): void;
  /** The world frame changed (transform maps the origin camera's floor frame into the world); throws to reject it. */
  setWorldFrame?(worldFrame: WorldFrame): void;
  /** worldFromCamera of a slot as the coordinator uses it (grid, registration and world frame applied). */
  slotPose?(slot: string): Pose3 | null;
  /** What the coordinator thinks each camera (by slot) is doing. */
  cameraStates?(): Map<string, 'searching' | 'active' | 'paused' | 'offline'>;
  /** By slot: how late the camera's frames show the world behind its overlap neighbours' (CameraInfo.lag). */
  cameraLags?(): Map<string, NonNullable<CameraInfo['lag']>>;
  /** A lag solved by a registration for the camera in `slot` (applied to its capture times until the overlaps measure one). */
  setCameraLag?(slot: string, lag: NonNullable<CameraInfo['lag']>): void;
  /** Confirmed tracks now (for the four-marker world frame). */
  tracks?(): { targetId: string; position: [number, number, number] }[];
}

export interface CoordinatorInit {
  grid: GridConfig;
  registrations: Record<string, Pose3>;
  settings: HubSettings;
  now: () => number;
}

/** worldFromCamera of every slot from the grid and registrations alone (no world-frame transform). */
export function slotPoses(grid: GridConfig, registrations: Record<string, Pose3>): Map<string, Pose3> {
  const out = new Map<string, Pose3>();
  for (const [id, s] of buildSlots(grid, undefined, new Map(Object.entries(registrations)))) out.set(id, { R: s.worldFromCamera.R, t: s.worldFromCamera.t });
  return out;
}

/** The real coordinator (server/src/coord) behind the hub's port, with the calls the port adapter leaves out. */
export function createCoordinator(init: CoordinatorInit): CoordinatorPort {
  const port = createCoordinatorPort(init);
  const c = port.coordinator;
  const wire = (r: StepResult): CoordOutput => ({ poses: r.poses, commands: r.commands, events: r.events.map(toHandoffEvent) });
  return {
    onDetections: port.onDetections,
    onCameraJoin: port.onCameraJoin,
    onCameraLeave: port.onCameraLeave,
    setGrid: port.setGrid,
    setSettings: port.setSettings,
    tick: port.tick,
    onPing: (slot, clientTimeMs, receiveTimeMs) => c.onPing(slot, clientTimeMs, receiveTimeMs),
    onClockSample: (slot, sample) => void c.addClockSample(slot, sample),
    onStatus: (slot, status, receiveTimeMs) => wire(c.onStatus(slot, status, receiveTimeMs)),
    captureHubTime: (slot, captureTimeMs) => c.clockOf(slot).toHubTime(captureTimeMs),
    setCalibration: (slot, calibration) => c.setCameraModel(slot, calibration),
    setWorldFrame: (wf) => c.setWorldFrame(wf),
    slotPose: (slot) => c.slotPose(slot),
    cameraStates: () => new Map(c.cameraStates().map((x) => [x.deviceId, x.state])),
    cameraLags: () => new Map(c.cameraStates().flatMap((x) => (x.lag ? [[x.deviceId, x.lag] as const] : []))),
    setCameraLag: (slot, lag) => { if (c.cameraStates().some((x) => x.deviceId === slot)) c.setCameraLag(slot, lag); },
    tracks: () => c.tracks().filter((t) => t.confirmed && !t.lost).map((t) => ({ targetId: t.targetId, position: [t.position[0], t.position[1], t.position[2]] })),
  };
}
