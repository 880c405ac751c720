// A virtual camera on a real WebSocket: hello → welcome, then detections/status at the world's pace; obeys pause/resume.
import { CameraToHub, HubToCamera, PROTOCOL_VERSION, type Hello } from '@roundel/protocol';
import WebSocket from 'ws';
import type { SimCamera, SimWorld } from './sim-world.ts';

export interface WsCameraOptions {
  /** Hub WebSocket URL, e.g. wss://127.0.0.1:8443/ws. */
  url: string;
  token: string;
  /** Log line sink (default none). */
  log?: (line: string) => void;
  /** Called on every pause/resume the hub sends. */
  onCommand?: (type: 'pause' | 'resume', reason: string) => void;
}

/** The path /ws is added when the URL has none. */
export function hubWsUrl(url: string): string {
  const u = new URL(url);
  if (u.protocol === 'https:') u.protocol = 'wss:';
  if (u.protocol === 'http:') u.protocol = 'ws:';
  if (u.pathname === '/' || u.pathname === '') u.pathname = '/ws';
  return u.toString();
}

/** Device secrets the hubs gave, by hub URL and deviceId: the phones' storage of this process. */
const secrets = new Map<string, string>();

export class WsCamera {
  readonly cam: SimCamera;
  private ws: WebSocket | undefined;
  private ready = false;
  sent = 0;
  errors: string[] = [];
  /** Given by the hub at the first welcome; kept per hub URL and device for later WsCameras of the same phone. */
  private get deviceSecret(): string | undefined {
    return secrets.get(`${this.opts.url} ${this.cam.cameraId}`);
  }
  private set deviceSecret(v: string | undefined) {
    if (v) secrets.set(`${this.opts.url} ${this.cam.cameraId}`, v);
  }

  constructor(
    private readonly world: SimWorld,
    cam: SimCamera,
    private readonly opts: WsCameraOptions,
  ) {
    this.cam = cam;
  }

  /** Connects and waits for `welcome`; rejects on `error` or close. */
  connect(): Promise<void> {
    return new Promise((resolve, reject) => {
      const ws = new WebSocket(hubWsUrl(this.opts.url), { rejectUnauthorized: false, perMessageDeflate: false });
      this.ws = ws;
      let settled = false;
      ws.on('open', () => {
        const hello: Hello = {
          type: 'hello',
          protocolVersion: PROTOCOL_VERSION,
          role: 'camera',
          token: this.opts.token,
          deviceId: this.cam.cameraId,
          slot: this.cam.slotId,
          name: `sim ${this.cam.slotId}`,
        };
        // Like the camera app's storage: the secret of the first welcome proves the deviceId on every reconnect.
        if (this.deviceSecret) hello.deviceSecret = this.deviceSecret;
        ws.send(JSON.stringify(hello));
      });
      ws.on('message', (data) => {
        let parsed;
        try {
          parsed = HubToCamera.safeParse(JSON.parse(String(data)));
        } catch {
          return;
        }
        if (!parsed.success) return;
        const m = parsed.data;
        if (m.type === 'welcome') {
          this.ready = true;
          if (m.deviceSecret) this.deviceSecret = m.deviceSecret;
          if (m.slot && m.slot !== this.cam.slotId)
            this.opts.log?.(`${this.cam.cameraId}: hub put me in ${m.slot}, not ${this.cam.slotId}`);
          if (!settled) {
            settled = true;
            resolve();
          }
        } else if (m.type === 'error') {
          this.errors.push(`${m.code}: ${m.message}`);
          this.opts.log?.(`${this.cam.cameraId}: error ${m.code}: ${m.message}`);
          if (!settled) {
            settled = true;
            reject(new Error(`${this.cam.slotId}: ${m.code}: ${m.message}`));
          }
        } else if (m.type === 'pause' || m.type === 'resume') {
          this.world.apply(this.cam.cameraId, m);
          this.opts.onCommand?.(m.type, m.reason);
          this.opts.log?.(`${this.cam.slotId}: ${m.type} (${m.reason})`);
        }
      });
      ws.on('error', (e) => {
        if (!settled) {
          settled = true;
          reject(e);
        }
      });
      ws.on('close', (code, reason) => {
        this.ready = false;
        if (!settled) {
          settled = true;
          reject(new Error(`${this.cam.slotId}: closed ${code} ${String(reason)}`));
        }
      });
    });
  }

  get open(): boolean {
    return this.ready && this.ws?.readyState === WebSocket.OPEN;
  }

  /** Sends one message (checked against the protocol schema in debug builds of the sim only). */
  send(message: CameraToHub): void {
    if (!this.open) return;
    this.ws!.send(JSON.stringify(message));
    this.sent++;
  }

  ping(clientTimeMs: number): void {
    this.send({ type: 'ping', clientTimeMs });
  }

  close(): void {
    this.ws?.close();
  }
}

/**
 * Plays `world` in real time over `cams` for `durationMs`: each message is sent when its hub receive time has come
 * (world time = wall clock; build the world with startTimeMs: Date.now()). Pings every second.
 */
export async function playRealtime(
  world: SimWorld,
  cams: WsCamera[],
  durationMs: number,
  shouldStop: () => boolean = () => false,
): Promise<void> {
  const byId = new Map(cams.map((c) => [c.cam.cameraId, c]));
  const t0 = Date.now();
  let lastPing = 0;
  const sleep = (ms: number) => new Promise((r) => setTimeout(r, ms));
  while (!shouldStop() && Date.now() - t0 < durationMs) {
    for (const m of world.step()) {
      const wait = m.receiveTimeMs - Date.now();
      if (wait > 1) await sleep(wait);
      byId.get(m.cameraId)?.send(m.message);
    }
    if (Date.now() - lastPing > 1000) {
      lastPing = Date.now();
      for (const c of cams) c.ping(Date.now() + c.cam.clockOffsetMs);
    }
    const ahead = world.timeMs - Date.now();
    if (ahead > 1) await sleep(ahead);
    if (cams.every((c) => !c.open)) throw new Error('sim: every camera is disconnected');
  }
}
