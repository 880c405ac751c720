import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { PROTOCOL_VERSION, type Hello, type HubToCamera } from '@roundel/protocol';
import { fakeSocketFactory } from './fake-socket.test-util.ts';
import { HubSocket, type HubLink } from './hub-socket.ts';

const welcome = { type: 'welcome', protocolVersion: PROTOCOL_VERSION, role: 'camera', sessionId: 's1', serverTimeMs: 5, slot: 'r0c0' };

let factory: ReturnType<typeof fakeSocketFactory>;
let socket: HubSocket<'hubToCamera'>;
let links: HubLink[];
let messages: HubToCamera[];
let slot: string | undefined;

beforeEach(() => {
  vi.useFakeTimers();
  factory = fakeSocketFactory();
  links = [];
  messages = [];
  slot = 'r0c1';
  const hello = (): Hello => ({
    type: 'hello',
    protocolVersion: PROTOCOL_VERSION,
    role: 'camera',
    token: 'join',
    deviceId: 'phone-1',
    ...(slot ? { slot } : {}),
  });
  socket = new HubSocket({
    url: 'wss://127.0.0.1/ws',
    createSocket: factory.createSocket,
    direction: 'hubToCamera',
    hello,
    backoff: { initialMs: 500, maxMs: 8000, jitter: 0 },
    onLink: (l) => links.push(l),
    onMessage: (m) => messages.push(m),
  });
});
afterEach(() => {
  socket.close();
  vi.useRealTimers();
});

describe('HubSocket', () => {
  it('says the hello of each attempt, opens on welcome and backs off 500, 1000, 2000 ms between failed attempts', async () => {
    socket.start();
    factory.sockets[0].open();
    expect(factory.sockets[0].messages).toEqual([
      { type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'camera', token: 'join', deviceId: 'phone-1', slot: 'r0c1' },
    ]);
    factory.sockets[0].hubClose(1006);
    slot = undefined;
    expect(links.at(-1)).toMatchObject({ kind: 'waiting', delayMs: 500, code: 1006, attempt: 1 });
    await vi.advanceTimersByTimeAsync(500);
    factory.sockets[1].open();
    expect(factory.sockets[1].messages[0]).not.toHaveProperty('slot');
    factory.sockets[1].hubClose(1006);
    expect(links.at(-1)).toMatchObject({ kind: 'waiting', delayMs: 1000 });
    await vi.advanceTimersByTimeAsync(1000);
    factory.sockets[2].hubClose(1006);
    expect(links.at(-1)).toMatchObject({ kind: 'waiting', delayMs: 2000 });
    await vi.advanceTimersByTimeAsync(2000);
    factory.sockets[3].open();
    factory.sockets[3].deliver(welcome);
    expect(socket.isOpen).toBe(true);
    expect(links.at(-1)).toMatchObject({ kind: 'open', sessionId: 's1' });
    expect(messages.map((m) => m.type)).toEqual(['welcome']);
    expect(socket.send({ type: 'ping', clientTimeMs: 1 })).toBe(true);
    factory.sockets[3].hubClose(1001);
    expect(links.at(-1)).toMatchObject({ kind: 'waiting', delayMs: 500 }); // a welcome resets the backoff
    expect(socket.send({ type: 'ping', clientTimeMs: 2 })).toBe(false);
  });

  it('stops on a camera refusal before welcome (badDeviceSecret) and not on an error after it (forbidden)', async () => {
    socket.start();
    factory.sockets[0].open();
    factory.sockets[0].deliver(welcome);
    factory.sockets[0].deliver({ type: 'error', code: 'forbidden', message: 'not for cameras', ref: 'setGrid' });
    expect(socket.isOpen).toBe(true);
    factory.sockets[0].hubClose(1006);
    await vi.advanceTimersByTimeAsync(500);
    factory.sockets[1].open();
    factory.sockets[1].deliver({ type: 'error', code: 'badDeviceSecret', message: 'phone-1 is held by a device that proved it' });
    expect(messages.at(-1)).toMatchObject({ type: 'error', code: 'badDeviceSecret' });
    expect(links.at(-1)).toEqual({ kind: 'refused', code: 'badDeviceSecret', message: 'phone-1 is held by a device that proved it' });
    expect(factory.sockets[1].closedWith?.code).toBe(1000);
    await vi.advanceTimersByTimeAsync(60_000);
    expect(factory.sockets).toHaveLength(2);
    socket.reconnectNow(); // the user's retry
    expect(factory.sockets).toHaveLength(3);
  });

  it('a message that fails validation is reported and the link stays', async () => {
    const invalid: string[] = [];
    const s = new HubSocket({
      url: 'wss://127.0.0.1/ws',
      createSocket: factory.createSocket,
      direction: 'hubToConsumer',
      hello: () => ({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'dashboard', token: 'admin' }),
      onLink: () => {},
      onMessage: () => {},
      onInvalid: (f) => invalid.push(f.code),
    });
    s.start();
    factory.sockets[0].open();
    factory.sockets[0].deliver({ ...welcome, role: 'dashboard' });
    factory.sockets[0].deliver({ type: 'poses', timeMs: 'soon', targets: [] });
    expect(invalid).toEqual(['badMessage']);
    expect(s.isOpen).toBe(true);
    s.close();
    expect(s.link).toEqual({ kind: 'closed' });
  });
});
