// Who may come in, and as what: `hello` with its token (admin, read, or a slot's join token), the camera's slot and
// device secret; a camera's leave; a camera that lost its slot getting another.
import { PROTOCOL_VERSION, type CameraToHub, type Welcome } from '@roundel/protocol';
import { CameraBudget } from '../camera-budget.ts';
import { RateLimiter } from '../limits.ts';
import { randomToken, secretDigest, tokenEquals } from '../tokens.ts';
import type { HubContext } from './context.ts';
import { broadcastConfigSoon, coord, markCamerasDirty } from './publisher.ts';
import type { Session } from './session.ts';
import { refuse, sendJson } from './sockets.ts';
import { camerasMessage, cameraSettings, configMessage, currentSlotPoses, latestCalibration } from './snapshots.ts';

type Hello = Extract<CameraToHub, { type: 'hello' }>;
type WelcomeBase = Omit<Welcome, 'role'>;

/** slots.json after camera joins is written this long after the first of a burst. */
const SLOTS_SAVE_DELAY_MS = 200;
/** Hand-off events a dashboard gets when it connects. */
const EVENTS_ON_WELCOME = 100;

/** A valid `hello`: the session becomes a dashboard, robot or camera, or is refused with one error. */
export function onHello(ctx: HubContext, s: Session, hello: Hello): void {
  if (s.helloTimer) clearTimeout(s.helloTimer);
  s.helloTimer = null;
  const base: WelcomeBase = { type: 'welcome', protocolVersion: PROTOCOL_VERSION, sessionId: s.id, serverTimeMs: ctx.now() };
  const isAdmin = tokenEquals(hello.token, ctx.adminToken);
  if (hello.role === 'dashboard') return admitDashboard(ctx, s, base, isAdmin);
  if (hello.role === 'robot') return admitRobot(ctx, s, hello, base, isAdmin);
  return admitCamera(ctx, s, hello, base, isAdmin);
}

function admitDashboard(ctx: HubContext, s: Session, base: WelcomeBase, isAdmin: boolean): void {
  if (!isAdmin) return refuse(ctx, s, 'badToken', 'the dashboard needs the admin token');
  s.role = 'dashboard';
  s.admin = true;
  s.streams = new Set(['poses', 'cameras', 'events']);
  s.limiter = new RateLimiter(ctx.o.consumerRatePerS, ctx.now());
  ctx.sessions.consumers.add(s);
  sendJson(ctx, s, { ...base, role: 'dashboard' });
  sendJson(ctx, s, configMessage(ctx));
  sendJson(ctx, s, camerasMessage(ctx));
  for (const e of ctx.events.slice(-EVENTS_ON_WELCOME)) sendJson(ctx, s, { type: 'event', event: e });
}

function admitRobot(ctx: HubContext, s: Session, hello: Hello, base: WelcomeBase, isAdmin: boolean): void {
  if (!isAdmin && !tokenEquals(hello.token, ctx.readToken))
    return refuse(ctx, s, 'badToken', 'a robot needs the read token (or the admin token)');
  s.role = 'robot';
  s.admin = isAdmin;
  s.viaReadToken = !isAdmin;
  s.streams = new Set(['poses']);
  s.limiter = new RateLimiter(ctx.o.consumerRatePerS, ctx.now());
  ctx.sessions.consumers.add(s);
  sendJson(ctx, s, { ...base, role: 'robot' });
}

/** A refused camera join, for the dashboard's banners (cameras.rejected). */
function rejectCamera(
  ctx: HubContext,
  s: Session,
  hello: Hello,
  deviceId: string,
  code: 'badDeviceSecret' | 'slotTaken' | 'noFreeSlot' | 'unknownSlot',
  message: string,
): void {
  ctx.rejections.add({
    deviceId,
    slot: hello.slot,
    name: hello.name,
    code,
    message,
    timeMs: ctx.now(),
    heldBy: hello.slot ? ctx.slots.ownerOf(hello.slot) : undefined,
  });
  markCamerasDirty(ctx);
  refuse(ctx, s, code, message);
}

/**
 * A deviceId proves nothing by itself: a known device must show the secret it got at its first join. Returns the
 * secret's digest to keep (and a new secret to hand out), or null when the hello was refused.
 */
function deviceSecret(
  ctx: HubContext,
  s: Session,
  hello: Hello,
  deviceId: string,
  isAdmin: boolean,
): { known: string | undefined; sha256: string | undefined; newSecret?: string } | null {
  const known = hello.deviceId !== undefined ? ctx.state.devices[deviceId]?.secretSha256 : undefined;
  const secretOk = known !== undefined && hello.deviceSecret !== undefined && tokenEquals(secretDigest(hello.deviceSecret), known);
  if (known !== undefined && !secretOk && !isAdmin) {
    const message =
      `deviceId ${deviceId.slice(0, 64)} belongs to a phone that joined before, and this hello ${hello.deviceSecret === undefined ? 'has no' : 'has the wrong'} deviceSecret; ` +
      'that phone keeps its slot (a phone that lost its storage joins again with a new deviceId)';
    rejectCamera(ctx, s, hello, deviceId, 'badDeviceSecret', message);
    return null;
  }
  if (hello.deviceId === undefined || known !== undefined) return { known, sha256: known };
  // First join of this deviceId (or the hub lost devices.json): adopt the secret the phone shows, or give it one.
  if (hello.deviceSecret !== undefined) return { known, sha256: secretDigest(hello.deviceSecret) };
  const newSecret = randomToken(24);
  return { known, sha256: secretDigest(newSecret), newSecret };
}

function admitCamera(ctx: HubContext, s: Session, hello: Hello, base: WelcomeBase, isAdmin: boolean): void {
  const { state, slots, sessions, now } = ctx;
  const slotToken = hello.slot !== undefined && tokenEquals(hello.token, ctx.joinTokens.get(hello.slot));
  const anyToken = tokenEquals(hello.token, ctx.joinTokens.get('any'));
  if (!isAdmin && !slotToken && !anyToken) {
    return refuse(
      ctx,
      s,
      'badToken',
      hello.slot
        ? `the token is not the join token of slot ${hello.slot}`
        : 'a camera needs a join token (scan a join QR code on the dashboard)',
    );
  }
  const deviceId = hello.deviceId ?? `anonymous-${s.id}`;
  const secret = deviceSecret(ctx, s, hello, deviceId, isAdmin);
  if (!secret) return;
  const old = sessions.cameras.get(deviceId);
  if (old && old !== s) {
    // The same phone reconnected before its old socket timed out: the new connection wins.
    leaveCamera(ctx, old);
    old.closing = true;
    old.ws.close(4000, 'replaced by a newer connection of the same device');
  }
  const joined = slots.join(deviceId, hello.slot, isAdmin);
  if (!joined.ok) return rejectCamera(ctx, s, hello, deviceId, joined.code, joined.message);
  ctx.rejections.clear(deviceId);
  // A device that lost its slot to a forced join gets another one.
  for (const [d, other] of sessions.cameras) {
    if (d !== deviceId && slots.slotOf(d) === null) reassign(ctx, other);
  }
  s.role = 'camera';
  s.admin = isAdmin;
  s.deviceId = deviceId;
  s.slot = joined.slot;
  s.limiter = new RateLimiter(ctx.o.cameraRatePerS, now());
  s.budget = new CameraBudget(ctx.o.cameraBudgetMsPerS);
  sessions.cameras.set(deviceId, s);
  sessions.runtime.set(deviceId, { deviceId, name: hello.name, status: null, lastSeenMs: now() });
  state.devices[deviceId] = { name: hello.name ?? state.devices[deviceId]?.name, lastSeenMs: now() };
  if (secret.sha256 !== undefined) state.devices[deviceId].secretSha256 = secret.sha256;
  state.slots = slots.toJSON();
  ctx.persist.saveSoon('slots', SLOTS_SAVE_DELAY_MS);
  if (secret.sha256 !== secret.known) ctx.persist.save('devices');
  else ctx.persist.saveSoon('devices');
  const welcome: Welcome = { ...base, role: 'camera', slot: joined.slot, settings: cameraSettings(ctx) };
  if (secret.newSecret !== undefined) welcome.deviceSecret = secret.newSecret;
  const cal = latestCalibration(ctx, deviceId);
  if (cal) welcome.calibration = cal;
  sendJson(ctx, s, welcome);
  ctx.log.info(
    `camera ${deviceId} joined slot ${joined.slot}${joined.previous && joined.previous !== joined.slot ? ` (was ${joined.previous})` : ''}`,
  );
  coord(ctx, 'onCameraJoin', () => ctx.coordinator.onCameraJoin(joined.slot, { deviceId, calibration: cal }, now()));
  broadcastConfigSoon(ctx);
  markCamerasDirty(ctx);
}

/** Gives a connected camera a new slot after it lost its own (grid change or forced join). */
export function reassign(ctx: HubContext, s: Session): void {
  if (!s.deviceId) return;
  const deviceId = s.deviceId;
  const oldSlot = s.slot;
  if (oldSlot) coord(ctx, 'onCameraLeave', () => ctx.coordinator.onCameraLeave(oldSlot, ctx.now()));
  const r = ctx.slots.join(deviceId, undefined);
  if (!r.ok) {
    s.slot = null;
    ctx.sessions.cameras.delete(deviceId);
    ctx.slots.leave(deviceId);
    return refuse(ctx, s, r.code, `${r.message}; this camera lost its slot ${oldSlot ?? ''}`);
  }
  s.slot = r.slot;
  sendJson(ctx, s, { type: 'slotAssigned', slot: r.slot, worldFromCamera: currentSlotPoses(ctx).get(r.slot) ?? null });
  coord(ctx, 'onCameraJoin', () =>
    ctx.coordinator.onCameraJoin(r.slot, { deviceId, calibration: latestCalibration(ctx, deviceId) }, ctx.now()),
  );
}

/** A camera's socket closed (or a newer one of the same device replaced it). */
export function leaveCamera(ctx: HubContext, s: Session): void {
  if (s.role !== 'camera' || !s.deviceId) return;
  if (ctx.sessions.cameras.get(s.deviceId) !== s) return;
  ctx.sessions.cameras.delete(s.deviceId);
  ctx.slots.leave(s.deviceId);
  ctx.state.devices[s.deviceId] = { ...ctx.state.devices[s.deviceId], lastSeenMs: ctx.now() };
  ctx.persist.saveSoon('devices');
  const slot = s.slot;
  if (slot) coord(ctx, 'onCameraLeave', () => ctx.coordinator.onCameraLeave(slot, ctx.now()));
  broadcastConfigSoon(ctx);
  markCamerasDirty(ctx);
}
