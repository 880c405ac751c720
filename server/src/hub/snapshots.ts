// The hub's state as messages: `config` (grid, slots, world frame, settings, recording) and `cameras` (every camera
// the hub knows, with its health). Built on demand from the one owner of each part; nothing here is kept.
import {
  gridSlotIds,
  slotOffsetM,
  type Calibration,
  type CameraInfo,
  type CameraSettings,
  type Cameras,
  type Config,
  type Pose3,
  type SlotInfo,
} from '@roundel/protocol';
import { slotPoses } from '../coord/port.ts';
import { hubUrls } from '../lan.ts';
import type { HubContext } from './context.ts';

/** worldFromCamera of every slot of the grid as the coordinator uses it (registrations and world frame applied). */
export function currentSlotPoses(ctx: HubContext): Map<string, Pose3> {
  const base = slotPoses(ctx.state.grid, ctx.state.registrations);
  const out = new Map<string, Pose3>();
  for (const slot of base.keys()) {
    const p = ctx.coordinator.slotPose(slot);
    if (p) out.set(slot, { R: [...p.R], t: [p.t[0], p.t[1], p.t[2]] });
  }
  return out;
}

/** The calibration a device uploaded for a stream size, or its newest one. */
export function latestCalibration(ctx: HubContext, deviceId: string, resolution?: { width: number; height: number }): Calibration | null {
  const per = ctx.state.calibrations[deviceId];
  if (!per) return null;
  if (resolution) return per[`${resolution.width}x${resolution.height}`] ?? null;
  const all = Object.values(per).sort((a, b) => (a.createdAt < b.createdAt ? 1 : -1));
  return all[0] ?? null;
}

/** The settings a camera gets in `welcome` and `settings`. */
export function cameraSettings(ctx: HubContext): CameraSettings {
  return { detector: ctx.state.settings.detector, handoff: ctx.state.settings.handoff };
}

/** Every camera the hub knows (assigned a slot or connected), by deviceId. */
export function cameraInfos(ctx: HubContext): CameraInfo[] {
  const { state, slots, coordinator, sessions } = ctx;
  const poses = currentSlotPoses(ctx);
  const ids = new Set<string>([...slots.assignments.keys(), ...sessions.cameras.keys()]);
  const coordStates = coordinator.cameraStates();
  const lags = coordinator.cameraLags();
  const inView = coordinator.targetsInView();
  return [...ids].sort().map((deviceId) => {
    const rt = sessions.runtime.get(deviceId);
    const slot = slots.slotOf(deviceId);
    const connected = sessions.cameras.has(deviceId);
    const calibration = latestCalibration(ctx, deviceId, rt?.status?.resolution);
    const info: CameraInfo = {
      deviceId,
      slot,
      state: !connected ? 'offline' : (slot && coordStates.get(slot)) || rt?.status?.state || 'searching',
      connected,
      calibration,
      worldFromCamera: slot ? (poses.get(slot) ?? null) : null,
      targetsInView: (connected && slot && inView.get(slot)) || 0,
      lastSeenMs: rt?.lastSeenMs ?? state.devices[deviceId]?.lastSeenMs ?? null,
    };
    const name = rt?.name ?? state.devices[deviceId]?.name;
    if (name) info.name = name;
    if (rt?.status) {
      info.fps = rt.status.fps;
      info.msPerFrame = rt.status.msPerFrame;
      info.resolution = rt.status.resolution;
      if (rt.status.battery) info.battery = rt.status.battery;
    }
    const report = ctx.deviceReports.get(deviceId);
    if (report) info.deviceReport = report;
    const clock = connected && slot ? ctx.clockDrift.info(deviceId, coordinator.cameraClock(slot)) : undefined;
    if (clock) info.clock = clock;
    const lag = slot ? lags.get(slot) : undefined;
    if (lag) info.lag = lag;
    if (calibration === null && rt?.status && state.calibrations[deviceId] && Object.keys(state.calibrations[deviceId]).length > 0)
      info.calibrationLost = true;
    return info;
  });
}

export function camerasMessage(ctx: HubContext): Cameras {
  const rejected = ctx.rejections.recent(ctx.now());
  return rejected.length
    ? { type: 'cameras', timeMs: ctx.now(), cameras: cameraInfos(ctx), rejected }
    : { type: 'cameras', timeMs: ctx.now(), cameras: cameraInfos(ctx) };
}

/** The hub's first base URL for other devices (a LAN address). */
export function lanBase(ctx: HubContext): string {
  return hubUrls(ctx.o.tls ? 'https' : 'http', ctx.o.host, ctx.boundPort)[0];
}

/** Camera join URL of a slot ('any' = whichever is free) on a base URL (default: the first LAN URL). */
export function joinUrlFor(ctx: HubContext, slot: string, base?: string): string {
  const b = (base ?? lanBase(ctx)).replace(/\/$/, '');
  const q = slot === 'any' ? `token=${ctx.joinTokens.get('any')}` : `slot=${slot}&token=${ctx.joinTokens.get(slot)}`;
  return `${b}/camera/?${q}`;
}

export function configMessage(ctx: HubContext): Config {
  const { state, recording } = ctx;
  const poses = currentSlotPoses(ctx);
  const base = lanBase(ctx);
  const slotInfos: SlotInfo[] = gridSlotIds(state.grid).map((slot) => ({
    slot,
    offsetM: slotOffsetM(state.grid, slot),
    worldFromCamera: poses.get(slot) ?? null,
    deviceId: ctx.slots.ownerOf(slot),
    joinUrl: joinUrlFor(ctx, slot, base),
  }));
  const rec: Config['recording'] = { active: recording.active, formats: recording.formats };
  if (recording.path) rec.path = recording.path;
  return {
    type: 'config',
    grid: state.grid,
    slots: slotInfos,
    worldFrame: state.worldFrame,
    settings: state.settings,
    recording: rec,
    readToken: ctx.readToken,
  };
}
