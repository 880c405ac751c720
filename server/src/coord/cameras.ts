// The camera table: cameras by slot, their clocks and reported status, the commands (pause/resume) sent to them and
// the events that record every decision and camera change.
import type { CameraModel, HandoffEvent, HandoffEventKind, Status } from '@roundel/protocol';
import { ClockSync, type ClockSample } from './clock-sync.ts';
import { appliedLag } from './measure.ts';
import {
  type Camera,
  type CameraStatus,
  type CoordCore,
  type CoordEvent,
  CoordinatorError,
  emptyResult,
  type StepResult,
} from './types.ts';

/** After a command, a camera's status that disagrees is assumed to predate it for this long, ms. */
const STATUS_GRACE_MS = 1000;

/** Wire form of an event (@roundel/protocol HandoffEvent). */
export function toHandoffEvent(e: CoordEvent): HandoffEvent {
  const out: HandoffEvent = { timeMs: e.timeMs, kind: e.kind, camera: e.slot, reason: e.reason.slice(0, 500) };
  if (e.targets.length) out.targetId = e.targets[0];
  if (e.kind === 'renamed' && e.targets.length > 1) out.renamedTo = e.targets[1];
  return out;
}

export function cameraOf(core: CoordCore, slot: string): Camera {
  const cam = core.cameras.get(slot);
  if (!cam) throw new CoordinatorError('unknownCamera', `camera ${slot} was not added (call addCamera first)`);
  return cam;
}

/** A camera joined (or reconnected) in `slot`; it starts running (searching). */
export function addCamera(core: CoordCore, slot: string, cameraModel?: CameraModel): StepResult {
  if (typeof slot !== 'string' || !slot) throw new Error('addCamera: slot must be a non-empty string');
  if (!core.slots.has(slot))
    throw new CoordinatorError('unknownSlot', `slot ${slot} is not in the ${core.gridValue.rows} × ${core.gridValue.cols} grid`);
  const old = core.cameras.get(slot);
  if (old) clearView(core, old);
  core.lag.forgetCamera(slot); // a new session: its capture pipeline (and lag) starts afresh
  const cam: Camera = {
    slot,
    model: cameraModel ?? old?.model,
    commanded: 'active',
    reportedState: null,
    online: true,
    misses: 0,
    lastMessageMs: core.now(),
    inView: new Map(),
    clock: old?.clock ?? new ClockSync(),
    fullClockSamples: old?.fullClockSamples ?? false,
    lastCommandMs: -Infinity,
    pixelInView: 0,
  };
  core.cameras.set(slot, cam);
  const out = emptyResult();
  event(out, core.now(), 'join', cam, old ? `reconnected in ${slot}` : `joined in ${slot}`, []);
  return out;
}

/** A full ping exchange (camera send/receive times from the camera, hub times from the hub). */
export function addClockSample(core: CoordCore, slot: string, sample: ClockSample): { offsetMs: number; rttMs: number } {
  const cam = cameraOf(core, slot);
  cam.fullClockSamples = true;
  return cam.clock.addSample(sample);
}

/** A camera `ping` received at hub time `receiveTimeMs` (one-way bound on the offset until full samples exist). */
export function onPing(core: CoordCore, slot: string, clientTimeMs: number, receiveTimeMs: number): StepResult {
  const cam = cameraOf(core, slot);
  const out = emptyResult();
  touch(core, cam, receiveTimeMs, out);
  if (!cam.fullClockSamples) cam.clock.addOneWay(clientTimeMs, receiveTimeMs);
  return out;
}

export function onStatus(core: CoordCore, slot: string, status: Status, receiveTimeMs: number): StepResult {
  const cam = cameraOf(core, slot);
  const out = emptyResult();
  touch(core, cam, receiveTimeMs, out);
  cam.status = status;
  cam.reportedState = status.state;
  const running = status.state !== 'paused';
  // A status sent before our last command arrived says nothing about the camera now.
  if (receiveTimeMs - cam.lastCommandMs < STATUS_GRACE_MS) return out;
  if (running && cam.commanded === 'paused') {
    cam.commanded = 'active';
    cam.misses = 0;
    event(out, receiveTimeMs, 'resume', cam, 'camera reports it is running', []);
  } else if (!running && cam.commanded === 'active') {
    cam.commanded = 'paused';
    clearView(core, cam);
    event(out, receiveTimeMs, 'pause', cam, 'camera reports it is paused', []);
  }
  return out;
}

export function cameraStates(core: CoordCore): CameraStatus[] {
  const out: CameraStatus[] = [];
  const lags = core.lag.lags();
  for (const cam of core.cameras.values()) {
    const st = cam.status;
    const targetIds = [...cam.inView.keys()].filter((t) => t.confirmed).map((t) => t.id);
    out.push({
      slot: cam.slot,
      placed: core.slots.has(cam.slot),
      state: !cam.online ? 'offline' : cam.commanded === 'paused' ? 'paused' : cam.inView.size ? 'active' : 'searching',
      commanded: cam.commanded,
      reportedState: cam.reportedState,
      connected: cam.online,
      fps: st?.fps,
      msPerFrame: st?.msPerFrame,
      battery: st?.battery,
      resolution: st?.resolution,
      worldFromCamera: core.slots.get(cam.slot)?.worldFromCamera ?? null,
      targetsInView: cam.inView.size,
      targetIds,
      misses: cam.misses,
      lastSeenMs: cam.lastMessageMs,
      clockOffsetMs: cam.clock.offsetMs,
      ...((a) => (a ? { lag: a.lag, lagSource: a.source, lagApplied: a.apply } : { lag: null }))(appliedLag(core, cam, lags)),
    });
  }
  return out;
}

/** Number of cameras that are online and running. */
export function activeCount(core: CoordCore): number {
  let n = 0;
  for (const c of core.cameras.values()) if (c.online && c.commanded === 'active') n++;
  return n;
}

export function touch(core: CoordCore, cam: Camera, timeMs: number, out: StepResult): void {
  cam.lastMessageMs = timeMs;
  if (!cam.online) {
    cam.online = true;
    event(out, timeMs, 'join', cam, 'back online', []);
  }
}

export function event(out: StepResult, timeMs: number, kind: HandoffEventKind, cam: Camera, reason: string, targets: string[]): void {
  eventRaw(out, timeMs, kind, cam.slot, reason, targets);
}

export function eventRaw(out: StepResult, timeMs: number, kind: HandoffEventKind, slot: string, reason: string, targets: string[]): void {
  out.events.push({ timeMs, kind, slot, reason, targets });
}

export function command(
  core: CoordCore,
  out: StepResult,
  timeMs: number,
  cam: Camera,
  type: 'pause' | 'resume',
  reason: string,
  targets: string[],
): void {
  cam.commanded = type === 'pause' ? 'paused' : 'active';
  cam.lastCommandMs = timeMs;
  cam.misses = 0;
  if (type === 'pause') clearView(core, cam);
  out.commands.push({ slot: cam.slot, message: { type, reason } });
  event(out, timeMs, type, cam, reason, targets);
}

/** Confirmed targets in the camera's last frame. */
export function seenTracks(cam: Camera): string[] {
  const ids: string[] = [];
  for (const t of cam.inView.keys()) if (t.confirmed) ids.push(t.id);
  return ids;
}

export function clearView(core: CoordCore, cam: Camera): void {
  cam.inView.clear();
  core.pixelTargets -= cam.pixelInView;
  cam.pixelInView = 0;
}
