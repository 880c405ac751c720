// The one reconnecting socket to a hub: hello → welcome, validated messages, backoff after drops and hub restarts,
// and a stop after an error a reconnect cannot fix (the protocol's isFatalError). The robot client, the dashboard and
// the camera page all talk through it.
import {
  DEFAULT_MAX_MESSAGE_BYTES,
  isFatalError,
  parseMessage,
  type CameraToHub,
  type ConsumerToHub,
  type ErrorCode,
  type Hello,
  type MessageOf,
  type ParseFailure,
  type Role,
  type Welcome,
} from '@roundel/protocol';
import { backoffDelayMs, resolveBackoff, type BackoffOptions } from './backoff.ts';
import { SocketState, type MinimalSocket } from './socket.ts';

// Timers exist in browsers, workers and Node; declared here because the package has no DOM or Node types.
declare function setTimeout(callback: () => void, ms: number): unknown;
declare function clearTimeout(handle: unknown): void;

/** Where the connection stands. */
export type HubLink =
  | { kind: 'connecting'; attempt: number }
  | { kind: 'open'; sessionId: string; welcome: Welcome }
  | { kind: 'waiting'; retryAtMs: number; delayMs: number; reason: string; code?: number; attempt: number }
  /** The hub refused this hello for a reason a retry will not fix (token, version, device secret): the socket stopped. */
  | { kind: 'refused'; code: ErrorCode; message: string }
  /** close() was called. */
  | { kind: 'closed' };

/** Messages a hub sends: to a camera, or to a dashboard or robot. */
export type HubDirection = 'hubToCamera' | 'hubToConsumer';
type Outbound<D extends HubDirection> = D extends 'hubToCamera' ? CameraToHub : ConsumerToHub;

export interface HubSocketOptions<D extends HubDirection> {
  url: string;
  /** Makes a socket for a URL; `fromWebSocketCtor(WebSocket)` for ws or the browser. */
  createSocket: (url: string) => MinimalSocket;
  /** What the hub sends this client. */
  direction: D;
  /** The hello of each attempt (built again for every reconnect: a camera's slot and secret change). */
  hello: () => Hello;
  backoff?: Partial<BackoffOptions>;
  /** Give up on an attempt without `welcome` after this long, ms; 0 (default) waits for the hub to close it. */
  connectTimeoutMs?: number;
  /** Largest inbound message, bytes. Default 1 MiB. */
  maxMessageBytes?: number;
  /** Local clock, ms; default Date.now. */
  now?: () => number;
  /** Random source for the backoff jitter, [0, 1); default Math.random. */
  random?: () => number;
  /** Every change of `link`. */
  onLink(link: HubLink): void;
  /** Every valid message from the hub, the welcome and errors included (a fatal error before the socket stops). */
  onMessage(m: MessageOf<D>): void;
  /** A message from the hub that failed validation (a fatal one, e.g. a newer protocol, before the socket stops). */
  onInvalid?(f: ParseFailure): void;
  /** A transport problem in words: createSocket threw, no welcome in time, a send failed. */
  onProblem?(message: string, ref?: string): void;
}

export class HubSocket<D extends HubDirection> {
  readonly #o: HubSocketOptions<D>;
  readonly #backoff: BackoffOptions;
  readonly #maxMessageBytes: number;
  #socket: MinimalSocket | null = null;
  #welcomed = false;
  #attempt = 0;
  #reconnects = 0;
  #stopped = true;
  #reconnectTimer: unknown = null;
  #welcomeTimer: unknown = null;
  #link: HubLink = { kind: 'connecting', attempt: 0 };
  /** Role of the hello sent on the current socket (which errors are fatal depends on it). */
  #role: Role = 'robot';

  constructor(options: HubSocketOptions<D>) {
    this.#o = options;
    this.#backoff = resolveBackoff(options.backoff);
    this.#maxMessageBytes = options.maxMessageBytes ?? DEFAULT_MAX_MESSAGE_BYTES;
  }

  get link(): HubLink {
    return this.#link;
  }

  /** Welcomed, and the socket is open. */
  get isOpen(): boolean {
    return this.#welcomed && this.#socket?.readyState === SocketState.OPEN;
  }

  /** Bytes queued in the socket (0 when the transport does not tell). */
  get bufferedAmount(): number {
    return this.#socket?.bufferedAmount ?? 0;
  }

  /** Attempts made by the reconnect timer since start(). */
  get reconnects(): number {
    return this.#reconnects;
  }

  /** Connects now (again after close() or a refusal). */
  start(): void {
    this.#stopped = false;
    this.#connect();
  }

  /** Closes the connection and stops reconnecting. Idempotent. */
  close(code = 1000, reason = 'client closed'): void {
    if (this.#stopped && this.#link.kind === 'closed') return;
    this.#stopped = true;
    this.#clearTimers();
    this.#drop(code, reason);
    this.#setLink({ kind: 'closed' });
  }

  /** Drops the current socket and connects at once, the backoff reset (a user's "retry" button). */
  reconnectNow(): void {
    this.#stopped = false;
    this.#attempt = 0;
    this.#clearTimers();
    this.#drop(1000, 'reconnecting');
    this.#connect();
  }

  /** Sends a message on a welcomed socket; false (nothing queued) otherwise. */
  send(m: Outbound<D>): boolean {
    if (!this.isOpen) return false;
    return this.#rawSend(m);
  }

  // ---------------------------------------------------------------- lifecycle

  #setLink(l: HubLink): void {
    this.#link = l;
    this.#o.onLink(l);
  }

  #connect(): void {
    this.#reconnectTimer = null;
    if (this.#stopped) return;
    this.#welcomed = false;
    this.#setLink({ kind: 'connecting', attempt: this.#attempt });
    let socket: MinimalSocket;
    try {
      socket = this.#o.createSocket(this.#o.url);
    } catch (e) {
      this.#o.onProblem?.(`createSocket failed: ${e instanceof Error ? e.message : String(e)}`);
      this.#scheduleReconnect(undefined, 'createSocket failed');
      return;
    }
    this.#socket = socket;
    socket.onopen = () => {
      if (socket !== this.#socket) return;
      const hello = this.#o.hello();
      this.#role = hello.role;
      this.#rawSend(hello);
    };
    socket.onmessage = (ev) => {
      if (socket === this.#socket) this.#onData(ev?.data);
    };
    socket.onerror = () => {
      // The close event that follows carries the decision; browsers give no detail here.
    };
    socket.onclose = (ev) => {
      if (socket === this.#socket) this.#ended(ev?.code, ev?.reason || `connection closed (${ev?.code})`);
    };
    const timeoutMs = this.#o.connectTimeoutMs ?? 0;
    if (timeoutMs > 0) {
      this.#welcomeTimer = setTimeout(() => {
        this.#welcomeTimer = null;
        if (socket !== this.#socket || this.#welcomed) return;
        this.#o.onProblem?.(`no welcome from the hub within ${timeoutMs} ms`);
        this.#drop(4000, 'welcome timeout');
        this.#ended(undefined, 'welcome timeout');
      }, timeoutMs);
    }
  }

  /** The current socket is gone: reconnect after the backoff delay unless stopped. */
  #ended(code: number | undefined, reason: string): void {
    this.#socket = null;
    this.#welcomed = false;
    this.#clearTimers();
    if (this.#stopped) return;
    this.#scheduleReconnect(code, reason);
  }

  #scheduleReconnect(code: number | undefined, reason: string): void {
    const delayMs = backoffDelayMs(this.#backoff, this.#attempt, this.#o.random);
    this.#attempt++;
    this.#reconnectTimer = setTimeout(() => {
      this.#reconnects++;
      this.#connect();
    }, delayMs);
    const now = this.#o.now?.() ?? Date.now();
    this.#setLink({
      kind: 'waiting',
      retryAtMs: now + delayMs,
      delayMs,
      reason,
      ...(code === undefined ? {} : { code }),
      attempt: this.#attempt,
    });
  }

  /** A fatal error: the socket stops for good, until start() or reconnectNow(). */
  #refuse(code: ErrorCode, message: string): void {
    this.#stopped = true;
    this.#clearTimers();
    this.#drop(1000, code);
    this.#setLink({ kind: 'refused', code, message });
  }

  #drop(code: number, reason: string): void {
    const socket = this.#socket;
    this.#socket = null;
    this.#welcomed = false;
    if (!socket) return;
    socket.onopen = socket.onmessage = socket.onerror = socket.onclose = null;
    try {
      if (socket.readyState === SocketState.CONNECTING || socket.readyState === SocketState.OPEN) socket.close(code, reason);
    } catch {
      // A socket that cannot close is gone anyway.
    }
  }

  #clearTimers(): void {
    if (this.#welcomeTimer !== null) clearTimeout(this.#welcomeTimer);
    if (this.#reconnectTimer !== null) clearTimeout(this.#reconnectTimer);
    this.#welcomeTimer = this.#reconnectTimer = null;
  }

  // ---------------------------------------------------------------- inbound and outbound

  #onData(data: unknown): void {
    if (typeof data !== 'string' && !(data instanceof ArrayBuffer) && !(data instanceof Uint8Array)) {
      this.#o.onInvalid?.({ ok: false, code: 'badJson', message: 'received a frame that is neither text nor binary' });
      return;
    }
    const role = this.#role;
    const parsed = parseMessage(this.#o.direction, data, { maxBytes: this.#maxMessageBytes });
    if (!parsed.ok) {
      this.#o.onInvalid?.(parsed);
      if (isFatalError(role, parsed.code, this.#welcomed)) this.#refuse(parsed.code, parsed.message);
      return;
    }
    const m = parsed.message as MessageOf<D>;
    if (m.type === 'welcome') {
      if (this.#welcomed) return;
      if (this.#welcomeTimer !== null) clearTimeout(this.#welcomeTimer);
      this.#welcomeTimer = null;
      this.#welcomed = true;
      this.#attempt = 0;
      this.#setLink({ kind: 'open', sessionId: m.sessionId, welcome: m });
    }
    const fatal = m.type === 'error' && isFatalError(role, m.code, this.#welcomed);
    this.#o.onMessage(m);
    if (fatal && m.type === 'error') this.#refuse(m.code, m.message);
  }

  #rawSend(m: Hello | Outbound<D>): boolean {
    const socket = this.#socket;
    if (!socket || socket.readyState !== SocketState.OPEN) return false;
    try {
      socket.send(JSON.stringify(m));
      return true;
    } catch (e) {
      this.#o.onProblem?.(`send failed: ${e instanceof Error ? e.message : String(e)}`, m.type);
      return false;
    }
  }
}
