import { X509Certificate, randomUUID } from 'node:crypto';
import { createServer as createHttpServer, type IncomingMessage, type Server } from 'node:http';
import { createServer as createHttpsServer } from 'node:https';
import type { AddressInfo } from 'node:net';
import type { Duplex } from 'node:stream';
import { WebSocketServer, type WebSocket } from 'ws';
import {
  DetectorSettings, HubSettings, PROTOCOL_VERSION, detectionsProblem, errorMessage, isAdminMessage, parseMessage, poseProblem, statusProblem, withDefaults,
  type CameraInfo, type CameraToHub, type Calibration, type Config, type ConsumerToHub, type ErrorCode, type GridConfig,
  type HandoffEvent, type HubSettings as HubSettingsT, type Pose, type Pose3, type Role, type SlotInfo, type Status, type Welcome, type WorldFrame,
} from '@roundel/protocol';
import { ensureCertificates, loadUserCertificate, type TlsMaterial } from './certs.ts';
import { createCoordinator, slotPoses, type CoordOutput, type CoordinatorInit, type CoordinatorPort } from './coord/port.ts';
import { handleRequest, requestToken } from './http-routes.ts';
import { hubUrls, lanIPv4 } from './lan.ts';
import { RateLimiter } from './limits.ts';
import { createLogger, type Logger } from './log.ts';
import { resolveHubOptions, type HubOptions, type ResolvedHubOptions } from './options.ts';
import { FILES, loadState, type PersistedState } from './persisted.ts';
import { RosbridgeEndpoint } from './rosbridge.ts';
import { FoxgloveEndpoint } from './foxglove/endpoint.ts';
import { SlotTable, gridSlotIds, slotOffsetM } from './slots.ts';
import { idSettingsProblem } from './detector-settings.ts';
import { JsonStore } from './store.ts';
import { joinToken, randomToken, secretDigest, tokenEquals } from './tokens.ts';
import { CameraBudget } from './camera-budget.ts';
import { closeUnfinishedConnections } from './connection-timeouts.ts';
import { recoverRecordings } from './recording-recovery.ts';
import { resolveWorldFrame } from './world-frame.ts';
import { Recorder } from './coord/index.ts';
import { CameraClocks, DeviceReports, JoinRejections, lastPongProblem } from './camera-health.ts';
import { join as joinPath } from 'node:path';

export interface CreateHubOptions extends HubOptions {
  /** Replaces the coordinator (tests); default: server/src/coord's Coordinator. */
  coordinator?: (init: CoordinatorInit) => CoordinatorPort;
}

/** Counters for tests and the bench. */
export interface HubStats {
  connections: number;
  messagesIn: number;
  errorsSent: Partial<Record<ErrorCode, number>>;
  posesSent: number;
  droppedPoses: number;
  internalErrors: number;
  /** Poses withheld at the output because a number was not finite or not plausible (each logged as an error). */
  guardedPoses: number;
  /** Camera frames refused as physically implausible (badMessage). */
  implausibleFrames: number;
  /** Camera frames dropped unprocessed because their camera was over its time budget. */
  overBudgetFrames: number;
  /** Targets dropped from frames with more than detector.maxTargets. */
  trimmedTargets: number;
}

export interface Hub {
  /** Port actually bound (useful with port 0). */
  readonly port: number;
  /** Base URL on loopback, e.g. https://127.0.0.1:8443. */
  readonly url: string;
  readonly wsUrl: string;
  readonly rosbridgeUrl: string;
  /** Foxglove WebSocket (foxglove.websocket.v1) URL; add ?token=<read token>. */
  readonly foxgloveUrl: string;
  /** Base URLs for other devices (LAN addresses, then localhost). */
  readonly lanUrls: string[];
  readonly adminToken: string;
  readonly readToken: string;
  readonly dataDir: string;
  /** PEM of the local CA (null with --cert/--key or tls: false). */
  readonly caCert: string | null;
  readonly tls: boolean;
  /** Signed join token of a slot ('any' = whichever slot is free). */
  joinToken(slot: string): string;
  /** Camera join URL for a slot on a base URL (default: the first LAN URL). */
  joinUrl(slot: string, baseUrl?: string): string;
  /** Dashboard URL with the admin token. */
  adminUrl(baseUrl?: string): string;
  readonly stats: HubStats;
  /** Files that were corrupt at start-up, where they were moved and whether their backup replaced them. */
  readonly corruptFiles: { name: string; movedTo: string; reason: string; restoredFrom?: string }[];
  /** Recordings interrupted by a crash and repaired at start-up. */
  readonly recoveredRecordings: { name: string; messages: number; csvRows: number | null }[];
  close(): Promise<void>;
}

interface Session {
  id: string;
  ws: WebSocket;
  role: Role | null;
  admin: boolean;
  deviceId: string | null;
  slot: string | null;
  limiter: RateLimiter | null;
  helloTimer: NodeJS.Timeout | null;
  /** Consumers authenticated with the read token (closed when it is rotated). */
  viaReadToken: boolean;
  /** Cameras: their share of the hub's time. */
  budget: CameraBudget | null;
  /** Cameras before a full clock sample: hub receive − camera send time of the first accepted frame or ping, ms. */
  sendOffsetMs: number | null;
  /** Consumers: which targets' poses, and which streams. */
  targets: 'all' | Set<string>;
  /** The subscribed target ids, sorted and joined: consumers with the same key share one serialised message. */
  targetsKey: string;
  streams: Set<'poses' | 'cameras' | 'events'>;
  closing: boolean;
}

interface CameraRuntime {
  deviceId: string;
  name?: string;
  status: Status | null;
  targetsInView: number;
  lastSeenMs: number | null;
}

const MAX_EVENTS = 500;
/** Pending poses are sent at the latest this long after the first of them, even while the event loop is busy. */
const FLUSH_AFTER_MS = 2;
/** `config` after camera joins and leaves is sent this long after the first of a burst. */
const CONFIG_DEBOUNCE_MS = 50;
/** slots.json after camera joins is written this long after the first of a burst. */
const SLOTS_SAVE_DELAY_MS = 200;
const HEARTBEAT_MS = 15_000;
/** Camera messages up to this size (ping, status) are handled even while the camera is over its time budget. */
const BUDGET_EXEMPT_BYTES = 4096;
/** Generous JSON size of one detected target (a real one is ~300 bytes): frames beyond maxTargets of these are dropped unread. */
const BYTES_PER_TARGET = 1024;

function errorText(err: unknown): string {
  return err instanceof Error ? err.message : String(err);
}

/** Starts a hub: HTTPS (or HTTP with tls: false) + WebSocket endpoints on one port. */
export async function createHub(options: CreateHubOptions = {}): Promise<Hub> {
  const o: ResolvedHubOptions = resolveHubOptions(options);
  const log: Logger = o.logger ?? createLogger(o.logLevel);
  const now = o.now;
  const store = new JsonStore(o.dataDir, log);
  const state: PersistedState = loadState(store, log);
  const adminToken = o.adminToken ?? state.tokens.adminToken;
  let readToken = o.readToken ?? state.tokens.readToken;
  const joinSecret = state.tokens.joinSecret;
  /** Join tokens by slot (an HMAC each; a slot's changes only when it is rotated). */
  const joinTokens = new Map<string, string>();
  const slotJoinToken = (slot: string): string => {
    let t = joinTokens.get(slot);
    if (t === undefined) {
      t = joinToken(joinSecret, slot, state.tokens.joinRotations?.[slot] ?? 0);
      if (joinTokens.size < 20_000) joinTokens.set(slot, t);
    }
    return t;
  };
  const recordingsDir = joinPath(o.dataDir, 'recordings');
  const recoveredRecordings = await recoverRecordings(recordingsDir, log);

  let tlsMaterial: TlsMaterial | null = null;
  if (o.tls) {
    tlsMaterial = o.certFile && o.keyFile ? loadUserCertificate(o.certFile, o.keyFile) : await ensureCertificates(o.dataDir, lanIPv4(), log);
  }
  const caFingerprint = tlsMaterial?.caCert ? new X509Certificate(tlsMaterial.caCert).fingerprint256 : null;

  const slots = new SlotTable(state.grid, state.slots);
  const makeCoordinator = options.coordinator ?? createCoordinator;
  // Automatic registration (wanding) is a stage of the coordinator; these are the hub's parts of it.
  const coordinator = makeCoordinator({
    grid: state.grid, registrations: state.registrations, settings: state.settings, now,
    registration: {
      grid: () => state.grid,
      registrations: () => state.registrations,
      worldTransform: () => state.worldFrame.transform,
      cameraSlots: () => [...cameraSessions.values()].flatMap((cs) => (cs.slot ? [cs.slot] : [])),
      broadcast: (m) => { for (const d of dashboards()) sendJson(d, m); },
      resumeAll: (reason) => { for (const cs of cameraSessions.values()) sendJson(cs, { type: 'resume', reason }); },
      store: (poses) => {
        Object.assign(state.registrations, poses);
        coordinator.setGrid(state.grid, state.registrations);
        save('registrations');
        broadcastConfig();
      },
    },
  });
  if (state.worldFrame.transform) {
    try {
      coordinator.setWorldFrame(state.worldFrame);
    } catch (err) {
      log.error(`stored world frame rejected by the coordinator (${errorText(err)}); using the origin camera's footprint`);
    }
  }

  const sessions = new Set<Session>();
  /** Live camera session by deviceId. */
  const cameraSessions = new Map<string, Session>();
  const cameraRuntime = new Map<string, CameraRuntime>();
  const events: HandoffEvent[] = [];
  const stats: HubStats = {
    connections: 0, messagesIn: 0, errorsSent: {}, posesSent: 0, droppedPoses: 0, internalErrors: 0,
    guardedPoses: 0, implausibleFrames: 0, overBudgetFrames: 0, trimmedTargets: 0,
  };
  let lastGuardLogMs = -Infinity;
  const recording = { active: false, formats: [] as ('csv' | 'mcap')[], path: undefined as string | undefined, recorder: null as Recorder | null, stateMs: -Infinity };
  const startedMs = now();
  /** Device reports, four-timestamp clock estimates and refused joins, for the dashboard (server/src/camera-health.ts). */
  const clocks = new CameraClocks();
  const deviceReports = new DeviceReports();
  const rejections = new JoinRejections();

  const lastSaved = new Map<string, string>();
  /** Writes one data file now, unless it holds exactly this content already. */
  const save = (key: keyof typeof FILES) => {
    try {
      const text = JSON.stringify(state[key]);
      if (lastSaved.get(key) === text) return;
      store.save(FILES[key], state[key]);
      lastSaved.set(key, text);
    } catch (err) {
      log.error(`could not save ${FILES[key]}: ${errorText(err)}`);
    }
  };
  const pendingSaves = new Set<keyof typeof FILES>();
  let saveTimer: NodeJS.Timeout | null = null;
  /** Coalesces frequent, unimportant writes (last-seen times) into one per second. */
  let stopped = false;
  let saveDuePerf = Infinity;
  const saveSoon = (key: keyof typeof FILES, delayMs = 1000) => {
    if (stopped) return;
    pendingSaves.add(key);
    const due = performance.now() + delayMs;
    if (saveTimer && due >= saveDuePerf) return;
    if (saveTimer) clearTimeout(saveTimer);
    saveDuePerf = due;
    saveTimer = setTimeout(flushSaves, delayMs);
  };
  const flushSaves = () => {
    if (saveTimer) clearTimeout(saveTimer);
    saveTimer = null;
    saveDuePerf = Infinity;
    for (const k of pendingSaves) save(k);
    pendingSaves.clear();
  };

  // ------------------------------------------------------------------ sending

  const sendJson = (s: Session, msg: unknown) => {
    // Keeps the order consumers saw before poses were coalesced: poses computed earlier go out first.
    if (pendingPoses.size > 0 && s.role !== 'camera') flushPoses();
    if (s.ws.readyState === s.ws.OPEN) s.ws.send(JSON.stringify(msg));
  };
  const sendError = (s: Session, code: ErrorCode, message: string, ref?: string) => {
    stats.errorsSent[code] = (stats.errorsSent[code] ?? 0) + 1;
    sendJson(s, errorMessage(code, message.slice(0, 2000), ref?.slice(0, 128)));
  };
  /** Sends one error, then closes: for a socket that is not (or no longer) allowed in. */
  const refuse = (s: Session, code: ErrorCode, message: string) => {
    if (s.closing) return;
    s.closing = true;
    sendError(s, code, message);
    s.ws.close(1008, code);
    setTimeout(() => s.ws.terminate(), 1000).unref();
  };
  const ack = (s: Session, ref: string, requestId?: string) => sendJson(s, requestId === undefined ? { type: 'ack', ref } : { type: 'ack', ref, requestId });

  /** Authenticated dashboards and robots (kept apart so publishing does not walk every camera). */
  const consumerSessions = new Set<Session>();
  const dashboards = () => [...consumerSessions].filter((s) => s.role === 'dashboard');


  // Poses are coalesced: each coordinator output marks its targets pending, and one `poses` message per consumer
  // carries every pending target at the end of the event-loop turn (setImmediate), or sooner when it has waited
  // FLUSH_AFTER_MS, when a target would be overwritten before being sent, or before any other message to a consumer.
  const pendingPoses = new Map<string, Pose>();
  let pendingSincePerf = 0;
  let flushImmediate: NodeJS.Immediate | null = null;

  /** The output assertion: a pose with a non-finite or absurd number is withheld from every output, counted and logged. */
  function guardPoses(poses: Pose[], nowMs: number): Pose[] {
    let out: Pose[] | null = null;
    for (let i = 0; i < poses.length; i++) {
      const problem = poseProblem(poses[i], nowMs);
      if (problem === null) {
        out?.push(poses[i]);
        continue;
      }
      out ??= poses.slice(0, i);
      stats.guardedPoses++;
      if (nowMs - lastGuardLogMs >= 1000) {
        lastGuardLogMs = nowMs;
        log.error(`withheld a pose the coordinator produced (${problem}); ${stats.guardedPoses} withheld so far`);
      }
    }
    return out ?? poses;
  }

  function publishPoses(computed: Pose[], timeMs: number): void {
    const poses = guardPoses(computed, timeMs);
    if (poses.length === 0) return;
    // Not before start() has resolved: the MCAP channels are registered by then.
    if (recording.active && recording.recorder) {
      recording.recorder.record(timeMs, poses);
      // Camera states, footprints and transforms go into the MCAP twice a second, as the live Foxglove endpoint sends them.
      if (timeMs - recording.stateMs >= 500) {
        recording.stateMs = timeMs;
        recording.recorder.recordState(timeMs, cameraInfos());
      }
    }
    for (const p of poses) {
      // Every estimate is sent: a second one for the same target first flushes the one waiting.
      if (pendingPoses.has(p.targetId)) flushPoses();
      if (pendingPoses.size === 0) pendingSincePerf = performance.now();
      pendingPoses.set(p.targetId, p);
    }
    if (performance.now() - pendingSincePerf >= FLUSH_AFTER_MS) flushPoses();
    else flushImmediate ??= setImmediate(flushPoses);
  }

  /** Sends the pending poses: serialised once per distinct subscription, not once per consumer. */
  function flushPoses(): void {
    if (flushImmediate) clearImmediate(flushImmediate);
    flushImmediate = null;
    if (pendingPoses.size === 0) return;
    const poses = [...pendingPoses.values()];
    pendingPoses.clear();
    const timeMs = now();
    const jsonByKey = new Map<string, string | null>();
    for (const s of consumerSessions) {
      if (!s.streams.has('poses')) continue;
      if (s.ws.bufferedAmount > o.maxBufferedBytes) {
        stats.droppedPoses++;
        continue;
      }
      const key = s.targets === 'all' ? '*' : s.targetsKey;
      let json = jsonByKey.get(key);
      if (json === undefined) {
        const wanted = s.targets;
        const mine = wanted === 'all' ? poses : poses.filter((p) => wanted.has(p.targetId));
        json = mine.length === 0 ? null : JSON.stringify({ type: 'poses', timeMs, targets: mine });
        jsonByKey.set(key, json);
      }
      if (json === null) continue;
      s.ws.send(json);
      stats.posesSent++;
    }
    rosbridge.publish(poses, timeMs);
    foxglove.publishPoses(poses, timeMs);
  }

  function logEvent(e: HandoffEvent): void {
    events.push(e);
    if (events.length > MAX_EVENTS) events.splice(0, events.length - MAX_EVENTS);
    const json = JSON.stringify({ type: 'event', event: e });
    flushPoses();
    foxglove.publishEvent(e);
    if (recording.active) recording.recorder?.recordEvent(e);
    for (const s of consumerSessions) if (s.role === 'dashboard' && s.streams.has('events') && s.ws.readyState === s.ws.OPEN) s.ws.send(json);
  }

  function applyOutput(out: CoordOutput | void): void {
    if (!out) return;
    for (const c of out.commands) {
      const device = slots.ownerOf(c.cameraId);
      const s = device ? cameraSessions.get(device) : undefined;
      if (s) sendJson(s, c.message);
    }
    for (const e of out.events) logEvent(e);
    if (out.poses.length) publishPoses(out.poses, now());
    if (out.commands.length || out.events.length) markCamerasDirty();
  }

  /** Runs a coordinator call; a throw is logged and counted, never allowed to reach the socket handler. */
  function coord<T extends CoordOutput | void>(what: string, f: () => T): void {
    try {
      applyOutput(f());
    } catch (err) {
      stats.internalErrors++;
      log.error(`coordinator ${what} failed: ${errorText(err)}`);
    }
  }

  // ------------------------------------------------------------------ state snapshots

  const currentSlotPoses = (): Map<string, Pose3> => {
    const base = slotPoses(state.grid, state.registrations);
    const out = new Map<string, Pose3>();
    for (const slot of base.keys()) {
      const p = coordinator.slotPose(slot);
      if (p) out.set(slot, { R: [...p.R], t: [p.t[0], p.t[1], p.t[2]] });
    }
    return out;
  };

  function latestCalibration(deviceId: string, resolution?: { width: number; height: number }): Calibration | null {
    const per = state.calibrations[deviceId];
    if (!per) return null;
    if (resolution) return per[`${resolution.width}x${resolution.height}`] ?? null;
    const all = Object.values(per).sort((a, b) => (a.createdAt < b.createdAt ? 1 : -1));
    return all[0] ?? null;
  }

  function cameraInfos(): CameraInfo[] {
    const poses = currentSlotPoses();
    const ids = new Set<string>([...slots.assignments.keys(), ...cameraSessions.keys()]);
    const coordStates = coordinator.cameraStates();
    const lags = coordinator.cameraLags();
    return [...ids].sort().map((deviceId) => {
      const rt = cameraRuntime.get(deviceId);
      const slot = slots.slotOf(deviceId);
      const connected = cameraSessions.has(deviceId);
      const calibration = latestCalibration(deviceId, rt?.status?.resolution);
      const info: CameraInfo = {
        deviceId,
        slot,
        state: !connected ? 'offline' : (slot && coordStates.get(slot)) || rt?.status?.state || 'searching',
        connected,
        calibration,
        worldFromCamera: slot ? poses.get(slot) ?? null : null,
        targetsInView: rt?.targetsInView ?? 0,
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
      const report = deviceReports.get(deviceId);
      if (report) info.deviceReport = report;
      const clock = clocks.info(deviceId);
      if (clock) info.clock = clock;
      const lag = slot ? lags.get(slot) : undefined;
      if (lag) info.lag = lag;
      if (calibration === null && rt?.status && state.calibrations[deviceId] && Object.keys(state.calibrations[deviceId]).length > 0) info.calibrationLost = true;
      return info;
    });
  }

  function camerasMessage(): { type: 'cameras'; timeMs: number; cameras: CameraInfo[]; rejected?: ReturnType<JoinRejections['recent']> } {
    const rejected = rejections.recent(now());
    return rejected.length ? { type: 'cameras', timeMs: now(), cameras: cameraInfos(), rejected } : { type: 'cameras', timeMs: now(), cameras: cameraInfos() };
  }

  let camerasDirty = false;
  let camerasTimer: NodeJS.Timeout | null = null;
  /** Sends `cameras` to dashboards at most 5 times a second. */
  function markCamerasDirty(): void {
    camerasDirty = true;
    if (camerasTimer) return;
    camerasTimer = setTimeout(() => {
      camerasTimer = null;
      if (!camerasDirty) return;
      camerasDirty = false;
      const ds = dashboards().filter((s) => s.streams.has('cameras'));
      if (ds.length === 0) return;
      const json = JSON.stringify(camerasMessage());
      flushPoses();
      for (const s of ds) if (s.ws.readyState === s.ws.OPEN) s.ws.send(json);
    }, 200);
  }

  function lanBase(): string {
    return (o.tls ? hubUrls('https', o.host, boundPort) : hubUrls('http', o.host, boundPort))[0];
  }

  function joinUrlFor(slot: string, base?: string): string {
    const b = (base ?? lanBase()).replace(/\/$/, '');
    const q = slot === 'any' ? `token=${slotJoinToken('any')}` : `slot=${slot}&token=${slotJoinToken(slot)}`;
    return `${b}/camera/?${q}`;
  }

  function configMessage(): Config {
    const poses = currentSlotPoses();
    const base = lanBase();
    const slotInfos: SlotInfo[] = gridSlotIds(state.grid).map((slot) => ({
      slot,
      offsetM: slotOffsetM(state.grid, slot),
      worldFromCamera: poses.get(slot) ?? null,
      deviceId: slots.ownerOf(slot),
      joinUrl: joinUrlFor(slot, base),
    }));
    const rec: Config['recording'] = { active: recording.active, formats: recording.formats };
    if (recording.path) rec.path = recording.path;
    return { type: 'config', grid: state.grid, slots: slotInfos, worldFrame: state.worldFrame, settings: state.settings, recording: rec, readToken };
  }

  let configTimer: NodeJS.Timeout | null = null;
  /** Joins and leaves come in bursts (a room of phones starting): one `config` for the burst, CONFIG_DEBOUNCE_MS after its first. */
  function broadcastConfigSoon(): void {
    // `closed` is set by hub.close(); sockets closing after that need no config.
    if (stopped || closed) return;
    configTimer ??= setTimeout(broadcastConfig, CONFIG_DEBOUNCE_MS);
  }

  function broadcastConfig(): void {
    if (configTimer) clearTimeout(configTimer);
    configTimer = null;
    const ds = dashboards();
    if (ds.length === 0) return;
    const json = JSON.stringify(configMessage());
    flushPoses();
    for (const s of ds) if (s.ws.readyState === s.ws.OPEN) s.ws.send(json);
  }

  const cameraSettings = () => ({ detector: state.settings.detector, handoff: state.settings.handoff });

  // ------------------------------------------------------------------ hello

  function onHello(s: Session, hello: Extract<CameraToHub, { type: 'hello' }>): void {
    if (s.helloTimer) clearTimeout(s.helloTimer);
    s.helloTimer = null;
    const base: Omit<Welcome, 'role'> = { type: 'welcome', protocolVersion: PROTOCOL_VERSION, sessionId: s.id, serverTimeMs: now() };
    const isAdmin = tokenEquals(hello.token, adminToken);
    if (hello.role === 'dashboard') {
      if (!isAdmin) return refuse(s, 'badToken', 'the dashboard needs the admin token');
      s.role = 'dashboard';
      s.admin = true;
      s.streams = new Set(['poses', 'cameras', 'events']);
      s.limiter = new RateLimiter(o.consumerRatePerS, now());
      consumerSessions.add(s);
      sendJson(s, { ...base, role: 'dashboard' });
      sendJson(s, configMessage());
      sendJson(s, camerasMessage());
      for (const e of events.slice(-100)) sendJson(s, { type: 'event', event: e });
      return;
    }
    if (hello.role === 'robot') {
      if (!isAdmin && !tokenEquals(hello.token, readToken)) return refuse(s, 'badToken', 'a robot needs the read token (or the admin token)');
      s.role = 'robot';
      s.admin = isAdmin;
      s.viaReadToken = !isAdmin;
      s.streams = new Set(['poses']);
      s.limiter = new RateLimiter(o.consumerRatePerS, now());
      consumerSessions.add(s);
      sendJson(s, { ...base, role: 'robot' });
      return;
    }
    // camera
    const slotToken = hello.slot !== undefined && tokenEquals(hello.token, slotJoinToken(hello.slot));
    const anyToken = tokenEquals(hello.token, slotJoinToken('any'));
    if (!isAdmin && !slotToken && !anyToken) {
      return refuse(s, 'badToken', hello.slot ? `the token is not the join token of slot ${hello.slot}` : 'a camera needs a join token (scan a join QR code on the dashboard)');
    }
    const deviceId = hello.deviceId ?? `anonymous-${s.id}`;
    // A deviceId proves nothing by itself: a known device must show the secret it got at its first join.
    const known = hello.deviceId !== undefined ? state.devices[deviceId]?.secretSha256 : undefined;
    const secretOk = known !== undefined && hello.deviceSecret !== undefined && tokenEquals(secretDigest(hello.deviceSecret), known);
    if (known !== undefined && !secretOk && !isAdmin) {
      const message = `deviceId ${deviceId.slice(0, 64)} belongs to a phone that joined before, and this hello ${hello.deviceSecret === undefined ? 'has no' : 'has the wrong'} deviceSecret; ` +
        'that phone keeps its slot (a phone that lost its storage joins again with a new deviceId)';
      rejections.add({ deviceId, slot: hello.slot, name: hello.name, code: 'badDeviceSecret', message, timeMs: now(), heldBy: hello.slot ? slots.ownerOf(hello.slot) : undefined });
      markCamerasDirty();
      return refuse(s, 'badDeviceSecret', message);
    }
    let newSecret: string | undefined;
    let secretSha256 = known;
    if (hello.deviceId !== undefined && known === undefined) {
      // First join of this deviceId (or the hub lost devices.json): adopt the secret the phone shows, or give it one.
      if (hello.deviceSecret !== undefined) secretSha256 = secretDigest(hello.deviceSecret);
      else {
        newSecret = randomToken(24);
        secretSha256 = secretDigest(newSecret);
      }
    }
    const old = cameraSessions.get(deviceId);
    if (old && old !== s) {
      // The same phone reconnected before its old socket timed out: the new connection wins.
      leaveCamera(old);
      old.closing = true;
      old.ws.close(4000, 'replaced by a newer connection of the same device');
    }
    const joined = slots.join(deviceId, hello.slot, isAdmin);
    if (!joined.ok) {
      rejections.add({ deviceId, slot: hello.slot, name: hello.name, code: joined.code, message: joined.message, timeMs: now(), heldBy: hello.slot ? slots.ownerOf(hello.slot) : undefined });
      markCamerasDirty();
      return refuse(s, joined.code, joined.message);
    }
    rejections.clear(deviceId);
    // A device that lost its slot to a forced join gets another one.
    for (const [d, other] of cameraSessions) {
      if (d !== deviceId && slots.slotOf(d) === null) reassign(other);
    }
    s.role = 'camera';
    s.admin = isAdmin;
    s.deviceId = deviceId;
    s.slot = joined.slot;
    s.limiter = new RateLimiter(o.cameraRatePerS, now());
    s.budget = new CameraBudget(o.cameraBudgetMsPerS);
    cameraSessions.set(deviceId, s);
    cameraRuntime.set(deviceId, { deviceId, name: hello.name, status: null, targetsInView: 0, lastSeenMs: now() });
    state.devices[deviceId] = { name: hello.name ?? state.devices[deviceId]?.name, lastSeenMs: now() };
    if (secretSha256 !== undefined) state.devices[deviceId].secretSha256 = secretSha256;
    state.slots = slots.toJSON();
    saveSoon('slots', SLOTS_SAVE_DELAY_MS);
    if (secretSha256 !== known) save('devices');
    else saveSoon('devices');
    const welcome: Welcome = { ...base, role: 'camera', slot: joined.slot, settings: cameraSettings() };
    if (newSecret !== undefined) welcome.deviceSecret = newSecret;
    const cal = latestCalibration(deviceId);
    if (cal) welcome.calibration = cal;
    sendJson(s, welcome);
    log.info(`camera ${deviceId} joined slot ${joined.slot}${joined.previous && joined.previous !== joined.slot ? ` (was ${joined.previous})` : ''}`);
    coord('onCameraJoin', () => coordinator.onCameraJoin(joined.slot, { deviceId, calibration: cal }, now()));
    broadcastConfigSoon();
    markCamerasDirty();
  }

  /** Gives a connected camera a new slot after it lost its own (grid change or forced join). */
  function reassign(s: Session): void {
    if (!s.deviceId) return;
    const oldSlot = s.slot;
    if (oldSlot) coord('onCameraLeave', () => coordinator.onCameraLeave(oldSlot, now()));
    const r = slots.join(s.deviceId, undefined);
    if (!r.ok) {
      s.slot = null;
      cameraSessions.delete(s.deviceId);
      slots.leave(s.deviceId);
      return refuse(s, r.code, `${r.message}; this camera lost its slot ${oldSlot ?? ''}`);
    }
    s.slot = r.slot;
    sendJson(s, { type: 'slotAssigned', slot: r.slot, worldFromCamera: currentSlotPoses().get(r.slot) ?? null });
    coord('onCameraJoin', () => coordinator.onCameraJoin(r.slot, { deviceId: s.deviceId as string, calibration: latestCalibration(s.deviceId as string) }, now()));
  }

  function leaveCamera(s: Session): void {
    if (s.role !== 'camera' || !s.deviceId) return;
    if (cameraSessions.get(s.deviceId) !== s) return;
    cameraSessions.delete(s.deviceId);
    slots.leave(s.deviceId);
    state.devices[s.deviceId] = { ...state.devices[s.deviceId], lastSeenMs: now() };
    saveSoon('devices');
    const slot = s.slot;
    if (slot) {
      coord('onCameraLeave', () => coordinator.onCameraLeave(slot, now()));
    }
    broadcastConfigSoon();
    markCamerasDirty();
  }

  // ------------------------------------------------------------------ camera messages

  /**
   * Before a camera's first full clock sample, its send times (capture + processing, ping times) must keep the offset
   * to the hub clock its first accepted message showed, within ±captureWindowMs: one frame dated far ahead or behind
   * would otherwise shift the coordinator's one-way clock estimate and every later pose's time and latency.
   */
  function sendTimeProblem(s: Session, deviceId: string, field: string, sendMs: number, receiveMs: number, shown = sendMs): string | null {
    const l = o.plausibility;
    if (!(Math.abs(sendMs - receiveMs) <= l.maxClockSkewMs)) return `${field}: ${shown} is more than ${l.maxClockSkewMs} ms from the hub clock (${receiveMs})`;
    if (clocks.info(deviceId)) return null;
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

  function onCameraMessage(s: Session, m: CameraToHub, receiveMs: number): void {
    const deviceId = s.deviceId as string;
    const rt = cameraRuntime.get(deviceId);
    if (rt) rt.lastSeenMs = receiveMs;
    switch (m.type) {
      case 'hello':
        return sendError(s, 'duplicateHello', 'this connection is already authenticated; hello ignored', 'hello');
      case 'ping': {
        sendJson(s, { type: 'pong', clientTimeMs: m.clientTimeMs, serverTimeMs: now() });
        const pingProblem = sendTimeProblem(s, deviceId, 'ping: clientTimeMs', m.clientTimeMs, receiveMs);
        if (pingProblem) return sendError(s, 'badMessage', `${pingProblem}; not used for clock sync`, 'ping');
        if (m.lastPong && !(Math.abs(m.lastPong.clientSendMs - receiveMs) <= o.plausibility.maxClockSkewMs)) {
          return sendError(s, 'badMessage', `ping: lastPong.clientSendMs ${m.lastPong.clientSendMs} is more than ${o.plausibility.maxClockSkewMs} ms from the hub clock`, 'ping');
        }
        const slot = s.slot;
        if (slot) coord('onPing', () => coordinator.onPing(slot, m.clientTimeMs, receiveMs));
        if (m.lastPong) {
          const problem = lastPongProblem(m.lastPong, receiveMs);
          if (problem) return sendError(s, 'badMessage', `ping: ${problem}`, 'ping');
          const lp = m.lastPong;
          clocks.add(deviceId, lp);
          if (slot) coord('onClockSample', () => coordinator.onClockSample(slot, { clientSendMs: lp.clientSendMs, serverReceiveMs: lp.serverTimeMs, serverSendMs: lp.serverTimeMs, clientReceiveMs: lp.clientReceiveMs }));
        }
        return;
      }
      case 'detections': {
        let d = m;
        const problem = detectionsProblem(d, receiveMs, clocks.info(deviceId)?.offsetMs ?? null, o.plausibility) ??
          sendTimeProblem(s, deviceId, 'captureTimeMs', d.captureTimeMs + d.processingMs, receiveMs, d.captureTimeMs);
        if (problem) {
          stats.implausibleFrames++;
          return sendError(s, 'badMessage', `detections: ${problem}; frame ${d.frameId} ignored`, 'detections');
        }
        const cap = state.settings.detector.maxTargets;
        if (d.targets.length > cap) {
          const kept = [...d.targets].sort((a, b) => b.score - a.score).slice(0, cap);
          stats.trimmedTargets += d.targets.length - cap;
          if (s.budget?.shouldTell(performance.now())) {
            sendError(s, 'overBudget', `detections: frame ${d.frameId} has ${d.targets.length} targets; the hub uses the ${cap} best scored (detector.maxTargets = ${cap})`, 'detections');
          }
          d = { ...d, targets: kept };
        }
        if (rt) rt.targetsInView = d.targets.length;
        const slot = s.slot;
        if (!slot) return;
        coord('onDetections', () => coordinator.onDetections(slot, d, receiveMs));
        return;
      }
      case 'status': {
        const problem = statusProblem(m);
        if (problem) return sendError(s, 'badMessage', `status: ${problem}`, 'status');
        if (rt) {
          const changed = rt.status?.state !== m.state;
          const resized = rt.status?.resolution.width !== m.resolution.width || rt.status?.resolution.height !== m.resolution.height;
          rt.status = m;
          if (changed) markCamerasDirty();
          // A new stream size: hand the coordinator the calibration made at that size (or none).
          if (resized && s.slot) {
            const slot = s.slot;
            coord('setCalibration', () => coordinator.setCalibration(slot, latestCalibration(deviceId, m.resolution)));
          }
        }
        if (s.slot) {
          const slot = s.slot;
          coord('onStatus', () => coordinator.onStatus(slot, m, receiveMs));
        }
        return;
      }
      case 'calibration': {
        const c = m.calibration;
        if (c.cx < 0 || c.cx > c.width || c.cy < 0 || c.cy > c.height) {
          return sendError(s, 'badCalibration', `principal point (${c.cx}, ${c.cy}) lies outside the ${c.width}×${c.height} frame`, 'calibration');
        }
        const res = rt?.status?.resolution;
        if (res && (res.width !== c.width || res.height !== c.height) && (res.width !== c.height || res.height !== c.width)) {
          return sendError(s, 'badCalibration', `calibration is for ${c.width}×${c.height} but the camera streams ${res.width}×${res.height}`, 'calibration');
        }
        state.calibrations[deviceId] = { ...state.calibrations[deviceId], [`${c.width}x${c.height}`]: c };
        save('calibrations');
        ack(s, 'calibration');
        if (s.slot) {
          const slot = s.slot;
          coord('setCalibration', () => coordinator.setCalibration(slot, c));
        }
        markCamerasDirty();
        return;
      }
      case 'deviceReport': {
        const problem = m.results.map((r) => statusProblem({ fps: r.fps, msPerFrame: r.msPerFrame })).find((x) => x !== null);
        if (problem) return sendError(s, 'badMessage', `deviceReport: ${problem}`, 'deviceReport');
        deviceReports.set(deviceId, m, receiveMs);
        markCamerasDirty();
        return ack(s, 'deviceReport');
      }
    }
  }

  // ------------------------------------------------------------------ consumer messages

  function onConsumerMessage(s: Session, m: ConsumerToHub): void {
    if (m.type === 'hello') return sendError(s, 'duplicateHello', 'this connection is already authenticated; hello ignored', 'hello');
    if (isAdminMessage(m) && !s.admin) return sendError(s, 'forbidden', `"${m.type}" needs the admin token; this connection is a ${s.role}`, m.type);
    switch (m.type) {
      case 'ping':
        return sendJson(s, { type: 'pong', clientTimeMs: m.clientTimeMs, serverTimeMs: now() });
      case 'subscribe':
        s.targets = m.targets === 'all' ? 'all' : new Set(m.targets);
        s.targetsKey = s.targets === 'all' ? '*' : JSON.stringify([...s.targets].sort());
        if (m.streams) s.streams = new Set(s.role === 'dashboard' ? m.streams : m.streams.filter((x) => x === 'poses'));
        return ack(s, 'subscribe');
      case 'setGrid':
        return setGrid(s, m.grid, m.requestId);
      case 'moveCamera': {
        const r = slots.move(m.deviceId, m.slot);
        if (!r.ok) return sendError(s, r.code, r.message, 'moveCamera');
        state.slots = slots.toJSON();
        save('slots');
        // The coordinator names cameras by slot: every moved camera leaves its old slot before any joins a new one.
        const live = r.moved.map((mv) => ({ mv, cs: cameraSessions.get(mv.deviceId) })).filter((x) => x.cs !== undefined) as { mv: { deviceId: string; slot: string | null }; cs: Session }[];
        for (const { cs } of live) {
          const oldSlot = cs.slot;
          if (oldSlot) coord('onCameraLeave', () => coordinator.onCameraLeave(oldSlot, now()));
          cs.slot = null;
        }
        for (const { mv, cs } of live) {
          if (mv.slot === null) {
            reassign(cs);
            continue;
          }
          const slot = mv.slot;
          cs.slot = slot;
          sendJson(cs, { type: 'slotAssigned', slot, worldFromCamera: currentSlotPoses().get(slot) ?? null });
          coord('onCameraJoin', () => coordinator.onCameraJoin(slot, { deviceId: mv.deviceId, calibration: latestCalibration(mv.deviceId) }, now()));
        }
        ack(s, 'moveCamera', m.requestId);
        broadcastConfig();
        markCamerasDirty();
        return;
      }
      case 'setSettings': {
        const next: HubSettingsT = {
          detector: withDefaults(state.settings.detector, m.detector),
          handoff: withDefaults(state.settings.handoff, m.handoff),
          fusion: withDefaults(state.settings.fusion, m.fusion),
        };
        const d = DetectorSettings.safeParse(next.detector);
        const all = HubSettings.safeParse(next);
        if (!d.success || !all.success) {
          return sendError(s, 'badSettings', d.success ? 'settings rejected' : `detector: ${d.error.issues.map((i) => `${i.path.join('.')}: ${i.message}`).join('; ')}`, 'setSettings');
        }
        const idProblem = idSettingsProblem(next.detector);
        if (idProblem) return sendError(s, 'badSettings', idProblem, 'setSettings');
        try {
          coordinator.setSettings(next);
        } catch (err) {
          return sendError(s, 'badSettings', errorText(err), 'setSettings');
        }
        state.settings = next;
        save('settings');
        const json = JSON.stringify({ type: 'settings', settings: cameraSettings() });
        for (const cs of cameraSessions.values()) if (cs.ws.readyState === cs.ws.OPEN) cs.ws.send(json);
        ack(s, 'setSettings', m.requestId);
        broadcastConfig();
        return;
      }
      case 'setWorldFrame':
        return setWorldFrame(s, m.worldFrame, m.requestId);
      case 'recording':
        return void onRecording(s, m.action, m.formats ?? ['csv', 'mcap'], m.requestId);
      case 'rotateJoinToken': {
        if (m.slot !== 'any' && !slots.has(m.slot)) return sendError(s, 'unknownSlot', `slot ${m.slot} is not in the grid`, 'rotateJoinToken');
        const rotations = (state.tokens.joinRotations ??= {});
        rotations[m.slot] = (rotations[m.slot] ?? 0) + 1;
        joinTokens.delete(m.slot);
        save('tokens');
        log.info(`join token of ${m.slot} rotated; its old QR code is refused from now on`);
        ack(s, 'rotateJoinToken', m.requestId);
        broadcastConfig();
        return;
      }
      case 'rotateReadToken': {
        readToken = randomToken();
        state.tokens.readToken = readToken;
        save('tokens');
        let closed = 0;
        for (const c of consumerSessions) if (c.viaReadToken) { closed++; refuse(c, 'badToken', 'the read token was revoked; connect again with the new one'); }
        for (const ws of rosReadSockets) { closed++; ws.close(1008, 'badToken: the read token was revoked'); }
        rosReadSockets.clear();
        log.info(`read token rotated: ${closed} robot and rosbridge connections holding the old one were closed${o.readToken ? ' (--read-token wins again at the next start)' : ''}`);
        ack(s, 'rotateReadToken', m.requestId);
        broadcastConfig();
        return;
      }
      case 'startRegistration':
      case 'acceptRegistration':
      case 'cancelRegistration': {
        const problem = coordinator.registrationRequest(m);
        return problem ? sendError(s, 'badMessage', problem, m.type) : ack(s, m.type, m.requestId);
      }
    }
  }

  async function onRecording(s: Session, action: 'start' | 'stop', formats: ('csv' | 'mcap')[], requestId?: string): Promise<void> {
    try {
      if (action === 'start') {
        if (recording.recorder) return sendError(s, 'recordingFailed', `already recording to ${recording.path}; stop first`, 'recording');
        const rec = new Recorder({ dir: joinPath(o.dataDir, 'recordings'), formats, now });
        recording.recorder = rec;
        const paths = await rec.start();
        recording.stateMs = -Infinity;
        recording.active = true;
        recording.formats = formats;
        recording.path = paths.mcapPath ?? paths.csvPath ?? undefined;
        log.info(`recording poses to ${[paths.csvPath, paths.mcapPath].filter(Boolean).join(' and ')}`);
      } else {
        const rec = recording.recorder;
        if (!rec) return sendError(s, 'recordingFailed', 'not recording', 'recording');
        recording.recorder = null;
        recording.active = false;
        const summary = await rec.stop();
        log.info(`recording stopped: ${summary.poses} poses in ${Math.round(summary.durationMs / 1000)} s`);
      }
      ack(s, 'recording', requestId);
      broadcastConfig();
    } catch (err) {
      recording.recorder = null;
      recording.active = false;
      sendError(s, 'recordingFailed', errorText(err), 'recording');
    }
  }

  function setGrid(s: Session, grid: GridConfig, requestId?: string): void {
    try {
      coordinator.setGrid(grid, state.registrations);
    } catch (err) {
      return sendError(s, 'badGrid', errorText(err), 'setGrid');
    }
    state.grid = grid;
    coordinator.cancelRegistration();
    slots.setGrid(grid);
    const keep = new Set(gridSlotIds(grid));
    for (const k of Object.keys(state.registrations)) if (!keep.has(k)) delete state.registrations[k];
    state.slots = slots.toJSON();
    save('grid');
    save('registrations');
    // Cameras whose slot disappeared get the next free one.
    for (const cs of cameraSessions.values()) {
      if (cs.deviceId && slots.slotOf(cs.deviceId) === null) reassign(cs);
      else if (cs.slot) sendJson(cs, { type: 'slotAssigned', slot: cs.slot, worldFromCamera: currentSlotPoses().get(cs.slot) ?? null });
    }
    state.slots = slots.toJSON();
    save('slots');
    ack(s, 'setGrid', requestId);
    broadcastConfig();
    markCamerasDirty();
  }

  function setWorldFrame(s: Session, requested: WorldFrame, requestId?: string): void {
    if (!slots.has(requested.originSlot)) return sendError(s, 'badWorldFrame', `originSlot ${requested.originSlot} is not in the grid`, 'setWorldFrame');
    const current = state.worldFrame.transform ?? { theta: 0, tx: 0, ty: 0 };
    const r = resolveWorldFrame(requested, state.grid, current, coordinator.tracks());
    if (!r.ok) return sendError(s, 'badWorldFrame', r.message, 'setWorldFrame');
    try {
      coordinator.setWorldFrame(r.worldFrame);
    } catch (err) {
      return sendError(s, 'badWorldFrame', errorText(err), 'setWorldFrame');
    }
    state.worldFrame = r.worldFrame;
    save('worldFrame');
    ack(s, 'setWorldFrame', requestId);
    broadcastConfig();
  }

  // ------------------------------------------------------------------ sockets

  function onMessage(s: Session, data: Buffer, isBinary: boolean): void {
    if (s.closing) return;
    stats.messagesIn++;
    const receiveMs = now();
    if (s.role === null) {
      // Before hello: exactly one error, then close.
      const r = parseMessage('clientToHub', isBinary ? data : data.toString('utf8'), { maxBytes: o.maxMessageBytes });
      if (!r.ok) {
        const looksLikeHello = r.ref === 'hello';
        if (r.code === 'clientTooOld' || r.code === 'serverTooOld') return refuse(s, r.code, r.message);
        if (looksLikeHello && /^token\b/.test(r.message)) return refuse(s, 'badToken', `hello: ${r.message}`);
        if (looksLikeHello) return refuse(s, 'badMessage', `hello: ${r.message}`);
        return refuse(s, 'notAuthenticated', `the first message must be a valid hello (${r.code}: ${r.message.slice(0, 200)})`);
      }
      if (r.message.type !== 'hello') return refuse(s, 'notAuthenticated', `the first message must be hello, got ${r.message.type}`);
      try {
        onHello(s, r.message);
      } catch (err) {
        stats.internalErrors++;
        log.error(`hello failed: ${errorText(err)}`);
        refuse(s, 'internal', 'the hub failed while handling hello');
      }
      return;
    }
    const verdict = (s.limiter as RateLimiter).check(receiveMs);
    if (verdict !== 'pass') {
      if (verdict === 'reply') sendError(s, 'rateLimited', `more than ${s.role === 'camera' ? o.cameraRatePerS : o.consumerRatePerS} messages per second; dropping messages`);
      else if (verdict === 'close') refuse(s, 'rateLimited', 'sustained flooding; closing the connection');
      return;
    }
    try {
      if (s.role === 'camera') {
        // Over its time budget, a camera's frames are dropped before they cost more (small messages: ping, status still pass).
        const budget = s.budget as CameraBudget;
        const startPerf = performance.now();
        if (data.length > BUDGET_EXEMPT_BYTES && budget.throttled(startPerf)) {
          stats.overBudgetFrames++;
          return;
        }
        // A frame too large to hold detector.maxTargets targets is not read at all (parsing is most of its cost).
        const maxFrameBytes = BUDGET_EXEMPT_BYTES + state.settings.detector.maxTargets * BYTES_PER_TARGET;
        if (data.length > maxFrameBytes && data.length <= o.maxMessageBytes) {
          stats.overBudgetFrames++;
          if (budget.shouldTell(startPerf)) {
            sendError(s, 'overBudget', `a ${data.length}-byte frame is larger than ${state.settings.detector.maxTargets} targets (detector.maxTargets) need (${maxFrameBytes} bytes); dropped unread`);
          }
          return;
        }
        try {
          const r = parseMessage('cameraToHub', isBinary ? data : data.toString('utf8'), { maxBytes: o.maxMessageBytes });
          if (!r.ok) return sendError(s, r.code, r.message, r.ref);
          onCameraMessage(s, r.message, receiveMs);
        } finally {
          const endPerf = performance.now();
          if (budget.spend(endPerf, endPerf - startPerf) && budget.shouldTell(endPerf)) {
            sendError(s, 'overBudget', `this camera's messages took ${Math.round(budget.usedInWindowMs)} ms of the hub's time in the last second (budget ${o.cameraBudgetMsPerS} ms/s); its frames are dropped for the rest of this second. Lower detector.maxTargets or the frame rate`);
          }
        }
      } else {
        const r = parseMessage('consumerToHub', isBinary ? data : data.toString('utf8'), { maxBytes: o.maxMessageBytes });
        if (!r.ok) return sendError(s, r.code, r.message, r.ref);
        onConsumerMessage(s, r.message);
      }
    } catch (err) {
      stats.internalErrors++;
      log.error(`handling a ${s.role} message failed: ${errorText(err)}`);
      sendError(s, 'internal', 'the hub failed while handling this message; the connection carries on');
    }
  }

  const wss = new WebSocketServer({
    noServer: true,
    // Frames up to 4× the limit are read and answered with tooLarge; beyond that ws closes the socket with 1009.
    maxPayload: Math.max(o.maxMessageBytes * 4, 1024 * 1024),
    perMessageDeflate: false,
  });
  const rosWss = new WebSocketServer({ noServer: true, maxPayload: Math.max(o.maxMessageBytes * 4, 1024 * 1024), perMessageDeflate: false });
  const rosbridge = new RosbridgeEndpoint({
    maxMessageBytes: o.maxMessageBytes,
    ratePerS: o.consumerRatePerS,
    maxBufferedBytes: o.maxBufferedBytes,
    now,
    onDroppedPose: () => stats.droppedPoses++,
  });

  const foxglove = new FoxgloveEndpoint({ now, cameras: () => cameraInfos(), maxBufferedBytes: o.maxBufferedBytes, onDroppedPose: () => stats.droppedPoses++ });
  const foxWss = new WebSocketServer({ noServer: true, maxPayload: 64 * 1024, perMessageDeflate: false, handleProtocols: foxglove.handleProtocols });
  foxWss.on('connection', (ws: WebSocket, req: IncomingMessage) => {
    stats.connections++;
    ws.on('error', (err) => log.debug(`foxglove socket error: ${errorText(err)}`));
    foxglove.accept(ws, `${req.socket.remoteAddress ?? '?'}:${req.socket.remotePort ?? '?'}`);
  });

  wss.on('connection', (ws: WebSocket) => {
    const s: Session = {
      id: randomUUID(), ws, role: null, admin: false, deviceId: null, slot: null, limiter: null, helloTimer: null, viaReadToken: false, budget: null, sendOffsetMs: null,
      targets: 'all', targetsKey: '*', streams: new Set(), closing: false,
    };
    sessions.add(s);
    stats.connections++;
    s.helloTimer = setTimeout(() => refuse(s, 'notAuthenticated', `no hello within ${o.helloTimeoutMs} ms`), o.helloTimeoutMs);
    ws.on('message', (data, isBinary) => onMessage(s, Buffer.isBuffer(data) ? data : Array.isArray(data) ? Buffer.concat(data) : Buffer.from(data), isBinary));
    ws.on('error', (err) => log.debug(`socket error: ${errorText(err)}`));
    ws.on('close', () => {
      if (s.helloTimer) clearTimeout(s.helloTimer);
      sessions.delete(s);
      consumerSessions.delete(s);
      leaveCamera(s);
    });
  });
  rosWss.on('connection', (ws: WebSocket) => {
    stats.connections++;
    ws.on('error', (err) => log.debug(`rosbridge socket error: ${errorText(err)}`));
    rosbridge.accept(ws);
  });

  /** rosbridge sockets opened with the read token (closed when it is rotated). */
  const rosReadSockets = new Set<WebSocket>();

  function onUpgrade(req: IncomingMessage, socket: Duplex, head: Buffer): void {
    socket.on('error', () => socket.destroy());
    let url: URL;
    try {
      url = new URL(req.url ?? '/', 'http://hub.invalid');
    } catch {
      socket.end('HTTP/1.1 400 Bad Request\r\nConnection: close\r\n\r\n');
      return;
    }
    if (url.pathname === '/ws') {
      wss.handleUpgrade(req, socket, head, (ws) => wss.emit('connection', ws, req));
      return;
    }
    if (url.pathname === '/rosbridge' || url.pathname === '/foxglove') {
      const name = url.pathname.slice(1);
      const token = requestToken(req, url);
      if (!tokenEquals(token, readToken) && !tokenEquals(token, adminToken)) {
        const body = token ? `badToken: the ${name} endpoint needs ?token=<read token>\n` : `notAuthenticated: the ${name} endpoint needs ?token=<read token>\n`;
        socket.end(`HTTP/1.1 401 Unauthorized\r\nContent-Type: text/plain\r\nContent-Length: ${Buffer.byteLength(body)}\r\nConnection: close\r\n\r\n${body}`);
        return;
      }
      const target = name === 'rosbridge' ? rosWss : foxWss;
      // sockets let in by the read token are closed when it is revoked
      const viaReadToken = !tokenEquals(token, adminToken);
      target.handleUpgrade(req, socket, head, (ws) => {
        if (viaReadToken) rosReadSockets.add(ws);
        ws.once('close', () => rosReadSockets.delete(ws));
        target.emit('connection', ws, req);
      });
      return;
    }
    socket.end('HTTP/1.1 404 Not Found\r\nConnection: close\r\n\r\n');
  }

  // ------------------------------------------------------------------ HTTP

  const routeContext = {
    staticDirs: o.staticDirs,
    caCert: tlsMaterial?.caCert ?? null,
    caFingerprint,
    isAdmin: (t: string | null) => tokenEquals(t, adminToken),
    joinInfo: (slot: string, host: string | null) => {
      if (slot !== 'any' && !slots.has(slot)) return null;
      const scheme = o.tls ? 'https' : 'http';
      const bases = host ? [`${scheme}://${host.includes(':') && !host.startsWith('[') ? host : `${host}:${boundPort}`}`] : hubUrls(scheme, o.host, boundPort);
      const urls = bases.map((b) => joinUrlFor(slot, b));
      return { slot, url: urls[0], urls, token: slotJoinToken(slot) };
    },
    configSnapshot: () => ({ ...configMessage(), calibrations: state.calibrations, registrations: state.registrations, cameras: cameraInfos() }),
    calibrations: () => state.calibrations,
    sheetDefaults: () => ({ outerDiameterM: state.settings.detector.outerDiameterM, innerDiameterM: state.settings.detector.innerDiameterM, idBits: state.settings.detector.idBits, idMinHamming: state.settings.detector.idMinHamming }),
    health: () => ({ ok: true, protocolVersion: PROTOCOL_VERSION, uptimeS: Math.round((now() - startedMs) / 1000) }),
    recordings: { dir: joinPath(o.dataDir, 'recordings'), activePath: () => (recording.active ? recording.path ?? null : null) },
    trustUrls: (host: string | null) => {
      const scheme = o.tls ? 'https' : 'http';
      const bases = host ? [`${scheme}://${host.includes(':') && !host.startsWith('[') ? host : `${host}:${boundPort}`}`] : hubUrls(scheme, o.host, boundPort);
      return bases.map((b) => `${b.replace(/\/$/, '')}/trust`);
    },
  };

  const requestHandler = (req: IncomingMessage, res: import('node:http').ServerResponse) => {
    handleRequest(req, res, routeContext).catch((err) => {
      log.error(`HTTP ${req.method} ${req.url} failed: ${errorText(err)}`);
      if (!res.headersSent) res.writeHead(500, { 'Content-Type': 'text/plain' });
      res.end('internal error\n');
    });
  };
  const server: Server = tlsMaterial
    ? createHttpsServer({ key: tlsMaterial.key, cert: tlsMaterial.cert, handshakeTimeout: o.helloTimeoutMs }, requestHandler)
    : createHttpServer(requestHandler);
  closeUnfinishedConnections(server, o.helloTimeoutMs, tlsMaterial !== null);
  server.on('upgrade', onUpgrade);
  server.on('clientError', (_err, socket) => socket.destroy());

  await new Promise<void>((resolvePromise, reject) => {
    const onError = (err: NodeJS.ErrnoException) => {
      reject(new Error(err.code === 'EADDRINUSE' ? `port ${o.port} on ${o.host} is in use; choose another with --port (0–65535)` : `cannot listen on ${o.host}:${o.port}: ${err.message}`));
    };
    server.once('error', onError);
    server.listen(o.port, o.host, () => {
      server.off('error', onError);
      resolvePromise();
    });
  });
  const boundPort = (server.address() as AddressInfo).port;

  let lastCamerasPushMs = 0;
  const tickTimer = setInterval(() => {
    coord('tick', () => coordinator.tick(now()));
    // fps, battery and last-seen change without events: refresh dashboards once a second.
    if (now() - lastCamerasPushMs >= 1000) {
      lastCamerasPushMs = now();
      if (cameraSessions.size > 0) markCamerasDirty();
    }
  }, 50);
  tickTimer.unref();

  // Sockets that stop answering WebSocket pings (a phone that left the Wi-Fi) are closed after HEARTBEAT_MS to 2× that.
  const alive = new WeakMap<WebSocket, boolean>();
  const heartbeatTimer = setInterval(() => {
    for (const server of [wss, rosWss, foxWss]) {
      for (const ws of server.clients) {
        if (alive.get(ws) === false) {
          ws.terminate();
          continue;
        }
        alive.set(ws, false);
        ws.ping();
      }
    }
  }, HEARTBEAT_MS);
  heartbeatTimer.unref();
  for (const server of [wss, rosWss, foxWss]) {
    server.on('connection', (ws: WebSocket) => {
      alive.set(ws, true);
      ws.on('pong', () => alive.set(ws, true));
    });
  }

  const scheme = o.tls ? 'https' : 'http';
  const loopHost = o.host === '0.0.0.0' || o.host === '::' ? '127.0.0.1' : o.host;
  const url = `${scheme}://${loopHost.includes(':') ? `[${loopHost}]` : loopHost}:${boundPort}`;
  let closed = false;

  const hub: Hub = {
    port: boundPort,
    url,
    wsUrl: url.replace(/^http/, 'ws') + '/ws',
    rosbridgeUrl: url.replace(/^http/, 'ws') + '/rosbridge',
    foxgloveUrl: url.replace(/^http/, 'ws') + '/foxglove',
    lanUrls: hubUrls(scheme, o.host, boundPort),
    adminToken,
    get readToken() { return readToken; },
    dataDir: o.dataDir,
    caCert: tlsMaterial?.caCert ?? null,
    tls: o.tls,
    joinToken: (slot) => slotJoinToken(slot),
    joinUrl: (slot, base) => joinUrlFor(slot, base),
    adminUrl: (base) => `${(base ?? lanBase()).replace(/\/$/, '')}/dashboard/?token=${adminToken}`,
    stats,
    corruptFiles: store.corrupt,
    recoveredRecordings,
    async close() {
      if (closed) return;
      closed = true;
      clearInterval(tickTimer);
      clearInterval(heartbeatTimer);
      if (flushImmediate) clearImmediate(flushImmediate);
      flushImmediate = null;
      pendingPoses.clear();
      if (recording.recorder) await recording.recorder.stop().catch(() => undefined);
      if (camerasTimer) clearTimeout(camerasTimer);
      if (configTimer) clearTimeout(configTimer);
      configTimer = null;
      for (const s of sessions) {
        if (s.helloTimer) clearTimeout(s.helloTimer);
        s.ws.terminate();
      }
      rosbridge.closeAll();
      foxglove.closeAll();
      wss.close();
      rosWss.close();
      foxWss.close();
      const done = new Promise<void>((r) => server.close(() => r()));
      server.closeAllConnections();
      await done;
      // Sockets' close handlers have run by now; write what they changed, then nothing more.
      await new Promise((r) => setImmediate(r));
      flushSaves();
      stopped = true;
    },
  };
  log.info(`hub listening on ${url} (data in ${o.dataDir})`);
  return hub;
}
