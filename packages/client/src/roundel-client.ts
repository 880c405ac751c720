import {
  ConsumerToHub,
  PROTOCOL_VERSION,
  Subscribe,
  DEFAULT_MAX_MESSAGE_BYTES,
  type ParseFailure,
  type Ack,
  type Cameras,
  type Config,
  isFatalError,
  type ErrorCode,
  type HandoffEvent,
  type HubToConsumer,
  type Pose,
  type Poses,
  type Role,
} from '@roundel/protocol';
import { type BackoffOptions } from './backoff.ts';
import { Emitter } from './emitter.ts';
import { HubSocket, type HubLink } from './hub-socket.ts';
import { type MinimalSocket } from './socket.ts';

// Timers exist in browsers, workers and Node; declared here because the package has no DOM or Node types.
declare function setTimeout(callback: () => void, ms: number): unknown;
declare function clearTimeout(handle: unknown): void;

export type Targets = 'all' | string[];
export type Stream = 'poses' | 'cameras' | 'events';

export interface RoundelClientOptions {
  /** Hub WebSocket URL, e.g. `wss://192.168.1.20:8443/ws`. */
  url: string;
  /** Read token (robot) or admin token (dashboard, or robot). */
  token: string;
  role: Extract<Role, 'robot' | 'dashboard'>;
  /** Makes a socket for a URL; `fromWebSocketCtor(WebSocket)` for ws or the browser. */
  createSocket: (url: string) => MinimalSocket;
  /** Targets to receive; default 'all'. Change later with subscribe(). */
  targets?: Targets;
  /** Streams to receive; default all three. */
  streams?: Stream[];
  /** Human label sent in hello. */
  name?: string;
  backoff?: Partial<BackoffOptions>;
  /** Clock-sync ping period, ms; 0 disables periodic pings (one is still sent after welcome). Default 5000. */
  pingIntervalMs?: number;
  /** Give up on a connection attempt that has no `welcome` after this long, ms. Default 10000. */
  connectTimeoutMs?: number;
  /** Largest inbound message, bytes. Default 1 MiB. */
  maxMessageBytes?: number;
  /** Local clock, ms; default Date.now. */
  now?: () => number;
  /** Random source for the backoff jitter, [0, 1); default Math.random. */
  random?: () => number;
}

export interface ClientError {
  code: ErrorCode;
  message: string;
  ref?: string;
  /** `hub`: an error message from the hub; `inbound`: a message from the hub that failed validation; `socket`: transport. */
  source: 'hub' | 'inbound' | 'socket';
}

export interface RoundelClientEvents {
  /** After `welcome` (and after every reconnect). */
  connected: { sessionId: string; role: Role; serverTimeMs: number; reconnects: number };
  /** The socket closed; `willReconnect` false after close() or a fatal error (bad token, version mismatch). */
  disconnected: { code?: number; reason: string; willReconnect: boolean; reconnectInMs?: number };
  /** One target; `timeMs` filled from the message when the pose has none. */
  pose: Pose & { timeMs: number };
  poses: Poses;
  cameras: Cameras;
  event: HandoffEvent;
  config: Config;
  ack: Ack;
  error: ClientError;
  /** New clock-offset estimate (hub − local, ms) from a ping/pong. */
  clock: { offsetMs: number; rttMs: number };
}

export type ClientState = 'connecting' | 'open' | 'reconnecting' | 'closed';

/** Clock samples kept; the offset comes from the one with the shortest round trip. */
const CLOCK_SAMPLES = 8;

/**
 * Robot / dashboard client of the Roundel hub: hello → welcome → subscribe, typed events, automatic
 * reconnect with exponential backoff (re-subscribing), clock offset from ping/pong. Inbound messages are
 * validated; an invalid one becomes an `error` event, never a throw.
 */
export class RoundelClient extends Emitter<RoundelClientEvents> {
  readonly url: string;
  readonly role: 'robot' | 'dashboard';
  readonly #socket: HubSocket<'hubToConsumer'>;
  readonly #pingIntervalMs: number;
  readonly #now: () => number;
  #targets: Targets;
  #streams: Stream[] | undefined;

  #state: ClientState = 'connecting';
  #sessionId: string | null = null;
  #fatal: ClientError | null = null;
  #pingTimer: unknown = null;
  #clockSamples: { offsetMs: number; rttMs: number }[] = [];
  readonly #poses = new Map<string, Pose & { timeMs: number }>();

  constructor(options: RoundelClientOptions) {
    super();
    if (!options || typeof options !== 'object') throw new TypeError('RoundelClient: options must be an object');
    const { url, token, role, createSocket } = options;
    if (typeof url !== 'string' || !/^wss?:\/\/[^/]/.test(url)) {
      throw new TypeError(`RoundelClient: url must be a ws:// or wss:// URL, got ${JSON.stringify(url)}`);
    }
    if (typeof token !== 'string' || token.length === 0) throw new TypeError('RoundelClient: token must be a non-empty string');
    if (role !== 'robot' && role !== 'dashboard') {
      throw new TypeError(`RoundelClient: role must be 'robot' or 'dashboard', got ${JSON.stringify(role)}`);
    }
    if (typeof createSocket !== 'function') {
      throw new TypeError('RoundelClient: createSocket must be a function (url) => MinimalSocket, e.g. fromWebSocketCtor(WebSocket)');
    }
    this.url = url;
    this.role = role;
    this.#pingIntervalMs = nonNegative('pingIntervalMs', options.pingIntervalMs, 5000);
    this.#now = options.now ?? (() => Date.now());
    const name = options.name;
    this.#targets = checkTargets(options.targets ?? 'all', 'targets');
    this.#streams = options.streams;
    if (this.#streams !== undefined) checkStreams(this.#streams);
    this.#socket = new HubSocket({
      url,
      createSocket,
      direction: 'hubToConsumer',
      hello: () => ({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role, token, ...(name ? { name } : {}) }),
      backoff: options.backoff,
      connectTimeoutMs: nonNegative('connectTimeoutMs', options.connectTimeoutMs, 10_000),
      maxMessageBytes: nonNegative('maxMessageBytes', options.maxMessageBytes, DEFAULT_MAX_MESSAGE_BYTES),
      now: this.#now,
      random: options.random ?? Math.random,
      onLink: (l) => this.#onLink(l),
      onMessage: (m) => this.#handleMessage(m),
      onInvalid: (f) => this.#onInvalid(f),
      onProblem: (message, ref) => this.emit('error', { code: 'internal', message, source: 'socket', ...(ref ? { ref } : {}) }),
    });
    // Connect on the next microtask, so listeners attached right after construction see every event.
    void Promise.resolve().then(() => {
      if (this.#state !== 'closed') this.#socket.start();
    });
  }

  /** `open` once welcomed; `connecting` / `reconnecting` meanwhile; `closed` after close() or a fatal error. */
  get state(): ClientState {
    return this.#state;
  }

  get sessionId(): string | null {
    return this.#sessionId;
  }

  get targets(): Targets {
    return this.#targets;
  }

  /** The error that stopped the client (see the protocol's isFatalError: badToken, clientTooOld, serverTooOld, …), if any. */
  get fatalError(): ClientError | null {
    return this.#fatal;
  }

  /** Hub clock minus local clock, ms (from the ping with the shortest round trip); null before the first pong. */
  get clockOffsetMs(): number | null {
    return this.#bestClock()?.offsetMs ?? null;
  }

  get rttMs(): number | null {
    return this.#bestClock()?.rttMs ?? null;
  }

  /** The hub's clock now, ms (local clock until the first pong). */
  serverNow(): number {
    return this.#now() + (this.clockOffsetMs ?? 0);
  }

  /** Converts a hub-clock time (e.g. a pose's timeMs) to the local clock. */
  toLocalTimeMs(serverTimeMs: number): number {
    return serverTimeMs - (this.clockOffsetMs ?? 0);
  }

  /** Latest pose of a target seen since connecting, or undefined. */
  getPose(targetId: string): (Pose & { timeMs: number }) | undefined {
    return this.#poses.get(targetId);
  }

  /** Replaces the subscription; sent now if connected and again after every reconnect. */
  subscribe(targets: Targets, streams?: Stream[]): void {
    this.#targets = checkTargets(targets, 'subscribe: targets');
    if (streams !== undefined) {
      this.#streams = checkStreams(streams);
    }
    if (this.#socket.isOpen) this.#sendSubscribe();
  }

  /**
   * Sends any consumer message (e.g. a dashboard's setGrid). Throws if it does not match the schema;
   * returns false when not connected (the message is not queued).
   */
  send(message: ConsumerToHub): boolean {
    const checked = ConsumerToHub.safeParse(message);
    if (!checked.success)
      throw new TypeError(`RoundelClient.send: ${checked.error.issues[0]?.path.join('.')}: ${checked.error.issues[0]?.message}`);
    return this.#socket.send(checked.data);
  }

  /** Sends a clock-sync ping now; false when not connected. */
  ping(): boolean {
    return this.send({ type: 'ping', clientTimeMs: this.#now() });
  }

  /** Closes the connection and stops reconnecting. Idempotent. */
  close(): void {
    if (this.#state === 'closed') return;
    this.#state = 'closed';
    this.#stopPing();
    this.#socket.close(1000, 'client closed');
    this.emit('disconnected', { code: 1000, reason: 'client closed', willReconnect: false });
  }

  // ---------------------------------------------------------------- connection lifecycle

  #onLink(l: HubLink): void {
    if (l.kind !== 'open') this.#stopPing();
    if (this.#state === 'closed') return;
    switch (l.kind) {
      case 'open':
        this.#sessionId = l.sessionId;
        this.#state = 'open';
        this.#sendSubscribe();
        this.#sendPing();
        this.emit('connected', {
          sessionId: l.sessionId,
          role: l.welcome.role,
          serverTimeMs: l.welcome.serverTimeMs,
          reconnects: this.#socket.reconnects,
        });
        return;
      case 'waiting':
        this.#state = 'reconnecting';
        this.emit('disconnected', { code: l.code, reason: l.reason, willReconnect: true, reconnectInMs: l.delayMs });
        return;
      case 'refused':
        this.#state = 'closed';
        this.emit('disconnected', { code: undefined, reason: `${l.code}: ${l.message}`, willReconnect: false });
        return;
      case 'connecting':
      case 'closed':
        return;
    }
  }

  /** An inbound message that failed validation: an `error` event (the socket stops itself when it is fatal). */
  #onInvalid(f: ParseFailure): void {
    const error: ClientError = { code: f.code, message: f.message, source: 'inbound', ...(f.ref ? { ref: f.ref } : {}) };
    if (isFatalError(this.role, f.code, this.#socket.isOpen)) this.#fatal = error;
    this.emit('error', error);
  }

  #handleMessage(m: HubToConsumer): void {
    switch (m.type) {
      case 'welcome':
        return;
      case 'error': {
        const error: ClientError = { code: m.code, message: m.message, source: 'hub', ...(m.ref ? { ref: m.ref } : {}) };
        if (isFatalError(this.role, m.code, this.#socket.isOpen)) this.#fatal = error;
        this.emit('error', error);
        return;
      }
      case 'pong':
        return this.#onPong(m.clientTimeMs, m.serverTimeMs);
      case 'poses':
        this.emit('poses', m);
        for (const p of m.targets) {
          const pose = p.timeMs === undefined ? { ...p, timeMs: m.timeMs } : (p as Pose & { timeMs: number });
          this.#poses.set(pose.targetId, pose);
          this.emit('pose', pose);
        }
        return;
      case 'cameras':
        return this.emit('cameras', m);
      case 'event':
        return this.emit('event', m.event);
      case 'config':
        return this.emit('config', m);
      case 'ack':
        return this.emit('ack', m);
    }
  }

  #onPong(clientTimeMs: number, serverTimeMs: number): void {
    const t3 = this.#now();
    const rttMs = t3 - clientTimeMs;
    if (!(rttMs >= 0)) return; // not one of ours (or the local clock jumped)
    const sample = { offsetMs: serverTimeMs - (clientTimeMs + t3) / 2, rttMs };
    this.#clockSamples.push(sample);
    if (this.#clockSamples.length > CLOCK_SAMPLES) this.#clockSamples.shift();
    this.emit('clock', this.#bestClock()!);
  }

  #bestClock(): { offsetMs: number; rttMs: number } | undefined {
    let best: { offsetMs: number; rttMs: number } | undefined;
    for (const s of this.#clockSamples) if (!best || s.rttMs < best.rttMs) best = s;
    return best;
  }

  // ---------------------------------------------------------------- outbound

  #sendSubscribe(): void {
    this.#socket.send({ type: 'subscribe', targets: this.#targets, ...(this.#streams ? { streams: this.#streams } : {}) });
  }

  #sendPing(): void {
    this.#pingTimer = null;
    if (!this.#socket.isOpen) return;
    this.#socket.send({ type: 'ping', clientTimeMs: this.#now() });
    if (this.#pingIntervalMs > 0) this.#pingTimer = setTimeout(() => this.#sendPing(), this.#pingIntervalMs);
  }

  #stopPing(): void {
    if (this.#pingTimer !== null) clearTimeout(this.#pingTimer);
    this.#pingTimer = null;
  }
}

function nonNegative(name: string, value: number | undefined, fallback: number): number {
  if (value === undefined) return fallback;
  if (typeof value !== 'number' || !Number.isFinite(value) || value < 0) {
    throw new RangeError(`RoundelClient: ${name} must be a number >= 0, got ${String(value)}`);
  }
  return value;
}

function checkTargets(targets: Targets, what: string): Targets {
  const r = Subscribe.shape.targets.safeParse(targets);
  if (!r.success)
    throw new TypeError(
      `RoundelClient: ${what} must be 'all' or an array of target ids (letters, digits, _), got ${JSON.stringify(targets)}`,
    );
  return r.data;
}

function checkStreams(streams: Stream[]): Stream[] {
  const r = Subscribe.shape.streams.safeParse(streams);
  if (!r.success || r.data === undefined)
    throw new TypeError(`RoundelClient: streams must be an array of 'poses' | 'cameras' | 'events', got ${JSON.stringify(streams)}`);
  return r.data;
}
