// The hub's coordination logic: camera → world mapping, hand-off (which cameras pause/resume), fusion and tracking.
// Pure: no sockets, no timers; the caller passes receive times and calls tick() periodically.
import type {
  CameraModel, Detections, GridConfig, HandoffEvent, HandoffEventKind, Pause, Pose, Resume, Status, WorldFrame,
} from '@roundel/protocol';
import { ClockSync, type ClockSample } from './clock-sync.ts';
import { IdVote } from './id-vote.ts';
import { type CameraLag, LagEstimator, type LagView } from './lag.ts';
import { buildSlots, type Edge, EDGES, pose2To3, ringDistance, type Slot, validateGrid } from './grid.ts';
import { initState, positionCovariance, predict, update, type CvState } from './kalman.ts';
import { composePose, fuseGaussian, invertPose, type Pose3, rotateVariance, transformPoint, type Vec3 } from '@roundel/geometry';
import { type CoordinatorSettings, type CoordinatorSettingsPatch, DEFAULT_COORDINATOR_SETTINGS, mergeSettings } from './settings.ts';

/** A message for one camera; send `message` as is. */
export interface CameraCommand { cameraId: string; message: Pause | Resume }

/** A decision or camera change. Wire form: toHandoffEvent(e). */
export interface CoordEvent {
  timeMs: number;
  kind: HandoffEventKind;
  cameraId: string;
  /** Slot of the camera (null when it has none in the current grid). */
  slot: string | null;
  reason: string;
  /** Targets the decision is about (may be empty). */
  targets: string[];
}

export interface StepResult { poses: Pose[]; commands: CameraCommand[]; events: CoordEvent[] }

export type CoordCameraState = 'searching' | 'active' | 'paused' | 'offline';

export interface CameraStatus {
  deviceId: string;
  slot: string | null;
  /** 'searching' = running with no target in view; 'active' = running with a target; 'paused'; 'offline' = silent for offlineTimeoutMs. */
  state: CoordCameraState;
  /** What the coordinator last told the camera (or what it reported). */
  commanded: 'active' | 'paused';
  /** State the camera itself last reported in `status`. */
  reportedState: Status['state'] | null;
  connected: boolean;
  fps?: number;
  msPerFrame?: number;
  battery?: Status['battery'];
  resolution?: Status['resolution'];
  worldFromCamera: Pose3 | null;
  targetsInView: number;
  targetIds: string[];
  /** Consecutive frames without a target. */
  misses: number;
  lastSeenMs: number | null;
  clockOffsetMs: number;
  /** How late its frames show the world behind the least late camera it overlaps with, ms ± std (null until measured); applied to its capture times. */
  lag: CameraLag | null;
  /** Where `lag` comes from: 'overlaps' (measured continuously), 'registration' (solved with the poses, until the overlaps measure it again). */
  lagSource?: 'overlaps' | 'registration';
  /** The lag corrects its capture times (a registered camera's, or one a registration solved; not a small or uncertain one). */
  lagApplied?: boolean;
}

export interface TrackInfo {
  targetId: string;
  /** Hub-voted marker ID (undefined: none confirmed yet, or a plain marker). */
  markerId?: number;
  confirmed: boolean;
  lost: boolean;
  hits: number;
  timeMs: number;
  position: Vec3;
  velocity: Vec3;
  covariance: number[];
  lastCamera: string;
  lastSeenMs: number;
}

export interface CoordinatorOptions {
  grid: GridConfig;
  settings?: CoordinatorSettingsPatch;
  /** Hub clock, ms (default Date.now); used by addCamera/removeCamera/setters for event times. */
  now?: () => number;
}

/** An error the transport maps to a protocol error code. */
export class CoordinatorError extends Error {
  constructor(readonly code: 'unknownCamera' | 'unknownSlot' | 'slotTaken' | 'badGrid' | 'badSettings' | 'badWorldFrame', message: string) {
    super(message);
    this.name = 'CoordinatorError';
  }
}

interface InView {
  /** Last edge distances in px, newest last, at most approachFrames + 1 each. */
  history: Record<Edge, number[]>;
  frameWidth: number;
  frameHeight: number;
}

interface Camera {
  cameraId: string;
  slotId: string;
  model?: CameraModel;
  commanded: 'active' | 'paused';
  reportedState: Status['state'] | null;
  online: boolean;
  misses: number;
  lastMessageMs: number | null;
  inView: Map<Track, InView>;
  clock: ClockSync;
  fullClockSamples: boolean;
  status?: Status;
  lastCommandMs: number;
  /** Pixel-only targets in the last frame. */
  pixelInView: number;
  /** Lag given by a registration (applied until the overlaps measure one). */
  seededLag?: CameraLag;
}

/** One detection of the current frame while it is processed; yawWorld: the code's zero phase about world z, rad. */
interface Det { z: Vec3 | null; r: Vec3; id?: number; conf?: number; yawWorld?: number; u: number; v: number; track?: Track; duplicate?: boolean }

/** yaw: world heading of this view when its ID read agreed with the track's marker ID. */
interface Measurement { cameraId: string; slotId: string; z: Vec3; r: Vec3; timeMs: number; yaw?: number }

/** Association cost of an ID read that agrees (−) or disagrees (+) with a track, in units of (distance / gate)². */
const ID_WEIGHT = 0.1;

/** A frame older than the track's estimate by up to this is fused into it (moved forward along the velocity), ms; older ones are dropped. */
const MAX_LATE_MS = 500;

/** Views per camera and track are kept this long, ms (lag estimation needs ± 150 ms around another camera's view). */
const VIEW_HISTORY_MS = 400;
/** Association also follows a camera's own views of a track when its last one is at most this old, ms. */
const OWN_VIEW_MS = 250;

/** A published yaw without a new reading is held this long, ms. */
const YAW_HOLD_MS = 500;

/** Heading about world z of a detection's zero-phase direction (DetectedTarget.yaw in its marker plane). */
function worldYaw(R: number[], yawPlane: number, normalCam: readonly number[] | null): number | undefined {
  // plane normal toward the camera; without one, the floor's (world +z) seen from the camera
  const n = normalCam ?? [R[6], R[7], R[8]];
  const ln = Math.hypot(n[0], n[1], n[2]);
  if (!(ln > 0)) return undefined;
  const n0 = n[0] / ln, n1 = n[1] / ln, n2 = n[2] / ln;
  let x0 = 1 - n0 * n0, x1 = -n0 * n1, x2 = -n0 * n2;
  const lx = Math.hypot(x0, x1, x2);
  if (lx < 1e-9) return undefined;
  x0 /= lx; x1 /= lx; x2 /= lx;
  const y0 = x1 * n2 - x2 * n1, y1 = x2 * n0 - x0 * n2, y2 = x0 * n1 - x1 * n0;
  const c = Math.cos(yawPlane), sn = Math.sin(yawPlane);
  const d = [c * x0 + sn * y0, c * x1 + sn * y1, c * x2 + sn * y2];
  const wx = R[0] * d[0] + R[1] * d[1] + R[2] * d[2], wy = R[3] * d[0] + R[4] * d[1] + R[5] * d[2];
  return Math.hypot(wx, wy) > 1e-6 ? Math.atan2(wy, wx) : undefined;
}

interface Track {
  /** Public id once confirmed (t1, t2, … or m<markerId>), internal id before. */
  id: string;
  /** The ID the track's vote settled on; changes only on overwhelming contrary evidence (IdVote.decide). */
  markerId?: number;
  vote: IdVote;
  /** Last published heading, rad, and the capture time of its reading. */
  yaw?: number;
  yawTimeMs: number;
  confirmed: boolean;
  hits: number;
  base: CvState | undefined;
  state: CvState;
  group: { timeMs: number; meas: Measurement[] };
  lastReceiveMs: number;
  lastCameraId: string;
  lastSlotId: string;
  lost: boolean;
  lostAtMs: number;
  /** Recovery ring reached so far (0 = none). */
  ring: number;
  /** A target seen only in pixels by one camera (no calibration, no positionCam): used for hand-off only, never published. */
  pixelOnly?: boolean;
  /** Tracks seen beside this one in a single camera frame: distinct markers, never merged (see associate). */
  apart?: WeakSet<Track>;
  /** Each camera's recent views of the track at their reported capture times (association follows them, see ownViewD2; lag.ts measures lags from them). */
  views?: Map<string, LagView[]>;
}

/** A measured lag is applied once its standard deviation is at most this, ms. */
const APPLY_LAG_MAX_STD_MS = 8;
/** Smaller lags (and lags under three standard deviations) are not applied: noise, not a late pipeline (10 ms is 1 cm at 1 m/s), ms. */
const MIN_APPLIED_LAG_MS = 10;

/** Pixel-only targets of consecutive frames are the same when their centres are closer than this fraction of the frame width. */
const PIXEL_MATCH_FRACTION = 0.1;

function pixelTrack(id: string): Track {
  return {
    id, confirmed: false, hits: 0, vote: new IdVote(), yawTimeMs: -Infinity, base: undefined, state: initState(0, [0, 0, 0], [1, 1, 1]), group: { timeMs: 0, meas: [] },
    lastReceiveMs: 0, lastCameraId: '', lastSlotId: '', lost: false, lostAtMs: 0, ring: 0, pixelOnly: true,
  };
}

/** A coded track counts as seen by another camera "now" when that camera's view of it is at most this old, ms. */
const SHADOW_WINDOW_MS = 100;

/** After a command, a camera's status that disagrees is assumed to predate it for this long, ms. */
const STATUS_GRACE_MS = 1000;

const OPPOSITE: Record<Edge, Edge> = { left: 'right', right: 'left', top: 'bottom', bottom: 'top' };

function pushLimited(xs: number[], x: number, max: number): void {
  xs.push(x);
  while (xs.length > max) xs.shift();
}

function edgeLimitPx(iv: InView, e: Edge, edgeThreshold: number): number {
  return edgeThreshold * (e === 'left' || e === 'right' ? iv.frameWidth : iv.frameHeight);
}

/** The target's latest distance to edge `e` is below the threshold. */
function isNear(iv: InView, e: Edge, edgeThreshold: number): boolean {
  const hs = iv.history[e];
  return hs.length > 0 && hs[hs.length - 1] < edgeLimitPx(iv, e, edgeThreshold);
}

/** The distance to edge `e` shrank over each of the last `frames` frames. */
function isApproaching(iv: InView, e: Edge, frames: number): boolean {
  const hs = iv.history[e];
  if (hs.length < frames + 1) return false;
  for (let i = hs.length - frames; i < hs.length; i++) if (!(hs[i] < hs[i - 1])) return false;
  return true;
}

const emptyResult = (): StepResult => ({ poses: [], commands: [], events: [] });

/** Wire form of an event (@roundel/protocol HandoffEvent). */
export function toHandoffEvent(e: CoordEvent): HandoffEvent {
  const out: HandoffEvent = { timeMs: e.timeMs, kind: e.kind, camera: e.slot ?? e.cameraId, reason: e.reason.slice(0, 500) };
  if (e.targets.length) out.targetId = e.targets[0];
  if (e.kind === 'renamed' && e.targets.length > 1) out.renamedTo = e.targets[1];
  return out;
}

export class Coordinator {
  private settingsValue: CoordinatorSettings;
  private gridValue: GridConfig;
  private worldFromGrid: Pose3 | undefined;
  private worldFrameValue: WorldFrame | undefined;
  private registered = new Map<string, Pose3>();
  private slots: Map<string, Slot>;
  private cameras = new Map<string, Camera>();
  private cameraBySlot = new Map<string, Camera>();
  private trackList: Track[] = [];
  /** Tracks by the slot that saw them last (association only looks at a camera's slot and the 8 around it). */
  private tracksBySlot = new Map<string, Set<Track>>();
  private tracksByMarker = new Map<number, Track>();
  private nextTrackNumber = 1;
  private nextTentative = 1;
  private nextPixelTrack = 1;
  /** Sum of pixelInView over online running cameras (a pixel-only target counts as found for start-up search). */
  private pixelTargets = 0;
  private readonly now: () => number;
  private readonly lag = new LagEstimator();
  /** Lag applied to each camera's last frame, ms (its views are kept at reported times). */
  private readonly lagInUse = new Map<string, number>();

  constructor(options: CoordinatorOptions) {
    if (!options || typeof options !== 'object') throw new Error('Coordinator options must be { grid, settings?, now? }');
    this.now = options.now ?? Date.now;
    this.settingsValue = this.checkedSettings(DEFAULT_COORDINATOR_SETTINGS, options.settings);
    this.gridValue = this.checkedGrid(options.grid);
    this.slots = buildSlots(this.gridValue);
  }

  // ------------------------------------------------------------------ configuration

  get settings(): CoordinatorSettings { return mergeSettings(this.settingsValue, undefined); }
  get grid(): GridConfig { return this.gridValue; }

  /** Change any subset of settings; throws CoordinatorError('badSettings') naming the bad value (nothing changes then). */
  setSettings(patch: CoordinatorSettingsPatch): CoordinatorSettings {
    this.settingsValue = this.checkedSettings(this.settingsValue, patch);
    return this.settings;
  }

  /** Replace the grid; cameras keep their slot ids (a camera whose slot is gone stays connected but unplaced). */
  setGrid(grid: GridConfig): void {
    const g = this.checkedGrid(grid);
    this.slots = buildSlots(g, this.worldFromGrid, this.registered);
    this.gridValue = g;
    this.lag.reset(); // camera placements changed: the overlaps' offsets did too
  }

  /** World frame: `transform` maps the origin camera's floor frame into the world (identity when absent). */
  setWorldFrame(worldFrame: WorldFrame): void {
    if (!worldFrame || typeof worldFrame !== 'object') throw new CoordinatorError('badWorldFrame', 'worldFrame must be an object');
    const t = worldFrame.transform;
    if (t && ![t.theta, t.tx, t.ty].every(Number.isFinite)) throw new CoordinatorError('badWorldFrame', 'worldFrame.transform must have finite theta, tx, ty');
    this.worldFromGrid = t ? pose2To3(t) : undefined;
    this.worldFrameValue = worldFrame;
    this.slots = buildSlots(this.gridValue, this.worldFromGrid, this.registered);
  }

  get worldFrame(): WorldFrame | undefined { return this.worldFrameValue; }

  /** Registered pose `world ← camera` of a slot (4 markers in view or automatic registration); null returns it to the grid layout. */
  setSlotPose(slotId: string, worldFromCamera: Pose3 | null): void {
    if (!this.slots.has(slotId)) throw new CoordinatorError('unknownSlot', `slot ${slotId} is not in the ${this.gridValue.rows} × ${this.gridValue.cols} grid`);
    const registered = new Map(this.registered);
    if (worldFromCamera) registered.set(slotId, worldFromCamera);
    else registered.delete(slotId);
    try {
      this.slots = buildSlots(this.gridValue, this.worldFromGrid, registered);
    } catch (e) {
      throw new CoordinatorError('badWorldFrame', (e as Error).message);
    }
    const before = this.slots.get(slotId)?.worldFromCamera;
    this.registered = registered;
    const cam = this.cameraBySlot.get(slotId);
    if (cam) {
      this.lag.forgetCamera(cam.cameraId); // its views moved
      const after = this.slots.get(slotId)?.worldFromCamera;
      if (before && after) this.moveCameraViews(cam.cameraId, composePose(after, invertPose(before)));
    }
  }

  /**
   * A camera's pose changed (a registration): its recent views and the tracks it alone follows move with it, so the
   * next frame lands where the track is (a re-registration never splits a track).
   */
  private moveCameraViews(cameraId: string, delta: Pose3): void {
    const move = (z: Vec3): Vec3 => transformPoint(delta, z);
    for (const t of this.trackList) {
      const mine = t.views?.get(cameraId);
      if (mine) for (const v of mine) v.z = move(v.z);
      const g = t.group.meas;
      if (!g.length || g.some((m) => m.cameraId !== cameraId)) continue;
      for (const m of g) m.z = move(m.z);
      for (const st of [t.state, t.base]) {
        if (!st) continue;
        st.position = move(st.position);
        const v = st.velocity, R = delta.R;
        st.velocity = [R[0] * v[0] + R[1] * v[1] + R[2] * v[2], R[3] * v[0] + R[4] * v[1] + R[5] * v[2], R[6] * v[0] + R[7] * v[1] + R[8] * v[2]];
      }
    }
  }

  /** A lag solved by a registration (ms behind the least late camera); applied until the overlaps measure one. null clears it. */
  setCameraLag(cameraId: string, lag: CameraLag | null): void {
    this.camera(cameraId).seededLag = lag ?? undefined;
  }

  /**
   * A camera's lag and where it comes from; `apply`: it corrects the capture times. The overlaps' measurement is only
   * applied to a registered camera: before registration a placement offset along the travel reads as a lag.
   */
  private appliedLag(cam: Camera, lags: Map<string, CameraLag>): { lag: CameraLag; source: 'overlaps' | 'registration'; apply: boolean } | null {
    const m = lags.get(cam.cameraId);
    const ok = (l: CameraLag) => l.stdMs <= APPLY_LAG_MAX_STD_MS && l.ms >= Math.max(MIN_APPLIED_LAG_MS, 3 * l.stdMs);
    if (m && m.stdMs <= APPLY_LAG_MAX_STD_MS && (this.registered.has(cam.slotId) || !cam.seededLag)) return { lag: m, source: 'overlaps', apply: ok(m) && this.registered.has(cam.slotId) };
    if (cam.seededLag) return { lag: cam.seededLag, source: 'registration', apply: ok(cam.seededLag) };
    return m ? { lag: m, source: 'overlaps', apply: false } : null;
  }

  slotPose(slotId: string): Pose3 | null { return this.slots.get(slotId)?.worldFromCamera ?? null; }

  // ------------------------------------------------------------------ cameras

  /** A camera joined (or reconnected) in `slotId`; it starts running (searching). */
  addCamera(cameraId: string, slotId: string, cameraModel?: CameraModel): StepResult {
    if (typeof cameraId !== 'string' || !cameraId) throw new Error('addCamera: cameraId must be a non-empty string');
    if (!this.slots.has(slotId)) throw new CoordinatorError('unknownSlot', `slot ${slotId} is not in the ${this.gridValue.rows} × ${this.gridValue.cols} grid`);
    const holder = this.cameraBySlot.get(slotId);
    if (holder && holder.cameraId !== cameraId) throw new CoordinatorError('slotTaken', `slot ${slotId} is held by camera ${holder.cameraId}`);
    const old = this.cameras.get(cameraId);
    if (old) { this.clearView(old); this.cameraBySlot.delete(old.slotId); }
    this.lag.forgetCamera(cameraId); // a new session: its capture pipeline (and lag) starts afresh
    const cam: Camera = {
      cameraId, slotId, model: cameraModel ?? old?.model, commanded: 'active', reportedState: null, online: true, misses: 0,
      lastMessageMs: this.now(), inView: new Map(), clock: old?.clock ?? new ClockSync(), fullClockSamples: old?.fullClockSamples ?? false, lastCommandMs: -Infinity, pixelInView: 0,
    };
    this.cameras.set(cameraId, cam);
    this.cameraBySlot.set(slotId, cam);
    const out = emptyResult();
    this.event(out, this.now(), 'join', cam, old ? `reconnected in ${slotId}` : `joined in ${slotId}`, []);
    return out;
  }

  /** A camera left (socket closed or moved away). */
  removeCamera(cameraId: string): StepResult {
    const cam = this.cameras.get(cameraId);
    const out = emptyResult();
    if (!cam) return out;
    const seen = this.seenTracks(cam);
    this.clearView(cam);
    this.cameras.delete(cameraId);
    this.lag.forgetCamera(cameraId);
    if (this.cameraBySlot.get(cam.slotId) === cam) this.cameraBySlot.delete(cam.slotId);
    this.event(out, this.now(), 'leave', cam, 'disconnected', seen);
    this.coverFor(cam, seen, this.now(), out, 'disconnected');
    return out;
  }

  /** Calibration from the phone; used to map detections without positionCam to the floor. */
  setCameraModel(cameraId: string, model: CameraModel | null): void {
    this.camera(cameraId).model = model ?? undefined;
  }

  /** Clock of a camera, for the transport's ping handling. */
  clockOf(cameraId: string): ClockSync { return this.camera(cameraId).clock; }

  /** A full ping exchange (camera send/receive times from the camera, hub times from the hub). */
  addClockSample(cameraId: string, sample: ClockSample): { offsetMs: number; rttMs: number } {
    const cam = this.camera(cameraId);
    cam.fullClockSamples = true;
    return cam.clock.addSample(sample);
  }

  /** A camera `ping` received at hub time `receiveTimeMs` (one-way bound on the offset until full samples exist). */
  onPing(cameraId: string, clientTimeMs: number, receiveTimeMs: number): StepResult {
    const cam = this.camera(cameraId);
    const out = emptyResult();
    this.touch(cam, receiveTimeMs, out);
    if (!cam.fullClockSamples) cam.clock.addOneWay(clientTimeMs, receiveTimeMs);
    return out;
  }

  onStatus(cameraId: string, status: Status, receiveTimeMs: number): StepResult {
    const cam = this.camera(cameraId);
    const out = emptyResult();
    this.touch(cam, receiveTimeMs, out);
    cam.status = status;
    cam.reportedState = status.state;
    const running = status.state !== 'paused';
    // A status sent before our last command arrived says nothing about the camera now.
    if (receiveTimeMs - cam.lastCommandMs < STATUS_GRACE_MS) return out;
    if (running && cam.commanded === 'paused') {
      cam.commanded = 'active';
      cam.misses = 0;
      this.event(out, receiveTimeMs, 'resume', cam, 'camera reports it is running', []);
    } else if (!running && cam.commanded === 'active') {
      cam.commanded = 'paused';
      this.clearView(cam);
      this.event(out, receiveTimeMs, 'pause', cam, 'camera reports it is paused', []);
    }
    return out;
  }

  // ------------------------------------------------------------------ detections

  onDetections(cameraId: string, msg: Detections, receiveTimeMs: number): StepResult {
    const cam = this.camera(cameraId);
    const out = emptyResult();
    this.touch(cam, receiveTimeMs, out);
    const slot = this.slots.get(cam.slotId);
    const s = this.settingsValue;
    if (!cam.fullClockSamples) cam.clock.addOneWay(msg.captureTimeMs + msg.processingMs, receiveTimeMs);
    // The frame shows the world `lag` before the time it reports: fusion, the filter and the published poses use the
    // corrected time.
    const reportedMs = cam.clock.toHubTime(msg.captureTimeMs);
    const applied = this.appliedLag(cam, this.lag.lags());
    const lagMs = applied?.apply ? applied.lag.ms : 0;
    const captureMs = reportedMs - lagMs;
    this.lagInUse.set(cameraId, lagMs);

    // World measurements.
    const dets: Det[] = [];
    for (const t of msg.targets) {
      let z: Vec3 | null = null;
      let r: Vec3 = [0, 0, 0];
      if (slot) {
        const std = t.stdM ?? [s.tracking.defaultStdM, s.tracking.defaultStdM, s.tracking.defaultStdM];
        const varCam: Vec3 = [Math.max(std[0] ** 2, 1e-10), Math.max(std[1] ** 2, 1e-10), Math.max(std[2] ** 2, 1e-10)];
        if (t.positionCam) z = transformPoint(slot.worldFromCamera, t.positionCam as Vec3);
        else if (cam.model) z = this.floorPoint(slot, cam.model, t.u, t.v);
        r = rotateVariance(slot.worldFromCamera.R, varCam);
      }
      const det: Det = { z, r, id: t.id, conf: t.idConfidence ?? 1, u: t.u, v: t.v };
      if (t.id !== undefined && t.yaw !== undefined && slot) det.yawWorld = worldYaw(slot.worldFromCamera.R, t.yaw, t.normalCam);
      dets.push(det);
    }

    // Association: greedy nearest neighbour inside the gate, marker IDs weighed in; then by ID beyond it.
    const merges = this.associate(dets, captureMs, slot, cameraId, reportedMs);
    for (const [plain, coded] of merges) {
      if (plain.confirmed)
        this.event(out, receiveTimeMs, 'renamed', cam, `${plain.id} merged into ${coded.id}: one marker, seen by ${cam.slotId} without its ID and by ${coded.lastSlotId} with it`, [plain.id, coded.id]);
      this.forgetTrack(plain);
      this.trackList = this.trackList.filter((x) => x !== plain);
    }

    // Fusion + filter, births, recoveries.
    const q = s.fusion.accelNoiseMps2 ** 2;
    for (const d of dets) {
      if (!d.z || !slot || d.duplicate) continue;
      let track = d.track;
      const m: Measurement = { cameraId, slotId: cam.slotId, z: d.z, r: d.r, timeMs: captureMs };
      if (!track) {
        track = {
          id: `tentative${this.nextTentative++}`, confirmed: false, hits: 0, vote: new IdVote(), yawTimeMs: -Infinity, base: undefined,
          state: initState(captureMs, d.z, d.r), group: { timeMs: captureMs, meas: [] }, lastReceiveMs: receiveTimeMs,
          lastCameraId: cameraId, lastSlotId: '', lost: false, lostAtMs: 0, ring: 0,
        };
        this.trackList.push(track);
      }
      if (track.lost) {
        // Restart the filter where the target reappeared.
        track.base = undefined;
        track.group = { timeMs: captureMs, meas: [] };
      }
      if (d.id !== undefined && d.id === track.markerId && d.yawWorld !== undefined) m.yaw = d.yawWorld;
      if (!this.addMeasurement(track, m, q)) continue;
      this.recordView(track, cameraId, { timeMs: reportedMs, z: d.z });
      track.hits++;
      track.lastReceiveMs = receiveTimeMs;
      track.lastCameraId = cameraId;
      this.moveTrack(track, cam.slotId);
      d.track = track;
      if (d.id !== undefined) {
        track.vote.add(d.id, d.conf ?? 1, captureMs, s.tracking);
        const voted = track.vote.decide(s.tracking, (id) => {
          const holder = this.tracksByMarker.get(id);
          return !!holder && holder !== track && !holder.lost;
        });
        if (voted !== track.markerId && voted !== undefined) {
          const before = track.id, wasConfirmed = track.confirmed;
          this.setMarker(track, voted);
          if (wasConfirmed && track.id !== before) this.event(out, receiveTimeMs, 'renamed', cam, `${before} reads marker ID ${voted}: published as ${track.id} from now on`, [before, track.id]);
          if (d.yawWorld !== undefined) m.yaw = d.yawWorld;
        }
      }
      const waitForId = track.markerId === undefined && track.vote.reads > 0 && track.hits < s.tracking.confirmHits + s.tracking.idWaitHits;
      if (!track.confirmed && track.hits >= s.tracking.confirmHits && !waitForId) {
        track.confirmed = true;
        track.id = track.markerId !== undefined ? `m${track.markerId}` : `t${this.nextTrackNumber++}`;
      }
      if (track.lost) {
        track.lost = false;
        track.ring = 0;
        this.event(out, receiveTimeMs, 'recovered', cam, `${track.id} found again by ${cam.slotId}`, [track.id]);
      }
      if (track.confirmed) {
        // a late camera's pose is published at the time its frame shows the world (capture − lag), never extrapolated
        // to the time the frame reports: a prediction over 100+ ms misses every start, stop and end of acceleration
        const st = track.state;
        const pose: Pose = {
          targetId: track.id,
          position: [st.position[0], st.position[1], st.position[2]],
          velocity: [st.velocity[0], st.velocity[1], st.velocity[2]],
          covariance: positionCovariance(st),
          cameras: track.group.meas.length === 1 ? [track.group.meas[0].slotId] : [...new Set(track.group.meas.map((x) => x.slotId))],
          latencyMs: Math.max(0, receiveTimeMs - st.timeMs),
          timeMs: st.timeMs,
        };
        if (track.markerId !== undefined) {
          pose.markerId = track.markerId;
          pose.idConfidence = track.vote.share(track.markerId);
          let sx = 0, sy = 0;
          for (const x of track.group.meas) if (x.yaw !== undefined) { sx += Math.cos(x.yaw); sy += Math.sin(x.yaw); }
          if (sx !== 0 || sy !== 0) { track.yaw = Math.atan2(sy, sx); track.yawTimeMs = track.group.timeMs; }
          if (track.yaw !== undefined && st.timeMs - track.yawTimeMs <= YAW_HOLD_MS) pose.yaw = track.yaw;
        }
        out.poses.push(pose);
      }
    }

    // Tracks seen side by side in this frame are distinct markers (a later merge of the two is ruled out).
    const gate = s.fusion.matchRadiusM;
    for (let i = 0; i < dets.length; i++) {
      const a = dets[i].track;
      if (!a || a.pixelOnly || !dets[i].z) continue;
      for (let j = i + 1; j < dets.length; j++) {
        const b = dets[j].track;
        if (!b || b === a || b.pixelOnly || !dets[j].z) continue;
        const pa = a.state.position, pb = b.state.position;
        if (Math.hypot(pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]) > 2 * gate) continue;
        (a.apart ??= new WeakSet()).add(b);
        (b.apart ??= new WeakSet()).add(a);
      }
    }

    // Hand-off for this camera.
    if (slot) this.handoff(cam, slot, msg, dets, receiveTimeMs, out);
    return out;
  }

  /** Timeouts: offline cameras, lost targets (recovery rings), dropped tracks. Call every ~50–100 ms. */
  tick(nowMs: number): StepResult {
    const out = emptyResult();
    const s = this.settingsValue;
    for (const cam of this.cameras.values())
      if (cam.online && cam.lastMessageMs !== null && nowMs - cam.lastMessageMs > s.tracking.offlineTimeoutMs) {
        cam.online = false;
        const seen = this.seenTracks(cam);
        this.clearView(cam);
        this.event(out, nowMs, 'leave', cam, `offline: no message for ${Math.round(nowMs - cam.lastMessageMs)} ms`, seen);
        this.coverFor(cam, seen, nowMs, out, 'went offline');
      }
    const keep: Track[] = [];
    for (const t of this.trackList) {
      const age = nowMs - t.lastReceiveMs;
      if (!t.confirmed) {
        if (age <= s.tracking.tentativeTimeoutMs) keep.push(t);
        else this.forgetTrack(t);
        continue;
      }
      if (age > s.fusion.dropTrackAfterMs) {
        this.eventRaw(out, nowMs, 'lost', t.lastCameraId, t.lastSlotId, `${t.id} dropped: unseen for ${Math.round(age)} ms`, [t.id]);
        this.forgetTrack(t);
        continue;
      }
      keep.push(t);
      if (!t.lost && age > s.handoff.lostTimeoutMs) {
        t.lost = true;
        t.lostAtMs = nowMs;
        t.ring = 0;
        this.eventRaw(out, nowMs, 'lost', t.lastCameraId, t.lastSlotId, `${t.id} unseen by every camera for ${Math.round(age)} ms`, [t.id]);
      }
      if (t.lost) {
        const ring = 1 + (s.handoff.recoverWidenMs > 0 ? Math.floor((nowMs - t.lostAtMs) / s.handoff.recoverWidenMs) : 1000);
        if (ring > t.ring) {
          for (let k = t.ring + 1; k <= ring && k <= 64; k++) this.resumeRing(t, k, nowMs, out);
          t.ring = ring;
        }
      }
    }
    this.trackList = keep;
    return out;
  }

  // ------------------------------------------------------------------ state

  cameraStates(): CameraStatus[] {
    const out: CameraStatus[] = [];
    const lags = this.lag.lags();
    for (const cam of this.cameras.values()) {
      const st = cam.status;
      const targetIds = [...cam.inView.keys()].filter((t) => t.confirmed).map((t) => t.id);
      out.push({
        deviceId: cam.cameraId,
        slot: this.slots.has(cam.slotId) ? cam.slotId : null,
        state: !cam.online ? 'offline' : cam.commanded === 'paused' ? 'paused' : cam.inView.size ? 'active' : 'searching',
        commanded: cam.commanded,
        reportedState: cam.reportedState,
        connected: cam.online,
        fps: st?.fps, msPerFrame: st?.msPerFrame, battery: st?.battery, resolution: st?.resolution,
        worldFromCamera: this.slots.get(cam.slotId)?.worldFromCamera ?? null,
        targetsInView: cam.inView.size,
        targetIds,
        misses: cam.misses,
        lastSeenMs: cam.lastMessageMs,
        clockOffsetMs: cam.clock.offsetMs,
        ...((a) => (a ? { lag: a.lag, lagSource: a.source, lagApplied: a.apply } : { lag: null }))(this.appliedLag(cam, lags)),
      });
    }
    return out;
  }

  tracks(): TrackInfo[] {
    return this.trackList.map((t) => ({
      targetId: t.id, markerId: t.markerId, confirmed: t.confirmed, lost: t.lost, hits: t.hits, timeMs: t.state.timeMs,
      position: [...t.state.position] as Vec3, velocity: [...t.state.velocity] as Vec3, covariance: positionCovariance(t.state),
      lastCamera: t.lastSlotId, lastSeenMs: t.lastReceiveMs,
    }));
  }

  /** Number of cameras that are online and running. */
  activeCount(): number {
    let n = 0;
    for (const c of this.cameras.values()) if (c.online && c.commanded === 'active') n++;
    return n;
  }

  // ------------------------------------------------------------------ internals

  private camera(cameraId: string): Camera {
    const cam = this.cameras.get(cameraId);
    if (!cam) throw new CoordinatorError('unknownCamera', `camera ${cameraId} was not added (call addCamera first)`);
    return cam;
  }

  private checkedSettings(base: CoordinatorSettings, patch: CoordinatorSettingsPatch | undefined): CoordinatorSettings {
    try {
      return mergeSettings(base, patch);
    } catch (e) {
      throw new CoordinatorError('badSettings', (e as Error).message);
    }
  }

  private checkedGrid(grid: GridConfig): GridConfig {
    try {
      validateGrid(grid);
    } catch (e) {
      throw new CoordinatorError('badGrid', (e as Error).message);
    }
    return structuredClone(grid);
  }

  private touch(cam: Camera, timeMs: number, out: StepResult): void {
    cam.lastMessageMs = timeMs;
    if (!cam.online) {
      cam.online = true;
      this.event(out, timeMs, 'join', cam, 'back online', []);
    }
  }

  private event(out: StepResult, timeMs: number, kind: HandoffEventKind, cam: Camera, reason: string, targets: string[]): void {
    this.eventRaw(out, timeMs, kind, cam.cameraId, cam.slotId, reason, targets);
  }

  private eventRaw(out: StepResult, timeMs: number, kind: HandoffEventKind, cameraId: string, slotId: string, reason: string, targets: string[]): void {
    out.events.push({ timeMs, kind, cameraId, slot: this.slots.has(slotId) ? slotId : null, reason, targets });
  }

  private command(out: StepResult, timeMs: number, cam: Camera, type: 'pause' | 'resume', reason: string, targets: string[]): void {
    cam.commanded = type === 'pause' ? 'paused' : 'active';
    cam.lastCommandMs = timeMs;
    cam.misses = 0;
    if (type === 'pause') this.clearView(cam);
    out.commands.push({ cameraId: cam.cameraId, message: { type, reason } });
    this.event(out, timeMs, type, cam, reason, targets);
  }

  /** Confirmed targets in the camera's last frame. */
  private seenTracks(cam: Camera): string[] {
    const ids: string[] = [];
    for (const t of cam.inView.keys()) if (t.confirmed) ids.push(t.id);
    return ids;
  }

  /** A camera that had targets in view left: its neighbours take over at once (recovery would, but only after lostTimeoutMs). */
  private coverFor(cam: Camera, targets: string[], nowMs: number, out: StepResult, why: string): void {
    if (!targets.length) return;
    const slot = this.slots.get(cam.slotId);
    if (!slot) return;
    const nh = this.settingsValue.handoff.neighbourhood;
    for (const other of this.cameras.values()) {
      const os = this.slots.get(other.slotId);
      if (other === cam || !os || !other.online || other.commanded === 'active' || ringDistance(slot, os, nh) !== 1) continue;
      this.command(out, nowMs, other, 'resume', `${cam.slotId} ${why} with ${targets.join(', ')} in view`, targets);
    }
  }

  private clearView(cam: Camera): void {
    cam.inView.clear();
    this.pixelTargets -= cam.pixelInView;
    cam.pixelInView = 0;
  }

  private forgetTrack(t: Track): void {
    for (const cam of this.cameras.values()) cam.inView.delete(t);
    this.tracksBySlot.get(t.lastSlotId)?.delete(t);
    if (t.markerId !== undefined && this.tracksByMarker.get(t.markerId) === t) this.tracksByMarker.delete(t.markerId);
  }

  private moveTrack(t: Track, slotId: string): void {
    if (t.lastSlotId === slotId) return;
    this.tracksBySlot.get(t.lastSlotId)?.delete(t);
    t.lastSlotId = slotId;
    let set = this.tracksBySlot.get(slotId);
    if (!set) this.tracksBySlot.set(slotId, (set = new Set()));
    set.add(t);
  }

  /** Ray through pixel (u, v) (no distortion correction) to the floor z = 0 of the world. */
  private floorPoint(slot: Slot, model: CameraModel, u: number, v: number): Vec3 | null {
    const dir: Vec3 = [(u - model.cx) / model.fx, (v - model.cy) / model.fy, 1];
    const R = slot.worldFromCamera.R, t = slot.worldFromCamera.t;
    const dz = R[6] * dir[0] + R[7] * dir[1] + R[8] * dir[2];
    if (Math.abs(dz) < 1e-9) return null;
    const k = -t[2] / dz;
    if (k <= 0) return null;
    return transformPoint(slot.worldFromCamera, [dir[0] * k, dir[1] * k, k]);
  }

  /** The marker ID a track stands for in association: its voted one, else its leading read (undefined: none). */
  private trackMarker(t: Track): number | undefined {
    return t.markerId ?? t.vote.leader()?.id;
  }

  /** Gives a track its (new) marker ID; a lost track that held that ID is merged away (this one is the marker now). */
  private setMarker(track: Track, id: number): void {
    const holder = this.tracksByMarker.get(id);
    if (holder && holder !== track) {
      this.forgetTrack(holder);
      this.trackList = this.trackList.filter((x) => x !== holder);
      if (holder.confirmed) track.confirmed = true; // the marker's published name carries on
    }
    if (track.markerId !== undefined && this.tracksByMarker.get(track.markerId) === track) this.tracksByMarker.delete(track.markerId);
    track.markerId = id;
    this.tracksByMarker.set(id, track);
    if (track.confirmed) track.id = `m${id}`;
  }

  /** A track without a marker ID and without a single ID read. */
  private isPlain(t: Track): boolean {
    return t.markerId === undefined && t.vote.reads === 0;
  }

  /**
   * Sets det.track (undefined: a new track) for each detection of one camera frame. Returns [plain, coded] pairs:
   * plain tracks found to be a duplicate of a coded track (merge them away).
   */
  private associate(dets: Det[], captureMs: number, slot: Slot | undefined, cameraId: string, reportedMs = captureMs): [Track, Track][] {
    const merges: [Track, Track][] = [];
    if (!dets.length) return merges;
    const gate = this.settingsValue.fusion.matchRadiusM;
    const gate2 = gate * gate;
    const used = new Set<Track>();
    // cost = (d / gate)² in [0, 1], ∓ ID_WEIGHT·confidence when the read ID matches / contradicts the track's: the ID
    // decides between tracks that are nearly equally close (crossing robots), geometry decides otherwise (so a
    // misread still updates its own track).
    const pairs: { d: number; det: number; track: Track }[] = [];
    for (let i = 0; i < dets.length; i++) {
      const det = dets[i];
      if (!det.z) continue; // followed in pixels by handoff()
      const z = det.z;
      const consider = (t: Track) => {
        // near the track's estimate, or near where this camera's own recent views of it lead (cameras that disagree by
        // a few centimetres, from timing or placement, shake the shared estimate; each camera's own views stay smooth)
        // a track last updated long before this frame (a late camera's, its time corrected) has spread since: the gate
        // grows with the filter's predicted position variance (3 σ, at most to twice the gate)
        const dPred = this.predictedD2(t, captureMs, z) / (gate2 + this.predictedSpread(t, captureMs));
        const d2 = gate2 * Math.min(dPred, this.ownViewD2(t, cameraId, reportedMs, z) / gate2);
        if (d2 > gate2) return;
        const tm = det.id === undefined ? undefined : this.trackMarker(t);
        // a lost track is taken up only by a read of its own marker ID (or, when it has none, by an unread detection)
        if (t.lost && det.id !== undefined && tm !== det.id) return;
        const w = ID_WEIGHT * Math.min(1, Math.max(0, det.conf ?? 1));
        // live tracks first: a lost one only gets a detection no live track in the gate wants (+1 sorts it after them),
        // unless the detection reads the lost track's own marker ID (the marker is back: it is not taken by a plain track)
        const behind = t.lost && !(det.id !== undefined && tm === det.id) ? 1 : 0;
        pairs.push({ d: d2 / gate2 + (tm === undefined ? 0 : tm === det.id ? -w : w) + behind, det: i, track: t });
      };
      this.forNearbyTracks(slot, consider);
    }
    pairs.sort((a, b) => a.d - b.d);
    for (const p of pairs) {
      const det = dets[p.det];
      if (det.track || used.has(p.track)) continue;
      det.track = p.track;
      used.add(p.track);
    }
    // One coded marker in two cameras' overlap, one camera without its ID read: placement error can put the unread
    // view nearer a plain track of its own (born from earlier unread views) than the coded track the other camera
    // feeds. Within the gate of a coded track that another camera sees now, and that this camera has not seen beside
    // that plain track, the unread view joins the coded track and the plain track, a duplicate, is merged into it.
    for (const det of dets) {
      const plain = det.track;
      if (det.id !== undefined || !det.z || !plain || plain.lost || !this.isPlain(plain)) continue;
      const z = det.z;
      let best: Track | undefined;
      let bestD2 = gate2;
      this.forNearbyTracks(slot, (t) => {
        if (t === plain || t.lost || used.has(t) || this.trackMarker(t) === undefined || plain.apart?.has(t)) return;
        const g = t.group;
        if (!g.meas.length || Math.abs(g.timeMs - captureMs) > SHADOW_WINDOW_MS || g.meas.some((m) => m.cameraId === cameraId)) return;
        const d2 = this.predictedD2(t, captureMs, z);
        if (d2 <= bestD2) { bestD2 = d2; best = t; }
      });
      if (best) {
        det.track = best;
        used.add(best);
        merges.push([plain, best]);
      }
    }
    // By ID beyond the gate: the track of that marker, when it was lost or is within a few gates (a jump at hand-off).
    for (const det of dets) {
      if (det.track || !det.z || det.id === undefined) continue;
      const t = this.tracksByMarker.get(det.id);
      if (!t || used.has(t)) continue;
      const d = Math.hypot(t.state.position[0] - det.z[0], t.state.position[1] - det.z[1], t.state.position[2] - det.z[2]);
      if (t.lost || d < 5 * gate) { det.track = t; used.add(t); }
    }
    // Recovery: a detection nothing explains goes to the nearest lost track of the same kind (the target reappeared
    // elsewhere): an ID read to a track of that marker, an unread detection to an unmarked track. A read ID never
    // recovers an unmarked track: that track would be published under its plain t<n> name at the coded marker's spot
    // (and renamed there a frame later), a second track for one marker; the read starts its own track, which waits
    // for its ID and is published as m<id>.
    for (const det of dets) {
      if (det.track || !det.z) continue;
      let best: Track | undefined;
      let bestD = Infinity;
      for (const t of this.trackList) {
        if (!t.lost || used.has(t)) continue;
        if (this.trackMarker(t) !== det.id) continue;
        const d = Math.hypot(t.state.position[0] - det.z[0], t.state.position[1] - det.z[1], t.state.position[2] - det.z[2]);
        if (d < bestD) { bestD = d; best = t; }
      }
      if (best) { det.track = best; used.add(best); }
    }
    return merges;
  }

  /** Squared distance from where this camera's last views of the track lead at `timeMs` to z, m² (Infinity without recent views). */
  private ownViewD2(t: Track, cameraId: string, timeMs: number, z: Vec3): number {
    const list = t.views?.get(cameraId);
    const last = list?.at(-1);
    if (!list || !last || timeMs - last.timeMs > OWN_VIEW_MS || timeMs < last.timeMs) return Infinity;
    let vx = 0, vy = 0;
    const before = list.length > 1 ? list[list.length - 2] : undefined;
    if (before && last.timeMs - before.timeMs > 0 && last.timeMs - before.timeMs <= OWN_VIEW_MS) {
      vx = (last.z[0] - before.z[0]) / (last.timeMs - before.timeMs);
      vy = (last.z[1] - before.z[1]) / (last.timeMs - before.timeMs);
    }
    const dt = timeMs - last.timeMs;
    const px = last.z[0] + vx * dt - z[0], py = last.z[1] + vy * dt - z[1], pz = last.z[2] - z[2];
    return px * px + py * py + pz * pz;
  }

  /** Growth of a track's 3-σ floor position spread, squared, from its estimate to `timeMs` (capped at 3 gates²), m². */
  private predictedSpread(t: Track, timeMs: number): number {
    const dt = (timeMs - t.state.timeMs) / 1000;
    if (!(dt > 0.05)) return 0;
    const q = this.settingsValue.fusion.accelNoiseMps2 ** 2;
    let grow = 0;
    for (let k = 0; k < 2; k++) { const [, b, c] = t.state.cov[k]; grow += 2 * dt * b + dt * dt * c + (q * dt ** 3) / 3; }
    return Math.min(9 * grow, 3 * this.settingsValue.fusion.matchRadiusM ** 2);
  }

  /** Squared distance from a track's position predicted to `timeMs` to the point z, m². */
  private predictedD2(t: Track, timeMs: number, z: Vec3): number {
    const st = t.state;
    // a late frame (another camera's later one came first) is compared with the estimate moved back to its time
    const dt = Math.max(-MAX_LATE_MS / 1000, (timeMs - st.timeMs) / 1000);
    const px = st.position[0] + st.velocity[0] * dt - z[0];
    const py = st.position[1] + st.velocity[1] * dt - z[1];
    const pz = st.position[2] + st.velocity[2] * dt - z[2];
    return px * px + py * py + pz * pz;
  }

  /** Calls f for each track last seen by the slot or the 8 around it (every track when there is no slot). */
  private forNearbyTracks(slot: Slot | undefined, f: (t: Track) => void): void {
    if (!slot) for (const t of this.trackList) f(t);
    else for (const id of slot.around) {
      const set = this.tracksBySlot.get(id);
      if (set) for (const t of set) f(t);
    }
  }

  /** Adds a measurement to the track's current moment (fusing simultaneous cameras by inverse variance) and refilters. */
  private addMeasurement(track: Track, m: Measurement, q: number): boolean {
    const win = this.settingsValue.fusion.simultaneityMs;
    let g = track.group;
    if (g.meas.length > 0 && m.timeMs < g.timeMs - win) {
      // A late frame: older than the current estimate (another camera's later frame came first, or this camera's
      // frames show the world later than the others'). It joins the current moment, moved forward along the velocity
      // (fusion below) with the variance that adds; a newer frame of the same camera replaces its older one.
      const lateS = (g.timeMs - m.timeMs) / 1000;
      if (lateS * 1000 > MAX_LATE_MS) return false;
      const own = g.meas.findIndex((x) => x.cameraId === m.cameraId);
      if (own >= 0) {
        if (g.meas[own].timeMs >= m.timeMs) return false;
        g.meas.splice(own, 1);
      }
      const cov = (track.base ?? track.state).cov;
      m = { ...m, r: [0, 1, 2].map((k) => m.r[k] + cov[k][2] * lateS * lateS + (q * lateS ** 3) / 3) as Vec3 };
    } else {
      const sameMoment = g.meas.length > 0 && Math.abs(m.timeMs - g.timeMs) <= win && !g.meas.some((x) => x.cameraId === m.cameraId);
      if (!sameMoment) {
        if (g.meas.length) track.base = track.state;
        g = track.group = { timeMs: m.timeMs, meas: [] };
      }
    }
    g.meas.push(m);
    const vel = track.base ? track.base.velocity : [0, 0, 0];
    let z = m.z, r = m.r;
    if (g.meas.length > 1) {
      const means: Vec3[] = g.meas.map((x) => {
        const dt = (x.timeMs - g.timeMs) / 1000;
        return [x.z[0] - vel[0] * dt, x.z[1] - vel[1] * dt, x.z[2] - vel[2] * dt];
      });
      const f = fuseGaussian(means, g.meas.map((x) => x.r));
      z = f.mean;
      r = f.variance;
    }
    track.state = track.base ? update(predict(track.base, g.timeMs, q), z, r) : initState(g.timeMs, z, r);
    return true;
  }

  /** Keeps this camera's new view of the track (and forgets views older than VIEW_HISTORY_MS). */
  private recordView(track: Track, cameraId: string, view: LagView): void {
    if (track.pixelOnly) return;
    const views = (track.views ??= new Map());
    let mine = views.get(cameraId);
    if (!mine) views.set(cameraId, (mine = []));
    const prev = mine.at(-1);
    if (prev && view.timeMs <= prev.timeMs) return;
    mine.push(view);
    this.lag.observe(views, cameraId, prev);
    // older than VIEW_HISTORY_MS in world time (each camera's lag taken off: a late camera's views are stamped later)
    const nowWorld = view.timeMs - (this.lagInUse.get(cameraId) ?? 0);
    for (const [id, list] of views) {
      const lag = this.lagInUse.get(id) ?? 0;
      while (list.length && list[0].timeMs - lag < nowWorld - VIEW_HISTORY_MS) list.shift();
      if (!list.length) views.delete(id);
    }
  }

  private handoff(cam: Camera, slot: Slot, msg: Detections, dets: Det[], nowMs: number, out: StepResult): void {
    const h = this.settingsValue.handoff;
    const keepLen = h.approachFrames + 1;
    cam.misses = msg.targets.length ? 0 : cam.misses + 1;
    if (cam.commanded === 'paused') {
      this.clearView(cam);
      return;
    }
    // Targets without a world position: follow them in pixels so hand-off works for uncalibrated cameras too.
    let pixelCount = 0;
    const gatePx = PIXEL_MATCH_FRACTION * msg.frameWidth;
    const taken = new Set<Track>();
    for (const d of dets) {
      if (d.track || d.duplicate) continue;
      let best: Track | undefined;
      let bestD = gatePx;
      for (const [t, iv] of cam.inView) {
        if (!t.pixelOnly || taken.has(t)) continue;
        const dd = Math.hypot(iv.history.left[iv.history.left.length - 1] - d.u, iv.history.top[iv.history.top.length - 1] - d.v);
        if (dd < bestD) { bestD = dd; best = t; }
      }
      d.track = best ?? pixelTrack(`${cam.slotId}_px${this.nextPixelTrack++}`);
      taken.add(d.track);
      pixelCount++;
    }
    this.pixelTargets += pixelCount - cam.pixelInView;
    cam.pixelInView = pixelCount;
    const next = new Map<Track, InView>();
    for (const d of dets) {
      if (!d.track || next.has(d.track)) continue;
      const iv = cam.inView.get(d.track) ?? { history: { left: [], right: [], top: [], bottom: [] }, frameWidth: 0, frameHeight: 0 };
      iv.frameWidth = msg.frameWidth;
      iv.frameHeight = msg.frameHeight;
      pushLimited(iv.history.left, d.u, keepLen);
      pushLimited(iv.history.right, msg.frameWidth - 1 - d.u, keepLen);
      pushLimited(iv.history.top, d.v, keepLen);
      pushLimited(iv.history.bottom, msg.frameHeight - 1 - d.v, keepLen);
      next.set(d.track, iv);
    }
    cam.inView = next;

    // Resume neighbours a target approaches.
    for (const [track, iv] of next) {
      const label = track.confirmed ? track.id : track.pixelOnly ? 'a target (pixels only)' : 'a new target';
      const about = track.pixelOnly ? [] : [track.id];
      for (const e of EDGES) {
        const nb = slot.edgeNeighbours[e];
        if (!nb || !isNear(iv, e, h.edgeThreshold) || !isApproaching(iv, e, h.approachFrames)) continue;
        const hs = iv.history[e];
        this.resumeSlot(nb, nowMs, out, `${label} approaching the ${e} edge of ${slot.slotId} (${hs[hs.length - 1].toFixed(1)} px < ${edgeLimitPx(iv, e, h.edgeThreshold).toFixed(1)} px)`, about);
      }
      if (h.neighbourhood === 8)
        for (const c of slot.corners) {
          if (isNear(iv, c.vertical, h.edgeThreshold) && isNear(iv, c.horizontal, h.edgeThreshold) &&
            (isApproaching(iv, c.vertical, h.approachFrames) || isApproaching(iv, c.horizontal, h.approachFrames)))
            this.resumeSlot(c.slotId, nowMs, out, `${label} approaching the ${c.vertical}-${c.horizontal} corner of ${slot.slotId}`, about);
        }
    }

    // Pause this camera after enough empty frames.
    if (cam.misses < h.pauseAfterMisses) return;
    let confirmed = 0;
    for (const t of this.trackList) if (t.confirmed) confirmed++;
    if ((confirmed === 0 && this.pixelTargets === 0) || confirmed < this.settingsValue.tracking.expectedTargets) return; // start-up search
    if (this.activeCount() - 1 < h.minActiveCameras) return; // never pause the last active camera(s)
    if (this.isWanted(slot)) return;
    for (const t of this.trackList) if (t.lost && t.confirmed && this.inRecoveryRange(t, slot)) return;
    this.command(out, nowMs, cam, 'pause', `no target for ${cam.misses} frames`, []);
  }

  private resumeSlot(slotId: string, nowMs: number, out: StepResult, reason: string, targets: string[]): void {
    const cam = this.cameraBySlot.get(slotId);
    if (!cam || !cam.online || cam.commanded === 'active') return;
    this.command(out, nowMs, cam, 'resume', reason, targets);
  }

  /** A neighbour currently sees a target within the edge threshold of the edge it shares with `slot`. */
  private isWanted(slot: Slot): boolean {
    const h = this.settingsValue.handoff;
    const sees = (nbSlot: string, e1: Edge, e2: Edge | null) => {
      const nb = this.cameraBySlot.get(nbSlot);
      if (!nb || !nb.online || nb.commanded !== 'active') return false;
      for (const iv of nb.inView.values())
        if (isNear(iv, e1, h.edgeThreshold) && (e2 === null || isNear(iv, e2, h.edgeThreshold))) return true;
      return false;
    };
    for (const e of EDGES) {
      const nb = slot.edgeNeighbours[e];
      if (nb && sees(nb, OPPOSITE[e], null)) return true;
    }
    if (h.neighbourhood === 8)
      for (const c of slot.corners) if (sees(c.slotId, OPPOSITE[c.vertical], OPPOSITE[c.horizontal])) return true;
    return false;
  }

  private inRecoveryRange(t: Track, slot: Slot): boolean {
    const last = this.slots.get(t.lastSlotId);
    if (!last) return true;
    return ringDistance(last, slot, this.settingsValue.handoff.neighbourhood) <= t.ring;
  }

  private resumeRing(t: Track, ring: number, nowMs: number, out: StepResult): void {
    const last = this.slots.get(t.lastSlotId);
    const nh = this.settingsValue.handoff.neighbourhood;
    for (const cam of this.cameras.values()) {
      const slot = this.slots.get(cam.slotId);
      if (!slot || !cam.online || cam.commanded === 'active') continue;
      const d = last ? ringDistance(last, slot, nh) : 0;
      if (last && d > ring) continue;
      const why = ring === 1 ? `recovering ${t.id}: neighbour of ${t.lastSlotId}, where it was last seen` : `recovering ${t.id}: widening to ring ${ring} around ${t.lastSlotId}`;
      this.command(out, nowMs, cam, 'resume', why, [t.id]);
    }
  }
}
