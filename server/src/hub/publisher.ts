// Everything that leaves the hub unasked: poses (guarded, coalesced, serialised once per subscription) to robots,
// dashboards, rosbridge, Foxglove and the recording; hand-off events; `cameras` and `config` pushes to dashboards;
// and the coordinator's output (poses, pause/resume commands to cameras, events).
import type { EventMessage, HandoffEvent, Pose, Poses } from '@roundel/protocol';
import { poseProblem } from '@roundel/protocol';
import type { CoordOutput } from '../coord/port.ts';
import { errorText, type HubContext } from './context.ts';
import { dashboards } from './session.ts';
import { cameraInfos, camerasMessage, configMessage } from './snapshots.ts';

/** Hand-off events kept (dashboards get the last 100 when they connect). */
const MAX_EVENTS = 500;
/** Pending poses are sent at the latest this long after the first of them, even while the event loop is busy. */
const FLUSH_AFTER_MS = 2;
/** `config` after camera joins and leaves is sent this long after the first of a burst. */
const CONFIG_DEBOUNCE_MS = 50;
/** `cameras` goes to dashboards at most once per this many ms. */
const CAMERAS_PERIOD_MS = 200;
/** Camera states go into a recording at most once per this many ms (as the live Foxglove endpoint sends them). */
const RECORDING_STATE_MS = 500;

/** The output assertion: a pose with a non-finite or absurd number is withheld from every output, counted and logged. */
export function guardPoses(ctx: HubContext, poses: Pose[], nowMs: number): Pose[] {
  let out: Pose[] | null = null;
  for (let i = 0; i < poses.length; i++) {
    const problem = poseProblem(poses[i], nowMs);
    if (problem === null) {
      out?.push(poses[i]);
      continue;
    }
    out ??= poses.slice(0, i);
    ctx.stats.guardedPoses++;
    if (nowMs - ctx.outbox.lastGuardLogMs >= 1000) {
      ctx.outbox.lastGuardLogMs = nowMs;
      ctx.log.error(`withheld a pose the coordinator produced (${problem}); ${ctx.stats.guardedPoses} withheld so far`);
    }
  }
  return out ?? poses;
}

/**
 * Poses are coalesced: each coordinator output marks its targets pending, and one `poses` message per consumer carries
 * every pending target at the end of the event-loop turn (setImmediate), or sooner when it has waited FLUSH_AFTER_MS,
 * when a target would be overwritten before being sent, or before any other message to a consumer.
 */
export function publishPoses(ctx: HubContext, computed: Pose[], timeMs: number): void {
  const poses = guardPoses(ctx, computed, timeMs);
  if (poses.length === 0) return;
  const { recording, outbox } = ctx;
  // Not before start() has resolved: the MCAP channels are registered by then.
  if (recording.active && recording.recorder) {
    recording.recorder.record(timeMs, poses);
    if (timeMs - recording.stateMs >= RECORDING_STATE_MS) {
      recording.stateMs = timeMs;
      recording.recorder.recordState(timeMs, cameraInfos(ctx));
    }
  }
  for (const p of poses) {
    // Every estimate is sent: a second one for the same target first flushes the one waiting.
    if (outbox.pendingPoses.has(p.targetId)) flushPoses(ctx);
    if (outbox.pendingPoses.size === 0) outbox.pendingSincePerf = performance.now();
    outbox.pendingPoses.set(p.targetId, p);
  }
  if (performance.now() - outbox.pendingSincePerf >= FLUSH_AFTER_MS) flushPoses(ctx);
  else outbox.flushImmediate ??= setImmediate(() => flushPoses(ctx));
}

/** Sends the pending poses: serialised once per distinct subscription, not once per consumer. */
export function flushPoses(ctx: HubContext): void {
  const { outbox, stats } = ctx;
  if (outbox.flushImmediate) clearImmediate(outbox.flushImmediate);
  outbox.flushImmediate = null;
  if (outbox.pendingPoses.size === 0) return;
  const poses = [...outbox.pendingPoses.values()];
  outbox.pendingPoses.clear();
  const timeMs = ctx.now();
  const jsonByKey = new Map<string, string | null>();
  for (const s of ctx.sessions.consumers) {
    if (!s.streams.has('poses')) continue;
    // A consumer that does not read is not queued for without bound: it misses poses.
    if (s.ws.bufferedAmount > ctx.o.maxBufferedBytes) {
      stats.droppedPoses++;
      continue;
    }
    const key = s.targets === 'all' ? '*' : s.targetsKey;
    let json = jsonByKey.get(key);
    if (json === undefined) {
      const wanted = s.targets;
      const mine = wanted === 'all' ? poses : poses.filter((p) => wanted.has(p.targetId));
      json = mine.length === 0 ? null : JSON.stringify({ type: 'poses', timeMs, targets: mine } satisfies Poses);
      jsonByKey.set(key, json);
    }
    if (json === null) continue;
    s.ws.send(json);
    stats.posesSent++;
  }
  ctx.rosbridge.publish(poses, timeMs);
  ctx.foxglove.publishPoses(poses, timeMs);
}

/** Sends poses waiting, then `text` to every open socket of `sessions` (one serialisation for all). */
function broadcast(
  ctx: HubContext,
  sessions: Iterable<{ ws: { readyState: number; OPEN: number; send(t: string): void } }>,
  text: string,
): void {
  flushPoses(ctx);
  for (const s of sessions) if (s.ws.readyState === s.ws.OPEN) s.ws.send(text);
}

export function logEvent(ctx: HubContext, e: HandoffEvent): void {
  const { events } = ctx;
  events.push(e);
  if (events.length > MAX_EVENTS) events.splice(0, events.length - MAX_EVENTS);
  flushPoses(ctx);
  ctx.foxglove.publishEvent(e);
  if (ctx.recording.active) ctx.recording.recorder?.recordEvent(e);
  broadcast(
    ctx,
    dashboards(ctx.sessions).filter((s) => s.streams.has('events')),
    JSON.stringify({ type: 'event', event: e } satisfies EventMessage),
  );
}

/** Sends `cameras` to dashboards at most 5 times a second. */
export function markCamerasDirty(ctx: HubContext): void {
  const { outbox } = ctx;
  outbox.camerasDirty = true;
  if (outbox.camerasTimer) return;
  outbox.camerasTimer = setTimeout(() => {
    outbox.camerasTimer = null;
    if (!outbox.camerasDirty) return;
    outbox.camerasDirty = false;
    const ds = dashboards(ctx.sessions).filter((s) => s.streams.has('cameras'));
    if (ds.length === 0) return;
    broadcast(ctx, ds, JSON.stringify(camerasMessage(ctx)));
  }, CAMERAS_PERIOD_MS);
}

/** Joins and leaves come in bursts (a room of phones starting): one `config` for the burst, CONFIG_DEBOUNCE_MS after its first. */
export function broadcastConfigSoon(ctx: HubContext): void {
  // Sockets closing after hub.close() need no config.
  if (ctx.persist.isStopped || ctx.closed) return;
  ctx.outbox.configTimer ??= setTimeout(() => broadcastConfig(ctx), CONFIG_DEBOUNCE_MS);
}

/** `config` to every dashboard now. */
export function broadcastConfig(ctx: HubContext): void {
  if (ctx.outbox.configTimer) clearTimeout(ctx.outbox.configTimer);
  ctx.outbox.configTimer = null;
  const ds = dashboards(ctx.sessions);
  if (ds.length === 0) return;
  broadcast(ctx, ds, JSON.stringify(configMessage(ctx)));
}

/** Carries out one coordinator output: pause/resume to cameras (by slot), events, poses. */
export function applyOutput(ctx: HubContext, out: CoordOutput | void): void {
  if (!out) return;
  for (const c of out.commands) {
    const device = ctx.slots.ownerOf(c.cameraId);
    const s = device ? ctx.sessions.cameras.get(device) : undefined;
    if (s && s.ws.readyState === s.ws.OPEN) s.ws.send(JSON.stringify(c.message));
  }
  for (const e of out.events) logEvent(ctx, e);
  if (out.poses.length) publishPoses(ctx, out.poses, ctx.now());
  if (out.commands.length || out.events.length) markCamerasDirty(ctx);
}

/** Runs a coordinator call; a throw is logged and counted, never allowed to reach the socket handler. */
export function coord(ctx: HubContext, what: string, f: () => CoordOutput | void): void {
  try {
    applyOutput(ctx, f());
  } catch (err) {
    ctx.stats.internalErrors++;
    ctx.log.error(`coordinator ${what} failed: ${errorText(err)}`);
  }
}
