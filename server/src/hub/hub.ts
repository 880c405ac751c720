// createHub: reads the options and the data directory, makes the coordinator, the endpoints and the servers, wires
// them to the handlers (server/src/hub/README.md says which file holds what), and closes it all again.
import { X509Certificate } from 'node:crypto';
import { join as joinPath } from 'node:path';
import { ClockDrift, DeviceReports, JoinRejections } from '../camera-health.ts';
import { ensureCertificates, loadUserCertificate, type TlsMaterial } from '../certs.ts';
import { createCoordinator, type CoordinatorInit, type CoordinatorPort, type RegistrationHooks } from '../coord/port.ts';
import { FoxgloveEndpoint } from '../foxglove/endpoint.ts';
import { hubUrls, lanIPv4 } from '../lan.ts';
import { createLogger, type Logger } from '../log.ts';
import { resolveHubOptions, type HubOptions, type ResolvedHubOptions } from '../options.ts';
import { Persistence, loadState } from '../persisted.ts';
import { recoverRecordings } from '../recording-recovery.ts';
import { RosbridgeEndpoint } from '../rosbridge.ts';
import { SlotTable } from '../slots.ts';
import { JsonStore } from '../store.ts';
import { JoinTokens } from '../tokens.ts';
import { onConnection } from './connection.ts';
import { errorText, newStats, type HubContext, type HubStats } from './context.ts';
import { createServer, listen, routeContext } from './http.ts';
import { broadcastConfig, coord, markCamerasDirty } from './publisher.ts';
import { cameraSlots, dashboards, newSessionTables } from './session.ts';
import { createSocketServers, sendJson } from './sockets.ts';
import { cameraInfos, joinUrlFor, lanBase } from './snapshots.ts';

export type { HubStats } from './context.ts';

export interface CreateHubOptions extends HubOptions {
  /** Replaces the coordinator (tests); default: server/src/coord's Coordinator. */
  coordinator?: (init: CoordinatorInit) => CoordinatorPort;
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

/** How often the coordinator's tick runs (offline cameras, lost tracks), ms. */
const TICK_MS = 50;
/** fps, battery and last-seen change without events: dashboards get `cameras` at least this often while cameras are connected. */
const CAMERAS_REFRESH_MS = 1000;

/** Automatic registration (wanding) is a stage of the coordinator; these are the hub's parts of it. */
function registrationHooks(hub: () => HubContext): RegistrationHooks {
  return {
    grid: () => hub().state.grid,
    registrations: () => hub().state.registrations,
    worldTransform: () => hub().state.worldFrame.transform,
    cameraSlots: () => cameraSlots(hub().sessions),
    broadcast: (m) => {
      for (const d of dashboards(hub().sessions)) sendJson(hub(), d, m);
    },
    resumeAll: (reason) => {
      for (const cs of hub().sessions.cameras.values()) sendJson(hub(), cs, { type: 'resume', reason });
    },
    warn: (message) => hub().log.warn(message),
    store: (poses) => {
      const ctx = hub();
      Object.assign(ctx.state.registrations, poses);
      ctx.coordinator.setGrid(ctx.state.grid, ctx.state.registrations);
      ctx.persist.save('registrations');
      broadcastConfig(ctx);
    },
  };
}

/** The hub's own certificate (made or renewed in the data directory), the user's (--cert/--key), or none (tls: false). */
async function tlsMaterialFor(o: ResolvedHubOptions, log: Logger): Promise<TlsMaterial | null> {
  if (!o.tls) return null;
  return o.certFile && o.keyFile ? loadUserCertificate(o.certFile, o.keyFile) : await ensureCertificates(o.dataDir, lanIPv4(), log);
}

/** Starts a hub: HTTPS (or HTTP with tls: false) + WebSocket endpoints on one port. */
export async function createHub(options: CreateHubOptions = {}): Promise<Hub> {
  const o = resolveHubOptions(options);
  const log = o.logger ?? createLogger(o.logLevel);
  const now = o.now;
  const store = new JsonStore(o.dataDir, log);
  const state = loadState(store, log);
  const recoveredRecordings = await recoverRecordings(joinPath(o.dataDir, 'recordings'), log);
  const tls = await tlsMaterialFor(o, log);
  const caFingerprint = tls?.caCert ? new X509Certificate(tls.caCert).fingerprint256 : null;
  const makeCoordinator = options.coordinator ?? createCoordinator;
  const stats = newStats();

  const ctx: HubContext = {
    o,
    log,
    now,
    startedMs: now(),
    state,
    persist: new Persistence(store, state, log),
    coordinator: makeCoordinator({
      grid: state.grid,
      registrations: state.registrations,
      settings: state.settings,
      now,
      registration: registrationHooks(() => ctx),
    }),
    slots: new SlotTable(state.grid, state.slots),
    adminToken: o.adminToken ?? state.tokens.adminToken,
    readToken: o.readToken ?? state.tokens.readToken,
    joinTokens: new JoinTokens(state.tokens.joinSecret, state.tokens),
    sessions: newSessionTables(),
    readTokenSockets: new Set(),
    events: [],
    stats,
    deviceReports: new DeviceReports(),
    clockDrift: new ClockDrift(),
    rejections: new JoinRejections(),
    recording: { active: false, formats: [], path: undefined, recorder: null, stateMs: -Infinity },
    outbox: {
      pendingPoses: new Map(),
      pendingSincePerf: 0,
      flushImmediate: null,
      lastGuardLogMs: -Infinity,
      camerasDirty: false,
      camerasTimer: null,
      configTimer: null,
    },
    rosbridge: new RosbridgeEndpoint({
      maxMessageBytes: o.maxMessageBytes,
      ratePerS: o.consumerRatePerS,
      maxBufferedBytes: o.maxBufferedBytes,
      now,
      onDroppedPose: () => stats.droppedPoses++,
    }),
    foxglove: new FoxgloveEndpoint({
      now,
      cameras: () => cameraInfos(ctx),
      maxBufferedBytes: o.maxBufferedBytes,
      onDroppedPose: () => stats.droppedPoses++,
    }),
    boundPort: 0,
    closed: false,
  };
  if (state.worldFrame.transform) {
    try {
      ctx.coordinator.setWorldFrame(state.worldFrame);
    } catch (err) {
      log.error(`stored world frame rejected by the coordinator (${errorText(err)}); using the origin camera's footprint`);
    }
  }

  const sockets = createSocketServers(ctx, (ws) => onConnection(ctx, ws));
  const server = createServer(ctx, routeContext(ctx, tls, caFingerprint), tls, sockets.onUpgrade);
  ctx.boundPort = await listen(server, o.port, o.host);

  let lastCamerasPushMs = 0;
  const tickTimer = setInterval(() => {
    coord(ctx, 'tick', () => ctx.coordinator.tick(now()));
    if (now() - lastCamerasPushMs >= CAMERAS_REFRESH_MS) {
      lastCamerasPushMs = now();
      if (ctx.sessions.cameras.size > 0) markCamerasDirty(ctx);
    }
  }, TICK_MS);
  tickTimer.unref();

  const scheme = o.tls ? 'https' : 'http';
  const loopHost = o.host === '0.0.0.0' || o.host === '::' ? '127.0.0.1' : o.host;
  const url = `${scheme}://${loopHost.includes(':') ? `[${loopHost}]` : loopHost}:${ctx.boundPort}`;

  async function close(): Promise<void> {
    if (ctx.closed) return;
    ctx.closed = true;
    clearInterval(tickTimer);
    sockets.stopHeartbeat();
    const { outbox } = ctx;
    if (outbox.flushImmediate) clearImmediate(outbox.flushImmediate);
    outbox.flushImmediate = null;
    outbox.pendingPoses.clear();
    if (ctx.recording.recorder) await ctx.recording.recorder.stop().catch(() => undefined);
    if (outbox.camerasTimer) clearTimeout(outbox.camerasTimer);
    if (outbox.configTimer) clearTimeout(outbox.configTimer);
    outbox.configTimer = null;
    for (const s of ctx.sessions.all) {
      if (s.helloTimer) clearTimeout(s.helloTimer);
      s.ws.terminate();
    }
    ctx.rosbridge.closeAll();
    ctx.foxglove.closeAll();
    sockets.close();
    const done = new Promise<void>((r) => server.close(() => r()));
    server.closeAllConnections();
    await done;
    // Sockets' close handlers have run by now; write what they changed, then nothing more.
    await new Promise((r) => setImmediate(r));
    ctx.persist.stop();
  }

  const hub: Hub = {
    port: ctx.boundPort,
    url,
    wsUrl: url.replace(/^http/, 'ws') + '/ws',
    rosbridgeUrl: url.replace(/^http/, 'ws') + '/rosbridge',
    foxgloveUrl: url.replace(/^http/, 'ws') + '/foxglove',
    lanUrls: hubUrls(scheme, o.host, ctx.boundPort),
    adminToken: ctx.adminToken,
    get readToken() {
      return ctx.readToken;
    },
    dataDir: o.dataDir,
    caCert: tls?.caCert ?? null,
    tls: o.tls,
    joinToken: (slot) => ctx.joinTokens.get(slot),
    joinUrl: (slot, base) => joinUrlFor(ctx, slot, base),
    adminUrl: (base) => `${(base ?? lanBase(ctx)).replace(/\/$/, '')}/dashboard/?token=${ctx.adminToken}`,
    stats,
    corruptFiles: store.corrupt,
    recoveredRecordings,
    close,
  };
  log.info(`hub listening on ${url} (data in ${o.dataDir})`);
  return hub;
}
