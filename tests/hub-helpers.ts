// Helpers shared by the tests/hub-*.test.ts suites: a hub on port 0 with a temp data dir, and a WebSocket client
// that records every message it receives.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import WebSocket from 'ws';
import { PROTOCOL_VERSION } from '@roundel/protocol';
import { createHub, createLogger, type CreateHubOptions, type Hub } from '@roundel/server';

export interface TestHub extends Hub {
  /** Closes the hub and deletes its data directory (unless keepData). */
  dispose(opts?: { keepData?: boolean }): Promise<void>;
  /** What the hub logged at warn level and above. */
  logLines: string[];
}

export function tempDir(prefix = 'roundel-hub-'): string {
  return mkdtempSync(join(tmpdir(), prefix));
}

export async function startHub(options: CreateHubOptions = {}): Promise<TestHub> {
  const dataDir = options.dataDir ?? tempDir();
  const lines: string[] = [];
  const hub = await createHub({
    port: 0,
    host: '127.0.0.1',
    logger: createLogger('warn', (l) => lines.push(l)),
    ...options,
    dataDir,
  });
  return Object.assign(hub, {
    async dispose(opts: { keepData?: boolean } = {}) {
      await hub.close();
      if (!opts.keepData) rmSync(dataDir, { recursive: true, force: true });
    },
    logLines: lines,
  });
}

export type Msg = { type: string; [k: string]: unknown };

/** A raw ws client that records messages and can wait for one matching a predicate. */
export class TestClient {
  readonly messages: Msg[] = [];
  readonly raw: string[] = [];
  /** Messages received per type. */
  readonly counts = new Map<string, number>();
  closed: { code: number; reason: string } | null = null;
  private waiters: {
    pred: (m: Msg) => boolean;
    from: number;
    resolve: (m: Msg) => void;
    reject: (e: Error) => void;
    timer: NodeJS.Timeout;
  }[] = [];
  private closeWaiters: (() => void)[] = [];

  constructor(readonly ws: WebSocket) {
    ws.on('message', (data) => {
      const text = data.toString();
      this.raw.push(text);
      let m: Msg;
      try {
        m = JSON.parse(text) as Msg;
      } catch {
        m = { type: '<unparsable>' };
      }
      this.messages.push(m);
      this.counts.set(m.type, (this.counts.get(m.type) ?? 0) + 1);
      if (this.waiters.length === 0) return;
      for (const w of [...this.waiters]) {
        if (w.pred(m)) {
          clearTimeout(w.timer);
          this.waiters.splice(this.waiters.indexOf(w), 1);
          w.resolve(m);
        }
      }
    });
    ws.on('close', (code, reason) => {
      this.closed = { code, reason: reason.toString() };
      for (const f of this.closeWaiters) f();
      for (const w of this.waiters) {
        clearTimeout(w.timer);
        w.reject(
          new Error(`socket closed (${code} ${reason.toString()}) while waiting; got ${this.messages.map((x) => x.type).join(',')}`),
        );
      }
      this.waiters = [];
    });
    ws.on('error', () => {});
  }

  static async open(url: string, hub: Pick<Hub, 'caCert' | 'tls'>): Promise<TestClient> {
    const ws = new WebSocket(url, hub.caCert ? { ca: hub.caCert } : { rejectUnauthorized: false });
    const c = new TestClient(ws);
    await new Promise<void>((resolve, reject) => {
      ws.once('open', () => resolve());
      ws.once('error', reject);
      ws.once('unexpected-response', (_req, res) => reject(new Error(`HTTP ${res.statusCode}`)));
    });
    return c;
  }

  send(m: unknown): void {
    this.ws.send(typeof m === 'string' || Buffer.isBuffer(m) ? m : JSON.stringify(m));
  }

  /** Resolves with the first message (already received or future) matching `pred`. */
  next(pred: string | ((m: Msg) => boolean), timeoutMs = 5000, fromIndex = 0): Promise<Msg> {
    const p = typeof pred === 'string' ? (m: Msg) => m.type === pred : pred;
    const have = this.messages.slice(fromIndex).find(p);
    if (have) return Promise.resolve(have);
    if (this.closed)
      return Promise.reject(new Error(`socket already closed (${this.closed.code}); got ${this.messages.map((x) => x.type).join(',')}`));
    return new Promise((resolve, reject) => {
      const timer = setTimeout(() => {
        this.waiters = this.waiters.filter((w) => w.timer !== timer);
        reject(new Error(`timed out waiting; got ${this.messages.map((x) => x.type).join(',')}`));
      }, timeoutMs);
      this.waiters.push({ pred: p, from: fromIndex, resolve, reject, timer });
    });
  }

  /** The next message matching `pred` that arrives after now. */
  nextNew(pred: string | ((m: Msg) => boolean), timeoutMs = 5000): Promise<Msg> {
    return this.next(pred, timeoutMs, this.messages.length);
  }

  waitClosed(timeoutMs = 5000): Promise<{ code: number; reason: string }> {
    if (this.closed) return Promise.resolve(this.closed);
    return new Promise((resolve, reject) => {
      const t = setTimeout(() => reject(new Error('socket did not close')), timeoutMs);
      this.closeWaiters.push(() => {
        clearTimeout(t);
        resolve(this.closed as { code: number; reason: string });
      });
    });
  }

  close(): void {
    this.ws.close();
  }
}

export interface HelloFields {
  role: 'camera' | 'dashboard' | 'robot';
  token: string;
  deviceId?: string;
  deviceSecret?: string;
  slot?: string;
  name?: string;
}

/** What the phones' storage would hold: the device secret each deviceId got in its first welcome, per hub data directory. */
const deviceSecrets = new Map<string, string>();
export const storedDeviceSecret = (hub: Pick<Hub, 'dataDir'>, deviceId: string) => deviceSecrets.get(`${hub.dataDir}\n${deviceId}`);

/** Opens /ws, sends hello and waits for welcome (or rejects with the error the hub sent). A camera sends the device
 * secret it was given before (like the camera app), unless `hello` names one itself (or `deviceSecret: undefined`). */
export async function connect(hub: TestHub, hello: HelloFields): Promise<TestClient> {
  const c = await TestClient.open(hub.wsUrl, hub);
  const key = `${hub.dataDir}\n${hello.deviceId}`;
  const secret = 'deviceSecret' in hello ? hello.deviceSecret : hello.deviceId !== undefined ? deviceSecrets.get(key) : undefined;
  const { deviceSecret: _omit, ...rest } = hello;
  c.send({ type: 'hello', protocolVersion: PROTOCOL_VERSION, ...rest, ...(secret !== undefined ? { deviceSecret: secret } : {}) });
  const first = await c.next((m) => m.type === 'welcome' || m.type === 'error');
  if (first.type === 'error') throw Object.assign(new Error(`hello refused: ${first.code} ${first.message}`), { code: first.code });
  if (typeof first.deviceSecret === 'string' && hello.deviceId !== undefined) deviceSecrets.set(key, first.deviceSecret);
  return c;
}

export const connectDashboard = (hub: TestHub) => connect(hub, { role: 'dashboard', token: hub.adminToken });
export const connectRobot = (hub: TestHub) => connect(hub, { role: 'robot', token: hub.readToken });
export const connectCamera = (hub: TestHub, deviceId: string, slot = 'r0c0', extra: Partial<HelloFields> = {}) =>
  connect(hub, { role: 'camera', token: hub.joinToken(slot), deviceId, slot, ...extra });

/** A detections message with one target straight below the camera at `positionCam`. */
export function detections(frameId: number, positionCam: [number, number, number] = [0.1, -0.2, 2], captureTimeMs = Date.now()) {
  return {
    type: 'detections',
    frameId,
    captureTimeMs,
    frameWidth: 1280,
    frameHeight: 720,
    processingMs: 3,
    targets: [
      {
        ellipse: { cx: 700, cy: 260, a: 30, b: 29, angle: 0.1 },
        u: 700,
        v: 260,
        positionCam,
        normalCam: [0, 0, -1],
        stdM: [0.002, 0.002, 0.005],
        edgeDistances: { left: 700, right: 580, top: 260, bottom: 460 },
        score: 0.95,
      },
    ],
  };
}

export const sleep = (ms: number) => new Promise((r) => setTimeout(r, ms));
