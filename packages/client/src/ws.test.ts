import { afterEach, describe, expect, it } from 'vitest';
import { WebSocket, WebSocketServer, type WebSocket as ServerSocket } from 'ws';
import { parseMessage, PROTOCOL_VERSION, type Pose } from '@roundel/protocol';
import { fromWebSocketCtor, RoundelClient, type RoundelClientEvents } from './index.ts';

const pose = (targetId: string): Pose => ({
  targetId,
  position: [1, 2, 0],
  velocity: [0, 0, 0],
  covariance: [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6],
  cameras: ['r0c0'],
  latencyMs: 5,
});

/** A tiny stand-in hub on 127.0.0.1:0 that speaks just enough of the protocol. */
async function startHub() {
  const wss = new WebSocketServer({ host: '127.0.0.1', port: 0, path: '/ws' });
  await new Promise<void>((resolve) => wss.once('listening', () => resolve()));
  const port = (wss.address() as { port: number }).port;
  const connections: { socket: ServerSocket; received: { type: string; [k: string]: unknown }[] }[] = [];
  wss.on('connection', (socket) => {
    const conn = { socket, received: [] as { type: string; [k: string]: unknown }[] };
    connections.push(conn);
    socket.on('message', (data, isBinary) => {
      const r = parseMessage('consumerToHub', isBinary ? new Uint8Array(data as Buffer) : data.toString());
      if (!r.ok) return socket.send(JSON.stringify({ type: 'error', code: r.code, message: r.message }));
      const m = r.message;
      conn.received.push(m);
      if (m.type === 'hello')
        socket.send(
          JSON.stringify({
            type: 'welcome',
            protocolVersion: PROTOCOL_VERSION,
            role: m.role,
            sessionId: `s${connections.length}`,
            serverTimeMs: Date.now(),
          }),
        );
      if (m.type === 'ping') socket.send(JSON.stringify({ type: 'pong', clientTimeMs: m.clientTimeMs, serverTimeMs: Date.now() + 1000 }));
      if (m.type === 'subscribe') {
        const targets = m.targets === 'all' ? ['t0', 't1'] : m.targets;
        // Binary frame on purpose: the adapter must hand ArrayBuffer/Uint8Array through.
        socket.send(Buffer.from(JSON.stringify({ type: 'poses', timeMs: Date.now(), targets: targets.map(pose) })), { binary: true });
      }
    });
  });
  return { url: `ws://127.0.0.1:${port}/ws`, connections, close: () => new Promise<void>((r) => wss.close(() => r())) };
}

function next<K extends keyof RoundelClientEvents>(client: RoundelClient, name: K, timeoutMs = 5000): Promise<RoundelClientEvents[K]> {
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no ${String(name)} event within ${timeoutMs} ms`)), timeoutMs);
    client.once(name, (e) => {
      clearTimeout(timer);
      resolve(e);
    });
  });
}

const cleanup: (() => unknown)[] = [];
afterEach(async () => {
  for (const f of cleanup.splice(0).reverse()) await f();
});

describe('RoundelClient over a real ws server on 127.0.0.1', () => {
  it('connects, receives poses, syncs the clock, reconnects and re-subscribes after the server drops it', async () => {
    const hub = await startHub();
    cleanup.push(hub.close);
    const client = new RoundelClient({
      url: hub.url,
      token: 'read-1',
      role: 'robot',
      targets: ['t1'],
      createSocket: fromWebSocketCtor(WebSocket),
      backoff: { initialMs: 20, jitter: 0 },
    });
    cleanup.push(() => client.close());

    const first = await next(client, 'pose');
    expect(first.targetId).toBe('t1');
    expect(hub.connections[0].received.map((m) => m.type).slice(0, 2)).toEqual(['hello', 'subscribe']);
    const clock = await next(client, 'clock');
    expect(clock.offsetMs).toBeGreaterThan(900);
    expect(clock.offsetMs).toBeLessThan(1100);

    client.subscribe(['t0']);
    expect((await next(client, 'pose')).targetId).toBe('t0');

    const disconnected = next(client, 'disconnected');
    hub.connections[0].socket.terminate();
    expect(await disconnected).toMatchObject({ willReconnect: true, reconnectInMs: 20 });
    const connected = await next(client, 'connected');
    expect(connected).toMatchObject({ sessionId: 's2', reconnects: 1 });
    expect((await next(client, 'pose')).targetId).toBe('t0');
    expect(hub.connections[1].received.find((m) => m.type === 'subscribe')).toEqual({ type: 'subscribe', targets: ['t0'] });

    const serverSawClose = new Promise<number>((r) => hub.connections[1].socket.once('close', (code) => r(code)));
    client.close();
    expect(await serverSawClose).toBe(1000);
    expect(client.state).toBe('closed');
  });
});
