// WebSocket to the hub: hello → welcome, typed messages both ways, reconnect with backoff after drops and hub restarts.
import { parseMessage, PROTOCOL_VERSION, type CameraToHub, type HubToCamera, type Welcome } from '@roundel/protocol';

export type ConnectionState =
  | { kind: 'connecting'; attempt: number }
  | { kind: 'open'; sessionId: string; slot: string | null }
  | { kind: 'waiting'; retryAtMs: number; reason: string; attempt: number }
  /** The hub refused us for a reason a retry will not fix (bad token, version); a new join URL is needed. */
  | { kind: 'refused'; code: string; message: string };

export interface HubConnectionOptions {
  wsUrl: string;
  token: string;
  deviceId: string;
  /** The device secret kept in storage (null before the first welcome gives one). */
  deviceSecret?: () => string | null;
  /** Keeps the secret a first welcome carries. */
  saveDeviceSecret?: (secret: string) => void;
  slot?: string;
  name?: string;
  /** First retry delay, ms (doubles up to maxDelayMs, with +-20% jitter). Default 500. */
  minDelayMs?: number;
  /** Default 8000. */
  maxDelayMs?: number;
  onState(s: ConnectionState): void;
  onWelcome(w: Welcome): void;
  onMessage(m: HubToCamera): void;
}

/** Error codes after which reconnecting with the same hello cannot succeed. */
const FATAL = new Set(['badToken', 'badDeviceSecret', 'clientTooOld', 'serverTooOld', 'unknownSlot', 'notAuthenticated', 'forbidden']);

export class HubConnection {
  private ws: WebSocket | null = null;
  private attempt = 0;
  private timer: ReturnType<typeof setTimeout> | null = null;
  private stopped = false;
  private refused: { code: string; message: string } | null = null;
  /** Slot the hub gave us; sent in the next hello so a reconnect keeps it. */
  slot: string | null;
  state: ConnectionState = { kind: 'connecting', attempt: 0 };
  /** Messages sent on an open socket since the page loaded. */
  sent = 0;

  constructor(private o: HubConnectionOptions) {
    this.slot = o.slot ?? null;
  }

  start(): void {
    this.stopped = false;
    this.open();
  }

  stop(): void {
    this.stopped = true;
    if (this.timer) clearTimeout(this.timer);
    this.ws?.close(1000, 'camera page closed');
  }

  get isOpen(): boolean {
    return this.state.kind === 'open' && this.ws?.readyState === WebSocket.OPEN;
  }

  /** Bytes queued in the socket; detections are skipped while the link is congested. */
  get bufferedAmount(): number {
    return this.ws?.bufferedAmount ?? 0;
  }

  send(m: CameraToHub): boolean {
    if (!this.isOpen || !this.ws) return false;
    this.ws.send(JSON.stringify(m));
    this.sent++;
    return true;
  }

  /** Drops the current socket and reconnects at once (a user's "retry" button). */
  reconnectNow(): void {
    this.refused = null;
    this.attempt = 0;
    if (this.timer) clearTimeout(this.timer);
    this.ws?.close();
    this.open();
  }

  private setState(s: ConnectionState): void {
    this.state = s;
    this.o.onState(s);
  }

  private open(): void {
    if (this.stopped) return;
    this.timer = null;
    this.setState({ kind: 'connecting', attempt: this.attempt });
    let ws: WebSocket;
    try {
      ws = new WebSocket(this.o.wsUrl);
    } catch (err) {
      this.retry(`cannot open ${this.o.wsUrl}: ${String(err)}`);
      return;
    }
    this.ws = ws;
    ws.onopen = () => {
      const hello: CameraToHub = { type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'camera', token: this.o.token, deviceId: this.o.deviceId };
      if (this.slot) hello.slot = this.slot;
      if (this.o.name) hello.name = this.o.name;
      const secret = this.o.deviceSecret?.();
      if (secret) hello.deviceSecret = secret;
      ws.send(JSON.stringify(hello));
    };
    ws.onmessage = (ev) => {
      if (this.ws !== ws) return;
      const r = parseMessage('hubToCamera', typeof ev.data === 'string' ? ev.data : '');
      if (!r.ok) {
        console.warn(`hub sent a message this camera does not understand (${r.code}): ${r.message}`);
        return;
      }
      const m = r.message;
      if (m.type === 'welcome') {
        this.attempt = 0;
        if (m.deviceSecret) this.o.saveDeviceSecret?.(m.deviceSecret);
        if (m.slot) this.slot = m.slot;
        this.setState({ kind: 'open', sessionId: m.sessionId, slot: m.slot ?? null });
        this.o.onWelcome(m);
        return;
      }
      if (m.type === 'slotAssigned') {
        this.slot = m.slot;
        if (this.state.kind === 'open') this.setState({ ...this.state, slot: m.slot });
      }
      if (m.type === 'error' && this.state.kind !== 'open' && FATAL.has(m.code)) this.refused = { code: m.code, message: m.message };
      if (m.type === 'error' && m.code === 'slotTaken' && this.state.kind !== 'open') {
        // the slot is held by another device: ask for any free slot next time
        this.slot = null;
      }
      this.o.onMessage(m);
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      if (this.refused) {
        this.setState({ kind: 'refused', ...this.refused });
        return;
      }
      this.retry(ev.reason || `connection closed (${ev.code})`);
    };
    ws.onerror = () => {
      // onclose follows with the details
    };
  }

  private retry(reason: string): void {
    if (this.stopped) return;
    const min = this.o.minDelayMs ?? 500, max = this.o.maxDelayMs ?? 8000;
    const delay = Math.min(max, min * 2 ** this.attempt) * (0.8 + 0.4 * Math.random());
    this.attempt++;
    this.setState({ kind: 'waiting', retryAtMs: Date.now() + delay, reason, attempt: this.attempt });
    this.timer = setTimeout(() => this.open(), delay);
  }
}
