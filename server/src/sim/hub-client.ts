// A dashboard / robot / camera socket to a hub that records every message and can wait for one: for simulations,
// experiments and tests that drive a real hub over real sockets. One connection, no reconnect (a test must see a drop);
// the reconnecting client is @roundel/client's HubSocket. Messages are typed with the protocol's.
import WebSocket from 'ws';
import {
  PROTOCOL_VERSION,
  type ClientToHub,
  type ConsumerToHub,
  type Hello,
  type HubToCamera,
  type HubToConsumer,
} from '@roundel/protocol';

/** What a hub sends: to a camera, or to a dashboard or robot. */
export type HubMessage = HubToConsumer | HubToCamera;

/** The hello fields a HubClient sends after `type` and `protocolVersion`. */
export type HelloFields = Omit<Hello, 'type' | 'protocolVersion'>;

/**
 * One frame from the hub as the protocol's message. Not validated: these sockets run in the process of the hub they
 * measure, and a schema check of every `poses` message would slow that hub (the hub's own tests check what it sends).
 */
function fromHub<T extends HubMessage = HubMessage>(data: WebSocket.RawData): T {
  return JSON.parse(String(data)) as T;
}

export class HubClient {
  readonly messages: HubMessage[] = [];
  private waiters: { pred: (m: HubMessage) => boolean; resolve: (m: HubMessage) => void }[] = [];
  private requests = 0;

  constructor(readonly ws: WebSocket) {
    ws.on('message', (d) => {
      const m = fromHub(d);
      this.messages.push(m);
      for (const w of [...this.waiters])
        if (w.pred(m)) {
          this.waiters.splice(this.waiters.indexOf(w), 1);
          w.resolve(m);
        }
    });
    ws.on('error', () => {});
  }

  /** Opens a socket to `wsUrl` (the hub's self-signed certificate accepted) and sends `hello` with these fields. */
  static async hello(wsUrl: string, hello: HelloFields): Promise<HubClient> {
    const ws = new WebSocket(wsUrl, { rejectUnauthorized: false });
    const c = new HubClient(ws);
    await new Promise<void>((resolve, reject) => {
      ws.once('open', () => resolve());
      ws.once('error', reject);
    });
    c.send({ type: 'hello', protocolVersion: PROTOCOL_VERSION, ...hello });
    return c;
  }

  /** hello, then waits for the hub's welcome. */
  static async open(wsUrl: string, hello: HelloFields): Promise<HubClient> {
    const c = await HubClient.hello(wsUrl, hello);
    await c.next((m) => m.type === 'welcome');
    return c;
  }

  send(m: ClientToHub): void {
    if (this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(m));
  }

  /** The first message matching `pred` (already received, unless onlyNew, or arriving within timeoutMs). */
  next<T extends HubMessage>(pred: (m: HubMessage) => m is T, timeoutMs?: number, onlyNew?: boolean): Promise<T>;
  next(pred: (m: HubMessage) => boolean, timeoutMs?: number, onlyNew?: boolean): Promise<HubMessage>;
  next(pred: (m: HubMessage) => boolean, timeoutMs = 5000, onlyNew = false): Promise<HubMessage> {
    const have = onlyNew ? undefined : this.messages.find(pred);
    if (have) return Promise.resolve(have);
    return new Promise((resolve, reject) => {
      const t = setTimeout(
        () => reject(new Error(`timed out waiting for the hub; got ${this.messages.map((m) => m.type).join(',')}`)),
        timeoutMs,
      );
      this.waiters.push({
        pred,
        resolve: (m) => {
          clearTimeout(t);
          resolve(m);
        },
      });
    });
  }

  /** Sends an admin request with a fresh requestId; resolves on its ack, throws the hub's error naming the request. */
  async request(m: ConsumerToHub): Promise<void> {
    const requestId = `r${++this.requests}`;
    const from = this.messages.length;
    this.send({ ...m, requestId } as ConsumerToHub);
    const r = await this.next(
      (x) =>
        this.messages.indexOf(x) >= from && ((x.type === 'ack' && x.requestId === requestId) || (x.type === 'error' && x.ref === m.type)),
    );
    if (r.type === 'error') throw new Error(`${m.type}: ${r.code} ${r.message}`);
  }

  close(): void {
    this.ws.close();
  }
}

/**
 * A dashboard or robot socket that has said hello with `role` and `token` and been welcomed; every message (the welcome
 * too) goes to onMessage. Rejects with the hub's error when it refuses the hello.
 */
export function connectClient(
  wsUrl: string,
  token: string,
  role: 'dashboard' | 'robot',
  onMessage: (m: HubToConsumer) => void,
): Promise<WebSocket> {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(wsUrl, { rejectUnauthorized: false });
    ws.on('open', () => ws.send(JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role, token } satisfies Hello)));
    ws.on('message', (d) => {
      const m = fromHub<HubToConsumer>(d);
      if (m.type === 'welcome') resolve(ws);
      if (m.type === 'error') reject(new Error(`${m.code}: ${m.message}`));
      onMessage(m);
    });
    ws.on('error', reject);
  });
}
