// What dashboards and robots send: `ping`, `subscribe`, and the admin requests that change the hub (grid, camera
// moves, settings, world frame, recording, token rotation, automatic registration).
import { join as joinPath } from 'node:path';
import {
  DetectorSettings,
  HubSettings,
  gridSlotIds,
  isAdminMessage,
  withDefaults,
  type ConsumerToHub,
  type GridConfig,
  type HubSettings as HubSettingsT,
  type Settings,
  type WorldFrame,
} from '@roundel/protocol';
import { Recorder } from '../coord/index.ts';
import { idSettingsProblem } from '../detector-settings.ts';
import { randomToken } from '../tokens.ts';
import { resolveWorldFrame } from '../world-frame.ts';
import { reassign } from './admission.ts';
import { errorText, type HubContext } from './context.ts';
import { broadcastConfig, coord, markCamerasDirty } from './publisher.ts';
import type { Session } from './session.ts';
import { ack, refuse, sendError, sendJson } from './sockets.ts';
import { cameraSettings, currentSlotPoses, latestCalibration } from './snapshots.ts';

type Msg<T extends ConsumerToHub['type']> = Extract<ConsumerToHub, { type: T }>;

export function onConsumerMessage(ctx: HubContext, s: Session, m: ConsumerToHub): void {
  if (m.type === 'hello') return sendError(ctx, s, 'duplicateHello', 'this connection is already authenticated; hello ignored', 'hello');
  if (isAdminMessage(m) && !s.admin)
    return sendError(ctx, s, 'forbidden', `"${m.type}" needs the admin token; this connection is a ${s.role}`, m.type);
  switch (m.type) {
    case 'ping':
      return sendJson(ctx, s, { type: 'pong', clientTimeMs: m.clientTimeMs, serverTimeMs: ctx.now() });
    case 'subscribe':
      s.targets = m.targets === 'all' ? 'all' : new Set(m.targets);
      s.targetsKey = s.targets === 'all' ? '*' : JSON.stringify([...s.targets].sort());
      if (m.streams) s.streams = new Set(s.role === 'dashboard' ? m.streams : m.streams.filter((x) => x === 'poses'));
      return ack(ctx, s, 'subscribe');
    case 'setGrid':
      return setGrid(ctx, s, m.grid, m.requestId);
    case 'moveCamera':
      return moveCamera(ctx, s, m);
    case 'setSettings':
      return setSettings(ctx, s, m);
    case 'setWorldFrame':
      return setWorldFrame(ctx, s, m.worldFrame, m.requestId);
    case 'recording':
      return void onRecording(ctx, s, m.action, m.formats ?? ['csv', 'mcap'], m.requestId);
    case 'rotateJoinToken':
      return rotateJoinToken(ctx, s, m);
    case 'rotateReadToken':
      return rotateReadToken(ctx, s, m);
    case 'startRegistration':
    case 'acceptRegistration':
    case 'cancelRegistration': {
      const answer = (problem: string | null) =>
        problem ? sendError(ctx, s, 'badMessage', problem, m.type) : ack(ctx, s, m.type, m.requestId);
      const r = ctx.coordinator.registrationRequest(m);
      if (!(r instanceof Promise)) return answer(r);
      return void r.then(answer, (err: unknown) => answer(`${m.type}: ${String(err instanceof Error ? err.message : err)}`));
    }
  }
}

function moveCamera(ctx: HubContext, s: Session, m: Msg<'moveCamera'>): void {
  const { slots, state, coordinator, now } = ctx;
  const r = slots.move(m.deviceId, m.slot);
  if (!r.ok) return sendError(ctx, s, r.code, r.message, 'moveCamera');
  state.slots = slots.toJSON();
  ctx.persist.save('slots');
  // The coordinator names cameras by slot: every moved camera leaves its old slot before any joins a new one.
  const live = r.moved.flatMap((mv) => {
    const cs = ctx.sessions.cameras.get(mv.deviceId);
    return cs ? [{ mv, cs }] : [];
  });
  for (const { cs } of live) {
    const oldSlot = cs.slot;
    if (oldSlot) coord(ctx, 'onCameraLeave', () => coordinator.onCameraLeave(oldSlot, now()));
    cs.slot = null;
  }
  for (const { mv, cs } of live) {
    if (mv.slot === null) {
      reassign(ctx, cs);
      continue;
    }
    const slot = mv.slot;
    cs.slot = slot;
    sendJson(ctx, cs, { type: 'slotAssigned', slot, worldFromCamera: currentSlotPoses(ctx).get(slot) ?? null });
    coord(ctx, 'onCameraJoin', () =>
      coordinator.onCameraJoin(slot, { deviceId: mv.deviceId, calibration: latestCalibration(ctx, mv.deviceId) }, now()),
    );
  }
  ack(ctx, s, 'moveCamera', m.requestId);
  broadcastConfig(ctx);
  markCamerasDirty(ctx);
}

function setSettings(ctx: HubContext, s: Session, m: Msg<'setSettings'>): void {
  const { state } = ctx;
  const next: HubSettingsT = {
    detector: withDefaults(state.settings.detector, m.detector),
    handoff: withDefaults(state.settings.handoff, m.handoff),
    fusion: withDefaults(state.settings.fusion, m.fusion),
  };
  const d = DetectorSettings.safeParse(next.detector);
  const all = HubSettings.safeParse(next);
  if (!d.success || !all.success) {
    return sendError(
      ctx,
      s,
      'badSettings',
      d.success ? 'settings rejected' : `detector: ${d.error.issues.map((i) => `${i.path.join('.')}: ${i.message}`).join('; ')}`,
      'setSettings',
    );
  }
  const idProblem = idSettingsProblem(next.detector);
  if (idProblem) return sendError(ctx, s, 'badSettings', idProblem, 'setSettings');
  try {
    ctx.coordinator.setSettings(next);
  } catch (err) {
    return sendError(ctx, s, 'badSettings', errorText(err), 'setSettings');
  }
  state.settings = next;
  ctx.persist.save('settings');
  const json = JSON.stringify({ type: 'settings', settings: cameraSettings(ctx) } satisfies Settings);
  for (const cs of ctx.sessions.cameras.values()) if (cs.ws.readyState === cs.ws.OPEN) cs.ws.send(json);
  ack(ctx, s, 'setSettings', m.requestId);
  broadcastConfig(ctx);
}

function rotateJoinToken(ctx: HubContext, s: Session, m: Msg<'rotateJoinToken'>): void {
  if (m.slot !== 'any' && !ctx.slots.has(m.slot))
    return sendError(ctx, s, 'unknownSlot', `slot ${m.slot} is not in the grid`, 'rotateJoinToken');
  ctx.joinTokens.rotate(m.slot);
  ctx.persist.save('tokens');
  ctx.log.info(`join token of ${m.slot} rotated; its old QR code is refused from now on`);
  ack(ctx, s, 'rotateJoinToken', m.requestId);
  broadcastConfig(ctx);
}

function rotateReadToken(ctx: HubContext, s: Session, m: Msg<'rotateReadToken'>): void {
  ctx.readToken = randomToken();
  ctx.state.tokens.readToken = ctx.readToken;
  ctx.persist.save('tokens');
  let closed = 0;
  for (const c of ctx.sessions.consumers)
    if (c.viaReadToken) {
      closed++;
      refuse(ctx, c, 'badToken', 'the read token was revoked; connect again with the new one');
    }
  for (const ws of ctx.readTokenSockets) {
    closed++;
    ws.close(1008, 'badToken: the read token was revoked');
  }
  ctx.readTokenSockets.clear();
  ctx.log.info(
    `read token rotated: ${closed} robot and rosbridge connections holding the old one were closed${ctx.o.readToken ? ' (--read-token wins again at the next start)' : ''}`,
  );
  ack(ctx, s, 'rotateReadToken', m.requestId);
  broadcastConfig(ctx);
}

async function onRecording(
  ctx: HubContext,
  s: Session,
  action: 'start' | 'stop',
  formats: ('csv' | 'mcap')[],
  requestId?: string,
): Promise<void> {
  const { recording, log } = ctx;
  try {
    if (action === 'start') {
      if (recording.recorder)
        return sendError(ctx, s, 'recordingFailed', `already recording to ${recording.path}; stop first`, 'recording');
      const rec = new Recorder({ dir: joinPath(ctx.o.dataDir, 'recordings'), formats, now: ctx.now });
      recording.recorder = rec;
      const paths = await rec.start();
      recording.stateMs = -Infinity;
      recording.active = true;
      recording.formats = formats;
      recording.path = paths.mcapPath ?? paths.csvPath ?? undefined;
      log.info(`recording poses to ${[paths.csvPath, paths.mcapPath].filter(Boolean).join(' and ')}`);
    } else {
      const rec = recording.recorder;
      if (!rec) return sendError(ctx, s, 'recordingFailed', 'not recording', 'recording');
      recording.recorder = null;
      recording.active = false;
      const summary = await rec.stop();
      log.info(`recording stopped: ${summary.poses} poses in ${Math.round(summary.durationMs / 1000)} s`);
    }
    ack(ctx, s, 'recording', requestId);
    broadcastConfig(ctx);
  } catch (err) {
    recording.recorder = null;
    recording.active = false;
    sendError(ctx, s, 'recordingFailed', errorText(err), 'recording');
  }
}

function setGrid(ctx: HubContext, s: Session, grid: GridConfig, requestId?: string): void {
  const { state, slots, coordinator } = ctx;
  try {
    coordinator.setGrid(grid, state.registrations);
  } catch (err) {
    return sendError(ctx, s, 'badGrid', errorText(err), 'setGrid');
  }
  state.grid = grid;
  coordinator.cancelRegistration();
  slots.setGrid(grid);
  const keep = new Set(gridSlotIds(grid));
  for (const k of Object.keys(state.registrations)) if (!keep.has(k)) delete state.registrations[k];
  state.slots = slots.toJSON();
  ctx.persist.save('grid');
  ctx.persist.save('registrations');
  // Cameras whose slot disappeared get the next free one.
  for (const cs of ctx.sessions.cameras.values()) {
    if (cs.deviceId && slots.slotOf(cs.deviceId) === null) reassign(ctx, cs);
    else if (cs.slot)
      sendJson(ctx, cs, { type: 'slotAssigned', slot: cs.slot, worldFromCamera: currentSlotPoses(ctx).get(cs.slot) ?? null });
  }
  state.slots = slots.toJSON();
  ctx.persist.save('slots');
  ack(ctx, s, 'setGrid', requestId);
  broadcastConfig(ctx);
  markCamerasDirty(ctx);
}

function setWorldFrame(ctx: HubContext, s: Session, requested: WorldFrame, requestId?: string): void {
  const { state, coordinator } = ctx;
  if (!ctx.slots.has(requested.originSlot))
    return sendError(ctx, s, 'badWorldFrame', `originSlot ${requested.originSlot} is not in the grid`, 'setWorldFrame');
  const current = state.worldFrame.transform ?? { theta: 0, tx: 0, ty: 0 };
  const r = resolveWorldFrame(requested, state.grid, current, coordinator.tracks());
  if (!r.ok) return sendError(ctx, s, 'badWorldFrame', r.message, 'setWorldFrame');
  try {
    coordinator.setWorldFrame(r.worldFrame);
  } catch (err) {
    return sendError(ctx, s, 'badWorldFrame', errorText(err), 'setWorldFrame');
  }
  state.worldFrame = r.worldFrame;
  ctx.persist.save('worldFrame');
  ack(ctx, s, 'setWorldFrame', requestId);
  broadcastConfig(ctx);
}
