// The camera's link to the hub: its hello (join token, deviceId and secret, the slot it holds) on the one reconnecting
// socket of @roundel/client (backoff, the protocol's fatal codes, welcome).
import { fromWebSocketCtor, HubSocket, type HubLink } from '@roundel/client';
import { PROTOCOL_VERSION, type CameraToHub, type Hello, type HubToCamera, type Welcome } from '@roundel/protocol';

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
  onState(s: HubLink): void;
  onWelcome(w: Welcome): void;
  /** Every other message from the hub. */
  onMessage(m: HubToCamera): void;
}

export class HubConnection {
  private readonly socket: HubSocket<'hubToCamera'>;
  /** Slot the hub gave us; sent in the next hello so a reconnect keeps it. */
  slot: string | null;

  constructor(private o: HubConnectionOptions) {
    this.slot = o.slot ?? null;
    this.socket = new HubSocket({
      url: o.wsUrl,
      createSocket: fromWebSocketCtor(WebSocket),
      direction: 'hubToCamera',
      hello: () => this.hello(),
      backoff: { initialMs: o.minDelayMs ?? 500, maxMs: o.maxDelayMs ?? 8000, factor: 2, jitter: 0.2 },
      onLink: (l) => o.onState(l),
      onMessage: (m) => this.onMessage(m),
      onInvalid: (f) => console.warn(`hub sent a message this camera does not understand (${f.code}): ${f.message}`),
      onProblem: (message) => console.warn(`hub link: ${message}`),
    });
  }

  get state(): HubLink {
    return this.socket.link;
  }

  get isOpen(): boolean {
    return this.socket.isOpen;
  }

  /** Bytes queued in the socket; detections are skipped while the link is congested. */
  get bufferedAmount(): number {
    return this.socket.bufferedAmount;
  }

  start(): void {
    this.socket.start();
  }

  stop(): void {
    this.socket.close(1000, 'camera page closed');
  }

  send(m: CameraToHub): boolean {
    return this.socket.send(m);
  }

  /** Drops the current socket and reconnects at once (a user's "retry" button). */
  reconnectNow(): void {
    this.socket.reconnectNow();
  }

  private hello(): Hello {
    const hello: Hello = {
      type: 'hello',
      protocolVersion: PROTOCOL_VERSION,
      role: 'camera',
      token: this.o.token,
      deviceId: this.o.deviceId,
    };
    if (this.slot) hello.slot = this.slot;
    if (this.o.name) hello.name = this.o.name;
    const secret = this.o.deviceSecret?.();
    if (secret) hello.deviceSecret = secret;
    return hello;
  }

  private onMessage(m: HubToCamera): void {
    if (m.type === 'welcome') {
      if (m.deviceSecret) this.o.saveDeviceSecret?.(m.deviceSecret);
      if (m.slot) this.slot = m.slot;
      this.o.onWelcome(m);
      return;
    }
    if (m.type === 'slotAssigned') this.slot = m.slot;
    // the slot is held by another device: ask for any free slot next time
    if (m.type === 'error' && m.code === 'slotTaken' && !this.socket.isOpen) this.slot = null;
    this.o.onMessage(m);
  }
}
