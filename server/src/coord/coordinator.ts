// The hub's coordination logic as a pipeline of stages: each camera frame is measured (measure.ts), associated with
// the tracks (association.ts), fused and filtered (track.ts), shown to the registration stage (FrameStage), and drives
// the hand-off (handoff.ts); the camera table (cameras.ts) keeps the cameras, their commands and events.
// Pure: no sockets, no timers; the caller passes receive times and calls tick() periodically. Cameras are named by slot.
import type { CameraModel, Detections, GridConfig, Status, WorldFrame } from '@roundel/protocol';
import { composePose, invertPose, type Pose3 } from '@roundel/geometry';
import type { ClockSample, ClockSync } from './clock-sync.ts';
import { associate, markApart, mergeDuplicates } from './association.ts';
import * as cameras from './cameras.ts';
import { buildSlots, pose2To3, validateGrid } from './grid.ts';
import { coverFor, handoff, resumeRing } from './handoff.ts';
import { type CameraLag, LagEstimator } from './lag.ts';
import { frameTimes, measure } from './measure.ts';
import { type CoordinatorSettings, type CoordinatorSettingsPatch, DEFAULT_COORDINATOR_SETTINGS, mergeSettings } from './settings.ts';
import { forgetTrack, moveCameraViews, releaseWaiting, trackInfos, updateTracks } from './track.ts';
import {
  type CameraStatus,
  type CoordCore,
  CoordinatorError,
  type CoordinatorOptions,
  emptyResult,
  type FrameStage,
  type StepResult,
  type Track,
  type TrackInfo,
} from './types.ts';

export { toHandoffEvent } from './cameras.ts';
export {
  type CameraCommand,
  type CameraStatus,
  type CoordCameraState,
  type CoordEvent,
  CoordinatorError,
  type CoordinatorOptions,
  type FrameStage,
  type StepResult,
  type TrackInfo,
} from './types.ts';

function checkedSettings(base: CoordinatorSettings, patch: CoordinatorSettingsPatch | undefined): CoordinatorSettings {
  try {
    return mergeSettings(base, patch);
  } catch (e) {
    throw new CoordinatorError('badSettings', (e as Error).message);
  }
}

function checkedGrid(grid: GridConfig): GridConfig {
  try {
    validateGrid(grid);
  } catch (e) {
    throw new CoordinatorError('badGrid', (e as Error).message);
  }
  return structuredClone(grid);
}

export class Coordinator {
  private readonly core: CoordCore;
  /** Sees every frame with its hub capture time (automatic registration); null: none. */
  private frameStage: FrameStage | null = null;

  constructor(options: CoordinatorOptions) {
    if (!options || typeof options !== 'object') throw new Error('Coordinator options must be { grid, settings?, now? }');
    const settingsValue = checkedSettings(DEFAULT_COORDINATOR_SETTINGS, options.settings);
    const gridValue = checkedGrid(options.grid);
    this.core = {
      settingsValue,
      gridValue,
      worldFromGrid: undefined,
      worldFrameValue: undefined,
      registered: new Map(),
      slots: buildSlots(gridValue),
      cameras: new Map(),
      trackList: [],
      tracksBySlot: new Map(),
      tracksByMarker: new Map(),
      nextTrackNumber: 1,
      nextTentative: 1,
      nextPixelTrack: 1,
      pixelTargets: 0,
      holdAll: false,
      now: options.now ?? Date.now,
      lag: new LagEstimator(),
      lagInUse: new Map(),
    };
  }

  // ------------------------------------------------------------------ configuration

  get settings(): CoordinatorSettings {
    return mergeSettings(this.core.settingsValue, undefined);
  }
  get grid(): GridConfig {
    return this.core.gridValue;
  }

  /** Change any subset of settings; throws CoordinatorError('badSettings') naming the bad value (nothing changes then). */
  setSettings(patch: CoordinatorSettingsPatch): CoordinatorSettings {
    this.core.settingsValue = checkedSettings(this.core.settingsValue, patch);
    return this.settings;
  }

  /** Replace the grid; cameras keep their slot ids (a camera whose slot is gone stays connected but unplaced). */
  setGrid(grid: GridConfig): void {
    const g = checkedGrid(grid);
    this.core.slots = buildSlots(g, this.core.worldFromGrid, this.core.registered);
    this.core.gridValue = g;
    this.core.lag.reset(); // camera placements changed: the overlaps' offsets did too
  }

  /** World frame: `transform` maps the origin camera's floor frame into the world (identity when absent). */
  setWorldFrame(worldFrame: WorldFrame): void {
    if (!worldFrame || typeof worldFrame !== 'object') throw new CoordinatorError('badWorldFrame', 'worldFrame must be an object');
    const t = worldFrame.transform;
    if (t && ![t.theta, t.tx, t.ty].every(Number.isFinite))
      throw new CoordinatorError('badWorldFrame', 'worldFrame.transform must have finite theta, tx, ty');
    this.core.worldFromGrid = t ? pose2To3(t) : undefined;
    this.core.worldFrameValue = worldFrame;
    this.core.slots = buildSlots(this.core.gridValue, this.core.worldFromGrid, this.core.registered);
  }

  get worldFrame(): WorldFrame | undefined {
    return this.core.worldFrameValue;
  }

  /** Registered pose `world ← camera` of a slot (4 markers in view or automatic registration); null returns it to the grid layout. */
  setSlotPose(slotId: string, worldFromCamera: Pose3 | null): void {
    const core = this.core;
    if (!core.slots.has(slotId))
      throw new CoordinatorError('unknownSlot', `slot ${slotId} is not in the ${core.gridValue.rows} × ${core.gridValue.cols} grid`);
    const registered = new Map(core.registered);
    if (worldFromCamera) registered.set(slotId, worldFromCamera);
    else registered.delete(slotId);
    try {
      core.slots = buildSlots(core.gridValue, core.worldFromGrid, registered);
    } catch (e) {
      throw new CoordinatorError('badWorldFrame', (e as Error).message);
    }
    const before = core.slots.get(slotId)?.worldFromCamera;
    core.registered = registered;
    if (core.cameras.has(slotId)) {
      core.lag.forgetCamera(slotId); // its views moved
      const after = core.slots.get(slotId)?.worldFromCamera;
      if (before && after) moveCameraViews(core, slotId, composePose(after, invertPose(before)));
    }
  }

  /** A lag solved by a registration (ms behind the least late camera); applied until the overlaps measure one. null clears it. */
  setCameraLag(slot: string, lag: CameraLag | null): void {
    cameras.cameraOf(this.core, slot).seededLag = lag ?? undefined;
  }

  slotPose(slotId: string): Pose3 | null {
    return this.core.slots.get(slotId)?.worldFromCamera ?? null;
  }

  /** While on, the hand-off policy pauses no camera (every camera runs while a registration collects); off: it decides again. */
  holdAllCameras(on: boolean): void {
    this.core.holdAll = on;
  }

  /** The stage that sees every camera frame after association (automatic registration); null removes it. */
  setFrameStage(stage: FrameStage | null): void {
    this.frameStage = stage;
  }

  // ------------------------------------------------------------------ cameras

  /** A camera joined (or reconnected) in `slot`; it starts running (searching). */
  addCamera(slot: string, cameraModel?: CameraModel): StepResult {
    return cameras.addCamera(this.core, slot, cameraModel);
  }

  /** The camera in `slot` left (socket closed or moved away): its neighbours cover for the targets it saw. */
  removeCamera(slot: string): StepResult {
    const core = this.core;
    const cam = core.cameras.get(slot);
    const out = emptyResult();
    if (!cam) return out;
    const seen = cameras.seenTracks(cam);
    cameras.clearView(core, cam);
    core.cameras.delete(slot);
    core.lag.forgetCamera(slot);
    cameras.event(out, core.now(), 'leave', cam, 'disconnected', seen);
    coverFor(core, cam, seen, core.now(), out, 'disconnected');
    return out;
  }

  /** Calibration from the phone; used to map detections without positionCam to the floor. */
  setCameraModel(slot: string, model: CameraModel | null): void {
    cameras.cameraOf(this.core, slot).model = model ?? undefined;
  }

  /** Whether a camera is in `slot` (joined and not removed). */
  hasCamera(slot: string): boolean {
    return this.core.cameras.has(slot);
  }

  /** Clock of a camera (camera clock → hub clock). */
  clockOf(slot: string): ClockSync {
    return cameras.cameraOf(this.core, slot).clock;
  }

  /** A full ping exchange (camera send/receive times from the camera, hub times from the hub). */
  addClockSample(slot: string, sample: ClockSample): { offsetMs: number; rttMs: number } {
    return cameras.addClockSample(this.core, slot, sample);
  }

  /** A camera `ping` received at hub time `receiveTimeMs` (one-way bound on the offset until full samples exist). */
  onPing(slot: string, clientTimeMs: number, receiveTimeMs: number): StepResult {
    return cameras.onPing(this.core, slot, clientTimeMs, receiveTimeMs);
  }

  onStatus(slot: string, status: Status, receiveTimeMs: number): StepResult {
    return cameras.onStatus(this.core, slot, status, receiveTimeMs);
  }

  // ------------------------------------------------------------------ the pipeline

  /** One camera frame: measure → associate → fuse and filter → registration stage → hand-off. */
  onDetections(slotId: string, msg: Detections, receiveTimeMs: number): StepResult {
    const core = this.core;
    const cam = cameras.cameraOf(core, slotId);
    const out = emptyResult();
    cameras.touch(core, cam, receiveTimeMs, out);
    const slot = core.slots.get(slotId);
    const times = frameTimes(core, cam, msg, receiveTimeMs);
    const dets = measure(core, cam, slot, msg);
    // Association: greedy nearest neighbour inside the gate, marker IDs weighed in; then by ID beyond it.
    mergeDuplicates(core, cam, associate(core, dets, times.captureMs, slot, slotId, times.reportedMs), receiveTimeMs, out);
    updateTracks(core, cam, slot, dets, times, receiveTimeMs, out);
    releaseWaiting(core, slotId, new Set(dets.flatMap((d) => (d.track ? [d.track] : []))), receiveTimeMs, out);
    markApart(core, dets);
    this.frameStage?.observe(slotId, msg, times.reportedMs);
    if (slot) handoff(core, cam, slot, msg, dets, receiveTimeMs, out);
    return out;
  }

  /** Timeouts: offline cameras, lost targets (recovery rings), dropped tracks. Call every ~50–100 ms. */
  tick(nowMs: number): StepResult {
    const core = this.core;
    const out = emptyResult();
    const s = core.settingsValue;
    for (const cam of core.cameras.values())
      if (cam.online && cam.lastMessageMs !== null && nowMs - cam.lastMessageMs > s.tracking.offlineTimeoutMs) {
        cam.online = false;
        const seen = cameras.seenTracks(cam);
        cameras.clearView(core, cam);
        cameras.event(out, nowMs, 'leave', cam, `offline: no message for ${Math.round(nowMs - cam.lastMessageMs)} ms`, seen);
        coverFor(core, cam, seen, nowMs, out, 'went offline');
      }
    releaseWaiting(core, null, new Set(), nowMs, out);
    const keep: Track[] = [];
    for (const t of core.trackList) {
      const age = nowMs - t.lastReceiveMs;
      if (!t.confirmed) {
        if (age <= s.tracking.tentativeTimeoutMs) keep.push(t);
        else forgetTrack(core, t);
        continue;
      }
      if (age > s.fusion.dropTrackAfterMs) {
        cameras.eventRaw(out, nowMs, 'lost', t.lastSlot, `${t.id} dropped: unseen for ${Math.round(age)} ms`, [t.id]);
        forgetTrack(core, t);
        continue;
      }
      keep.push(t);
      if (!t.lost && age > s.handoff.lostTimeoutMs) {
        t.lost = true;
        t.lostAtMs = nowMs;
        t.ring = 0;
        cameras.eventRaw(out, nowMs, 'lost', t.lastSlot, `${t.id} unseen by every camera for ${Math.round(age)} ms`, [t.id]);
      }
      if (t.lost) {
        const ring = 1 + (s.handoff.recoverWidenMs > 0 ? Math.floor((nowMs - t.lostAtMs) / s.handoff.recoverWidenMs) : 1000);
        if (ring > t.ring) {
          for (let k = t.ring + 1; k <= ring && k <= 64; k++) resumeRing(core, t, k, nowMs, out);
          t.ring = ring;
        }
      }
    }
    core.trackList = keep;
    return out;
  }

  // ------------------------------------------------------------------ state

  cameraStates(): CameraStatus[] {
    return cameras.cameraStates(this.core);
  }

  tracks(): TrackInfo[] {
    return trackInfos(this.core);
  }

  /** Number of cameras that are online and running. */
  activeCount(): number {
    return cameras.activeCount(this.core);
  }
}
