// What a camera sends after its welcome: `ping` (clock sync), `detections`, `status`, `calibration`, `deviceReport`;
// and the checks before a frame is read at all (the camera's time budget, the frame's size).
import { detectionsProblem, parseMessage, statusProblem, type CameraToHub } from '@roundel/protocol';
import { lastPongProblem } from '../camera-health.ts';
import type { CameraBudget } from '../camera-budget.ts';
import { errorText, type HubContext } from './context.ts';
import { coord, markCamerasDirty } from './publisher.ts';
import type { CameraRuntime, Session } from './session.ts';
import { ack, sendError, sendJson } from './sockets.ts';
import { latestCalibration } from './snapshots.ts';

/** Camera messages up to this size (ping, status) are handled even while the camera is over its time budget. */
const BUDGET_EXEMPT_BYTES = 4096;
/** Generous JSON size of one detected target (a real one is ~300 bytes): frames beyond maxTargets of these are dropped unread. */
const BYTES_PER_TARGET = 1024;

type Msg<T extends CameraToHub['type']> = Extract<CameraToHub, { type: T }>;

/** One message of an authenticated camera: dropped when over budget or too large to hold maxTargets, else parsed and handled. */
export function onCameraFrame(ctx: HubContext, s: Session, data: Buffer, isBinary: boolean, receiveMs: number): void {
  const { o, stats } = ctx;
  // Over its time budget, a camera's frames are dropped before they cost more (small messages: ping, status still pass).
  const budget = s.budget as CameraBudget;
  const startPerf = performance.now();
  if (data.length > BUDGET_EXEMPT_BYTES && budget.throttled(startPerf)) {
    stats.overBudgetFrames++;
    return;
  }
  // A frame too large to hold detector.maxTargets targets is not read at all (parsing is most of its cost).
  const maxTargets = ctx.state.settings.detector.maxTargets;
  const maxFrameBytes = BUDGET_EXEMPT_BYTES + maxTargets * BYTES_PER_TARGET;
  if (data.length > maxFrameBytes && data.length <= o.maxMessageBytes) {
    stats.overBudgetFrames++;
    if (budget.shouldTell(startPerf)) {
      sendError(
        ctx,
        s,
        'overBudget',
        `a ${data.length}-byte frame is larger than ${maxTargets} targets (detector.maxTargets) need (${maxFrameBytes} bytes); dropped unread`,
      );
    }
    return;
  }
  try {
    const r = parseMessage('cameraToHub', isBinary ? data : data.toString('utf8'), { maxBytes: o.maxMessageBytes });
    if (!r.ok) return sendError(ctx, s, r.code, r.message, r.ref);
    onCameraMessage(ctx, s, r.message, receiveMs);
  } finally {
    const endPerf = performance.now();
    if (budget.spend(endPerf, endPerf - startPerf) && budget.shouldTell(endPerf)) {
      sendError(
        ctx,
        s,
        'overBudget',
        `this camera's messages took ${Math.round(budget.usedInWindowMs)} ms of the hub's time in the last second (budget ${o.cameraBudgetMsPerS} ms/s); its frames are dropped for the rest of this second. Lower detector.maxTargets or the frame rate`,
      );
    }
  }
}

export function onCameraMessage(ctx: HubContext, s: Session, m: CameraToHub, receiveMs: number): void {
  const rt = ctx.sessions.runtime.get(s.deviceId as string);
  if (rt) rt.lastSeenMs = receiveMs;
  switch (m.type) {
    case 'hello':
      return sendError(ctx, s, 'duplicateHello', 'this connection is already authenticated; hello ignored', 'hello');
    case 'ping':
      return onPing(ctx, s, m, receiveMs);
    case 'detections':
      return onDetections(ctx, s, m, receiveMs);
    case 'status':
      return onStatus(ctx, s, rt, m, receiveMs);
    case 'calibration':
      return onCalibration(ctx, s, rt, m);
    case 'deviceReport':
      return onDeviceReport(ctx, s, m, receiveMs);
  }
}

/** The camera's clock offset (hub − camera, ms) once the coordinator has a full four-timestamp sample of it, else null. */
function syncedOffsetMs(ctx: HubContext, s: Session): number | null {
  const clock = s.slot ? ctx.coordinator.cameraClock(s.slot) : null;
  return clock && clock.rttMs !== null ? clock.offsetMs : null;
}

/**
 * Before a camera's first full clock sample, its send times (capture + processing, ping times) must keep the offset
 * to the hub clock its first accepted message showed, within ±captureWindowMs: one frame dated far ahead or behind
 * would otherwise shift the coordinator's one-way clock estimate and every later pose's time and latency.
 */
function sendTimeProblem(
  ctx: HubContext,
  s: Session,
  synced: boolean,
  field: string,
  sendMs: number,
  receiveMs: number,
  shown = sendMs,
): string | null {
  const l = ctx.o.plausibility;
  if (!(Math.abs(sendMs - receiveMs) <= l.maxClockSkewMs))
    return `${field}: ${shown} is more than ${l.maxClockSkewMs} ms from the hub clock (${receiveMs})`;
  if (synced) return null;
  const offset = receiveMs - sendMs;
  if (s.sendOffsetMs === null) {
    s.sendOffsetMs = offset;
    return null;
  }
  if (Math.abs(offset - s.sendOffsetMs) > l.captureWindowMs) {
    return `${field}: ${shown} puts this camera's clock ${Math.round(offset - s.sendOffsetMs)} ms away from where its first message put it; expected within ±${l.captureWindowMs} ms`;
  }
  return null;
}

function onPing(ctx: HubContext, s: Session, m: Msg<'ping'>, receiveMs: number): void {
  const { o, coordinator } = ctx;
  sendJson(ctx, s, { type: 'pong', clientTimeMs: m.clientTimeMs, serverTimeMs: ctx.now() });
  const pingProblem = sendTimeProblem(ctx, s, syncedOffsetMs(ctx, s) !== null, 'ping: clientTimeMs', m.clientTimeMs, receiveMs);
  if (pingProblem) return sendError(ctx, s, 'badMessage', `${pingProblem}; not used for clock sync`, 'ping');
  if (m.lastPong && !(Math.abs(m.lastPong.clientSendMs - receiveMs) <= o.plausibility.maxClockSkewMs)) {
    return sendError(
      ctx,
      s,
      'badMessage',
      `ping: lastPong.clientSendMs ${m.lastPong.clientSendMs} is more than ${o.plausibility.maxClockSkewMs} ms from the hub clock`,
      'ping',
    );
  }
  const slot = s.slot;
  if (slot) coord(ctx, 'onPing', () => coordinator.onPing(slot, m.clientTimeMs, receiveMs));
  if (!m.lastPong) return;
  const problem = lastPongProblem(m.lastPong, receiveMs);
  if (problem) return sendError(ctx, s, 'badMessage', `ping: ${problem}`, 'ping');
  const lp = m.lastPong;
  if (!slot) return;
  try {
    const sample = coordinator.onClockSample(slot, {
      clientSendMs: lp.clientSendMs,
      serverReceiveMs: lp.serverTimeMs,
      serverSendMs: lp.serverTimeMs,
      clientReceiveMs: lp.clientReceiveMs,
    });
    ctx.clockDrift.add(s.deviceId as string, lp.serverTimeMs, sample);
  } catch (err) {
    ctx.stats.internalErrors++;
    ctx.log.error(`coordinator onClockSample failed: ${errorText(err)}`);
  }
}

function onDetections(ctx: HubContext, s: Session, m: Msg<'detections'>, receiveMs: number): void {
  const { stats } = ctx;
  let d = m;
  const offsetMs = syncedOffsetMs(ctx, s);
  const problem =
    detectionsProblem(d, receiveMs, offsetMs, ctx.o.plausibility) ??
    sendTimeProblem(ctx, s, offsetMs !== null, 'captureTimeMs', d.captureTimeMs + d.processingMs, receiveMs, d.captureTimeMs);
  if (problem) {
    stats.implausibleFrames++;
    return sendError(ctx, s, 'badMessage', `detections: ${problem}; frame ${d.frameId} ignored`, 'detections');
  }
  const cap = ctx.state.settings.detector.maxTargets;
  if (d.targets.length > cap) {
    const kept = [...d.targets].sort((a, b) => b.score - a.score).slice(0, cap);
    stats.trimmedTargets += d.targets.length - cap;
    if (s.budget?.shouldTell(performance.now())) {
      sendError(
        ctx,
        s,
        'overBudget',
        `detections: frame ${d.frameId} has ${d.targets.length} targets; the hub uses the ${cap} best scored (detector.maxTargets = ${cap})`,
        'detections',
      );
    }
    d = { ...d, targets: kept };
  }
  const slot = s.slot;
  if (!slot) return;
  coord(ctx, 'onDetections', () => ctx.coordinator.onDetections(slot, d, receiveMs));
}

function onStatus(ctx: HubContext, s: Session, rt: CameraRuntime | undefined, m: Msg<'status'>, receiveMs: number): void {
  const problem = statusProblem(m);
  if (problem) return sendError(ctx, s, 'badMessage', `status: ${problem}`, 'status');
  if (rt) {
    const changed = rt.status?.state !== m.state;
    const resized = rt.status?.resolution.width !== m.resolution.width || rt.status?.resolution.height !== m.resolution.height;
    rt.status = m;
    if (changed) markCamerasDirty(ctx);
    // A new stream size: hand the coordinator the calibration made at that size (or none).
    if (resized && s.slot) {
      const slot = s.slot;
      coord(ctx, 'setCalibration', () => ctx.coordinator.setCalibration(slot, latestCalibration(ctx, rt.deviceId, m.resolution)));
    }
  }
  if (s.slot) {
    const slot = s.slot;
    coord(ctx, 'onStatus', () => ctx.coordinator.onStatus(slot, m, receiveMs));
  }
}

function onCalibration(ctx: HubContext, s: Session, rt: CameraRuntime | undefined, m: Msg<'calibration'>): void {
  const c = m.calibration;
  if (c.cx < 0 || c.cx > c.width || c.cy < 0 || c.cy > c.height) {
    return sendError(
      ctx,
      s,
      'badCalibration',
      `principal point (${c.cx}, ${c.cy}) lies outside the ${c.width}×${c.height} frame`,
      'calibration',
    );
  }
  const res = rt?.status?.resolution;
  if (res && (res.width !== c.width || res.height !== c.height) && (res.width !== c.height || res.height !== c.width)) {
    return sendError(
      ctx,
      s,
      'badCalibration',
      `calibration is for ${c.width}×${c.height} but the camera streams ${res.width}×${res.height}`,
      'calibration',
    );
  }
  const deviceId = s.deviceId as string;
  ctx.state.calibrations[deviceId] = { ...ctx.state.calibrations[deviceId], [`${c.width}x${c.height}`]: c };
  ctx.persist.save('calibrations');
  ack(ctx, s, 'calibration');
  if (s.slot) {
    const slot = s.slot;
    coord(ctx, 'setCalibration', () => ctx.coordinator.setCalibration(slot, c));
  }
  markCamerasDirty(ctx);
}

function onDeviceReport(ctx: HubContext, s: Session, m: Msg<'deviceReport'>, receiveMs: number): void {
  const problem = m.results.map((r) => statusProblem({ fps: r.fps, msPerFrame: r.msPerFrame })).find((x) => x !== null);
  if (problem) return sendError(ctx, s, 'badMessage', `deviceReport: ${problem}`, 'deviceReport');
  ctx.deviceReports.set(s.deviceId as string, m, receiveMs);
  markCamerasDirty(ctx);
  return ack(ctx, s, 'deviceReport');
}
