import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { PROTOCOL_VERSION, type Poses } from '@roundel/protocol';
import { backoffDelayMs, DEFAULT_BACKOFF, RoundelClient, type ClientError, type RoundelClientEvents } from './index.ts';
import { fakeSocketFactory, type FakeSocket } from './fake-socket.test-util.ts';

const welcome = (sessionId = 's1') => ({
  type: 'welcome',
  protocolVersion: PROTOCOL_VERSION,
  role: 'robot',
  sessionId,
  serverTimeMs: 1_000_000,
});
const poses: Poses = {
  type: 'poses',
  timeMs: 1_000_500,
  targets: [
    {
      targetId: 't0',
      position: [1, 2, 0],
      velocity: [0.1, 0, 0],
      covariance: [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6],
      cameras: ['r0c0'],
      latencyMs: 12,
    },
    {
      targetId: 't1',
      position: [3, 1, 0],
      velocity: [0, 0, 0],
      covariance: [1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6],
      cameras: ['r0c1'],
      latencyMs: 9,
      timeMs: 1_000_490,
    },
  ],
};

function record<K extends keyof RoundelClientEvents>(client: RoundelClient, name: K): RoundelClientEvents[K][] {
  const out: RoundelClientEvents[K][] = [];
  client.on(name, (e) => out.push(e));
  return out;
}

let factory: ReturnType<typeof fakeSocketFactory>;
let clients: RoundelClient[] = [];

function makeClient(extra: Partial<ConstructorParameters<typeof RoundelClient>[0]> = {}): RoundelClient {
  const c = new RoundelClient({
    url: 'wss://127.0.0.1:8443/ws',
    token: 'read-1',
    role: 'robot',
    createSocket: factory.createSocket,
    backoff: { jitter: 0 },
    ...extra,
  });
  clients.push(c);
  return c;
}

/** Opens the latest socket and welcomes the client. */
async function accept(sessionId = 's1'): Promise<FakeSocket> {
  await vi.advanceTimersByTimeAsync(0);
  const s = factory.sockets[factory.sockets.length - 1];
  s.open();
  s.deliver(welcome(sessionId));
  return s;
}

beforeEach(() => {
  vi.useFakeTimers();
  factory = fakeSocketFactory();
});
afterEach(() => {
  for (const c of clients) c.close();
  clients = [];
  vi.useRealTimers();
});

describe('RoundelClient with a fake socket', () => {
  it('sends hello first, then subscribe and a ping after welcome', async () => {
    const client = makeClient({ targets: ['t0'], name: 'robot-7' });
    const connected = record(client, 'connected');
    await vi.advanceTimersByTimeAsync(0);
    expect(factory.sockets).toHaveLength(1);
    const s = factory.sockets[0];
    expect(s.url).toBe('wss://127.0.0.1:8443/ws');
    s.open();
    expect(s.messages).toEqual([{ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'robot', token: 'read-1', name: 'robot-7' }]);
    expect(client.state).toBe('connecting');
    s.deliver(welcome());
    expect(client.state).toBe('open');
    expect(connected).toEqual([{ sessionId: 's1', role: 'robot', serverTimeMs: 1_000_000, reconnects: 0 }]);
    expect(s.messages.slice(1).map((m) => m.type)).toEqual(['subscribe', 'ping']);
    expect(s.messages[1]).toEqual({ type: 'subscribe', targets: ['t0'] });
  });

  it('emits poses and one pose per target, with timeMs filled from the message', async () => {
    const client = makeClient();
    const all = record(client, 'poses');
    const each = record(client, 'pose');
    const s = await accept();
    s.deliver(poses);
    expect(all).toEqual([poses]);
    expect(each.map((p) => [p.targetId, p.timeMs])).toEqual([
      ['t0', 1_000_500],
      ['t1', 1_000_490],
    ]);
    expect(client.getPose('t0')?.position).toEqual([1, 2, 0]);
  });

  it('emits cameras, event, config and ack messages as typed events', async () => {
    const client = makeClient();
    const events = record(client, 'event');
    const cameras = record(client, 'cameras');
    const s = await accept();
    s.deliver({ type: 'event', event: { timeMs: 5, kind: 'pause', camera: 'r0c1', reason: 'no target for 15 frames' } });
    s.deliver({ type: 'cameras', timeMs: 5, cameras: [] });
    expect(events).toEqual([{ timeMs: 5, kind: 'pause', camera: 'r0c1', reason: 'no target for 15 frames' }]);
    expect(cameras).toHaveLength(1);
  });

  it('invalid inbound messages become error events and the connection carries on', async () => {
    const client = makeClient({ maxMessageBytes: 10_000 });
    const errors = record(client, 'error');
    const each = record(client, 'pose');
    const s = await accept();
    s.deliver('{not json');
    s.deliver(new Uint8Array([0xff, 0xfe]));
    s.deliver({ type: 'poses', timeMs: 1, targets: [{ ...poses.targets[0], position: [1, 'x', 0] }] });
    s.deliver({ type: 'teleport' });
    s.deliver('x'.repeat(10_001));
    s.onmessage?.({ data: 42 }); // neither text nor binary
    expect(errors.map((e) => e.code)).toEqual(['badJson', 'badJson', 'badMessage', 'unknownType', 'tooLarge', 'badJson']);
    expect(errors[2]).toEqual({
      code: 'badMessage',
      message: 'targets.0.position.1: expected number, received string',
      ref: 'poses',
      source: 'inbound',
    });
    expect(errors.every((e) => e.source === 'inbound')).toBe(true);
    s.deliver(poses);
    expect(each).toHaveLength(2);
    expect(client.state).toBe('open');
    expect(factory.sockets).toHaveLength(1);
  });

  it('a hub error that is not fatal is reported and the connection stays', async () => {
    const client = makeClient();
    const errors = record(client, 'error');
    const s = await accept();
    s.deliver({ type: 'error', code: 'rateLimited', message: 'slow down', ref: 'ping' });
    expect(errors).toEqual([{ code: 'rateLimited', message: 'slow down', ref: 'ping', source: 'hub' }]);
    expect(client.state).toBe('open');
  });

  it('reconnects with exponential backoff 250, 500, 1000, … capped at maxMs, and resets after welcome', async () => {
    const client = makeClient({ backoff: { initialMs: 250, maxMs: 2000, factor: 2, jitter: 0 } });
    const disconnected = record(client, 'disconnected');
    await accept();
    const expected = [250, 500, 1000, 2000, 2000];
    for (const [i, delay] of expected.entries()) {
      factory.sockets[factory.sockets.length - 1].hubClose(1006);
      expect(client.state).toBe('reconnecting');
      expect(disconnected[i]).toMatchObject({ code: 1006, willReconnect: true, reconnectInMs: delay });
      const before = factory.sockets.length;
      await vi.advanceTimersByTimeAsync(delay - 1);
      expect(factory.sockets.length, `attempt ${i} too early`).toBe(before);
      await vi.advanceTimersByTimeAsync(1);
      expect(factory.sockets.length, `attempt ${i} on time`).toBe(before + 1);
      factory.sockets[factory.sockets.length - 1].open(); // opens but no welcome: still counts as a failure
    }
    factory.sockets[factory.sockets.length - 1].deliver(welcome('s2'));
    expect(client.state).toBe('open');
    factory.sockets[factory.sockets.length - 1].hubClose(1001);
    expect(disconnected[disconnected.length - 1]).toMatchObject({ willReconnect: true, reconnectInMs: 250 });
  });

  it('jitter spreads the delay by ±jitter', () => {
    const b = { ...DEFAULT_BACKOFF, jitter: 0.2 };
    expect(backoffDelayMs(b, 0, () => 0)).toBeCloseTo(200);
    expect(backoffDelayMs(b, 0, () => 0.999999)).toBeCloseTo(300, 3);
    expect(backoffDelayMs(b, 2, () => 0.5)).toBe(1000);
    expect(backoffDelayMs(b, 30, () => 0.999999)).toBe(10_000);
  });

  it('re-subscribes with the latest targets after a reconnect', async () => {
    const client = makeClient({ targets: 'all' });
    const connected = record(client, 'connected');
    const s1 = await accept('s1');
    client.subscribe(['t1', 't2']);
    expect(s1.messages.at(-1)).toEqual({ type: 'subscribe', targets: ['t1', 't2'] });
    s1.hubClose(1006);
    await vi.advanceTimersByTimeAsync(250);
    const s2 = factory.sockets[1];
    s2.open();
    expect(s2.messages.map((m) => m.type)).toEqual(['hello']);
    s2.deliver(welcome('s2'));
    expect(s2.messages[1]).toEqual({ type: 'subscribe', targets: ['t1', 't2'] });
    expect(connected.map((c) => [c.sessionId, c.reconnects])).toEqual([
      ['s1', 0],
      ['s2', 1],
    ]);
    expect(client.sessionId).toBe('s2');
  });

  it('subscribe() while disconnected is sent on the next welcome', async () => {
    const client = makeClient();
    client.subscribe(['t9'], ['poses', 'events']);
    const s = await accept();
    expect(s.messages[1]).toEqual({ type: 'subscribe', targets: ['t9'], streams: ['poses', 'events'] });
    expect(() => client.subscribe(['bad id!'])).toThrow(/subscribe: targets must be 'all' or an array of target ids/);
  });

  it('close() stops reconnecting, while waiting and while open', async () => {
    const client = makeClient();
    const disconnected = record(client, 'disconnected');
    const s = await accept();
    s.hubClose(1006);
    client.close();
    expect(client.state).toBe('closed');
    await vi.advanceTimersByTimeAsync(60_000);
    expect(factory.sockets).toHaveLength(1);
    expect(disconnected.at(-1)).toMatchObject({ willReconnect: false });

    const other = makeClient();
    const s2 = await accept();
    other.close();
    expect(s2.closedWith).toEqual({ code: 1000, reason: 'client closed' });
    s2.hubClose(1000); // late close event from the transport is ignored
    await vi.advanceTimersByTimeAsync(60_000);
    expect(factory.sockets).toHaveLength(2);
    other.close(); // idempotent
  });

  it('stops for good on badToken and on a protocol version mismatch', async () => {
    const client = makeClient();
    const errors = record(client, 'error');
    const disconnected = record(client, 'disconnected');
    await vi.advanceTimersByTimeAsync(0);
    factory.sockets[0].open();
    factory.sockets[0].deliver({ type: 'error', code: 'badToken', message: 'token not valid for role robot' });
    expect(errors[0]).toMatchObject({ code: 'badToken', source: 'hub' });
    expect(client.state).toBe('closed');
    expect(client.fatalError?.code).toBe('badToken');
    expect(disconnected).toEqual([{ code: undefined, reason: 'badToken: token not valid for role robot', willReconnect: false }]);
    expect(factory.sockets[0].closedWith?.code).toBe(1000);
    await vi.advanceTimersByTimeAsync(60_000);
    expect(factory.sockets).toHaveLength(1);

    const newer = makeClient();
    const errs2 = record(newer, 'error');
    await vi.advanceTimersByTimeAsync(0);
    factory.sockets[1].open();
    factory.sockets[1].deliver({ ...welcome(), protocolVersion: PROTOCOL_VERSION + 1 });
    expect(errs2[0]).toMatchObject({ code: 'clientTooOld', source: 'inbound' });
    expect(newer.state).toBe('closed');
  });

  it('gives up on an attempt without welcome after connectTimeoutMs and retries', async () => {
    const client = makeClient({ connectTimeoutMs: 3000 });
    const errors = record(client, 'error');
    await vi.advanceTimersByTimeAsync(0);
    factory.sockets[0].open();
    await vi.advanceTimersByTimeAsync(2999);
    expect(factory.sockets[0].closedWith).toBeNull();
    await vi.advanceTimersByTimeAsync(1);
    expect(factory.sockets[0].closedWith?.code).toBe(4000);
    expect(errors[0].message).toMatch(/no welcome from the hub within 3000 ms/);
    await vi.advanceTimersByTimeAsync(250);
    expect(factory.sockets).toHaveLength(2);
  });

  it('estimates the clock offset from the ping with the shortest round trip', async () => {
    let now = 10_000;
    const client = makeClient({ now: () => now, pingIntervalMs: 1000 });
    const s = await accept();
    const pings = () => s.messages.filter((m) => m.type === 'ping');
    expect(client.clockOffsetMs).toBeNull();
    expect(pings()).toEqual([{ type: 'ping', clientTimeMs: 10_000 }]);
    now = 10_040; // 40 ms round trip; hub clock 5000 ms ahead
    s.deliver({ type: 'pong', clientTimeMs: 10_000, serverTimeMs: 15_020 });
    expect(client.clockOffsetMs).toBe(5000);
    expect(client.rttMs).toBe(40);
    now = 11_000;
    await vi.advanceTimersByTimeAsync(1000);
    expect(pings()).toHaveLength(2);
    now = 11_010; // 10 ms round trip wins
    s.deliver({ type: 'pong', clientTimeMs: 11_000, serverTimeMs: 16_008 });
    expect(client.clockOffsetMs).toBe(5003);
    expect(client.serverNow()).toBe(16_013);
    expect(client.toLocalTimeMs(16_013)).toBe(11_010);
    now = 12_000;
    s.deliver({ type: 'pong', clientTimeMs: 12_500, serverTimeMs: 1 }); // not ours: negative round trip
    expect(client.clockOffsetMs).toBe(5003);
  });

  it('send() validates consumer messages and refuses while disconnected', async () => {
    const client = makeClient({ role: 'dashboard', token: 'admin' });
    expect(client.send({ type: 'recording', action: 'start' })).toBe(false);
    const s = await accept();
    expect(client.send({ type: 'setGrid', grid: { rows: 1, cols: 2, spacingM: [1, 1] } })).toBe(true);
    expect(s.messages.at(-1)).toMatchObject({ type: 'setGrid' });
    expect(() => client.send({ type: 'setGrid', grid: { rows: 0, cols: 2, spacingM: [1, 1] } })).toThrow(/grid\.rows/);
  });

  it('a createSocket that throws is reported and retried with backoff', async () => {
    let calls = 0;
    const client = makeClient({
      createSocket: (url) => {
        calls++;
        if (calls === 1) throw new Error('network down');
        return factory.createSocket(url);
      },
    });
    const errors: ClientError[] = record(client, 'error');
    await vi.advanceTimersByTimeAsync(0);
    expect(errors[0]).toMatchObject({ code: 'internal', message: 'createSocket failed: network down', source: 'socket' });
    await vi.advanceTimersByTimeAsync(250);
    expect(factory.sockets).toHaveLength(1);
  });

  it('rejects bad options with a sentence naming the option', () => {
    const base = { url: 'wss://127.0.0.1/ws', token: 't', role: 'robot' as const, createSocket: factory.createSocket };
    expect(() => new RoundelClient({ ...base, url: 'http://x' })).toThrow(/url must be a ws:\/\/ or wss:\/\/ URL/);
    expect(() => new RoundelClient({ ...base, token: '' })).toThrow(/token must be a non-empty string/);
    expect(() => new RoundelClient({ ...base, role: 'camera' as 'robot' })).toThrow(/role must be 'robot' or 'dashboard'/);
    expect(() => new RoundelClient({ ...base, createSocket: undefined as never })).toThrow(/createSocket must be a function/);
    expect(() => new RoundelClient({ ...base, backoff: { factor: 0.5 } })).toThrow(/backoff.factor must be a number >= 1, got 0.5/);
    expect(() => new RoundelClient({ ...base, backoff: { initialMs: 500, maxMs: 100 } })).toThrow(
      /backoff.maxMs must be a number >= initialMs/,
    );
    expect(() => new RoundelClient({ ...base, backoff: { jitter: 2 } })).toThrow(/backoff.jitter must be a fraction 0..1/);
    expect(() => new RoundelClient({ ...base, pingIntervalMs: -1 })).toThrow(/pingIntervalMs must be a number >= 0/);
    expect(() => new RoundelClient({ ...base, targets: 'some' as 'all' })).toThrow(/targets must be 'all' or an array/);
  });
});
