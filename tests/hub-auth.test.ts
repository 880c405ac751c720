import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { PROTOCOL_VERSION } from '@roundel/protocol';
import {
  TestClient,
  connect,
  connectCamera,
  connectDashboard,
  connectRobot,
  detections,
  sleep,
  startHub,
  type TestHub,
} from './hub-helpers.ts';

let hub: TestHub;
beforeAll(async () => {
  hub = await startHub({ helloTimeoutMs: 300 });
});
afterAll(async () => {
  await hub?.dispose();
});

/** Opens a socket, sends `first`, and returns everything it got until the hub closed it. */
async function unauthenticated(first: unknown) {
  const c = await TestClient.open(hub.wsUrl, hub);
  c.send(first);
  const closed = await c.waitClosed();
  return { messages: c.messages, closed };
}

describe('hello and tokens', () => {
  it('a message before hello gets one notAuthenticated error and the socket is closed', async () => {
    const r = await unauthenticated({ type: 'subscribe', targets: 'all' });
    expect(r.messages).toHaveLength(1);
    expect(r.messages[0]).toMatchObject({ type: 'error', code: 'notAuthenticated' });
    expect(r.closed.code).toBe(1008);
  });

  it('garbage before hello also gets exactly one error', async () => {
    const r = await unauthenticated('{not json');
    expect(r.messages.map((m) => m.code)).toEqual(['notAuthenticated']);
  });

  it('a wrong token gets badToken and nothing else, for every role', async () => {
    for (const role of ['camera', 'dashboard', 'robot']) {
      const r = await unauthenticated({
        type: 'hello',
        protocolVersion: PROTOCOL_VERSION,
        role,
        token: 'x'.repeat(43),
        deviceId: 'd',
        slot: 'r0c0',
      });
      expect(r.messages, role).toHaveLength(1);
      expect(r.messages[0]).toMatchObject({ type: 'error', code: 'badToken' });
    }
  });

  it('the read token does not open the dashboard, and a join token does not open a robot socket', async () => {
    await expect(connect(hub, { role: 'dashboard', token: hub.readToken })).rejects.toMatchObject({ code: 'badToken' });
    await expect(connect(hub, { role: 'robot', token: hub.joinToken('r0c0') })).rejects.toMatchObject({ code: 'badToken' });
  });

  it('a join token is only valid for its own slot', async () => {
    await expect(connect(hub, { role: 'camera', token: hub.joinToken('r0c1'), deviceId: 'p1', slot: 'r0c0' })).rejects.toMatchObject({
      code: 'badToken',
    });
  });

  it('a socket that never says hello is closed after helloTimeoutMs with notAuthenticated', async () => {
    const c = await TestClient.open(hub.wsUrl, hub);
    const closed = await c.waitClosed(3000);
    expect(closed.code).toBe(1008);
    expect(c.messages.map((m) => m.code)).toEqual(['notAuthenticated']);
  });

  it('an old or new protocol version is refused with clientTooOld / serverTooOld', async () => {
    const old = await unauthenticated({ type: 'hello', protocolVersion: PROTOCOL_VERSION - 1, role: 'robot', token: hub.readToken });
    expect(old.messages.map((m) => m.code)).toEqual(['clientTooOld']);
    const nu = await unauthenticated({ type: 'hello', protocolVersion: PROTOCOL_VERSION + 1, role: 'robot', token: hub.readToken });
    expect(nu.messages.map((m) => m.code)).toEqual(['serverTooOld']);
  });

  it('the right tokens open each role with a welcome', async () => {
    const d = await connectDashboard(hub);
    const r = await connectRobot(hub);
    const c = await connectCamera(hub, 'phone-welcome', 'r1c1');
    expect(d.messages[0]).toMatchObject({ type: 'welcome', role: 'dashboard', protocolVersion: PROTOCOL_VERSION });
    expect(r.messages[0]).toMatchObject({ type: 'welcome', role: 'robot' });
    expect(c.messages[0]).toMatchObject({ type: 'welcome', role: 'camera', slot: 'r1c1' });
    expect((c.messages[0].settings as { handoff: { edgeThreshold: number } }).handoff.edgeThreshold).toBe(0.15);
    // The dashboard gets the configuration right after its welcome.
    const config = await d.next('config');
    expect((config.slots as unknown[]).length).toBe(4);
    for (const x of [d, r, c]) x.close();
  });
});

describe('roles and bad messages', () => {
  it('a robot may not change the grid (forbidden), and its connection carries on', async () => {
    const r = await connectRobot(hub);
    r.send({ type: 'setGrid', grid: { rows: 1, cols: 1, spacingM: [1, 1] } });
    const err = await r.next('error');
    expect(err).toMatchObject({ code: 'forbidden' });
    r.send({ type: 'ping', clientTimeMs: 5 });
    expect(await r.next('pong')).toMatchObject({ clientTimeMs: 5 });
    r.close();
  });

  it('a camera may not subscribe (forbidden) and a robot may not send detections (forbidden)', async () => {
    const c = await connectCamera(hub, 'phone-roles', 'r0c1');
    c.send({ type: 'subscribe', targets: 'all' });
    expect(await c.next('error')).toMatchObject({ code: 'forbidden' });
    const r = await connectRobot(hub);
    r.send(detections(1));
    expect(await r.next('error')).toMatchObject({ code: 'forbidden' });
    c.close();
    r.close();
  });

  it('bad JSON, unknown types and schema failures get badJson / unknownType / badMessage naming the path', async () => {
    const c = await connectCamera(hub, 'phone-bad', 'r0c1');
    c.send('{"type": "detections", ');
    c.send({ type: 'teleport' });
    const bad = detections(1) as unknown as { targets: { ellipse: { a: unknown } }[] };
    bad.targets[0].ellipse.a = 'big';
    c.send(bad);
    c.send({ type: 'ping', clientTimeMs: Date.now() });
    await c.next('pong');
    const codes = c.messages.filter((m) => m.type === 'error').map((m) => m.code);
    expect(codes).toEqual(['badJson', 'unknownType', 'badMessage']);
    const schemaError = c.messages.filter((m) => m.type === 'error')[2];
    expect(schemaError.message).toContain('targets.0.ellipse.a');
    c.close();
  });

  it('a second hello gets duplicateHello and the session stays', async () => {
    const r = await connectRobot(hub);
    r.send({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'robot', token: hub.readToken });
    expect(await r.next('error')).toMatchObject({ code: 'duplicateHello' });
    r.send({ type: 'ping', clientTimeMs: 2 });
    await r.next('pong');
    r.close();
  });

  it('an oversized message gets tooLarge and the connection stays open', async () => {
    const r = await connectRobot(hub);
    r.send(JSON.stringify({ type: 'ping', clientTimeMs: 1, pad: 'x'.repeat(300 * 1024) }));
    expect(await r.next('error')).toMatchObject({ code: 'tooLarge' });
    r.send({ type: 'ping', clientTimeMs: 3 });
    expect(await r.next('pong')).toMatchObject({ clientTimeMs: 3 });
    r.close();
  });
});

describe('slots', () => {
  it('a camera without a slot gets the next free one, a reconnect gets its slot back, and a held slot is slotTaken', async () => {
    const local = await startHub();
    try {
      const a = await connect(local, { role: 'camera', token: local.joinToken('any'), deviceId: 'phone-a' });
      const b = await connect(local, { role: 'camera', token: local.joinToken('any'), deviceId: 'phone-b' });
      expect(a.messages[0].slot).toBe('r0c0');
      expect(b.messages[0].slot).toBe('r0c1');
      // Someone else asks for r0c0 while phone-a holds it.
      await expect(connectCamera(local, 'phone-c', 'r0c0')).rejects.toMatchObject({ code: 'slotTaken' });
      a.close();
      await a.waitClosed();
      await sleep(50);
      // phone-a reconnects without naming a slot and gets r0c0 back; a new phone gets r1c0.
      const a2 = await connect(local, { role: 'camera', token: local.joinToken('any'), deviceId: 'phone-a' });
      expect(a2.messages[0].slot).toBe('r0c0');
      const c = await connect(local, { role: 'camera', token: local.joinToken('any'), deviceId: 'phone-c' });
      expect(c.messages[0].slot).toBe('r1c0');
      // The admin token may force a held slot; the phone that held it is given another one.
      const forced = await connect(local, { role: 'camera', token: local.adminToken, deviceId: 'phone-d', slot: 'r0c1' });
      expect(forced.messages[0].slot).toBe('r0c1');
      expect(await b.next('slotAssigned')).toMatchObject({ slot: 'r1c1' });
      for (const x of [a2, b, c, forced]) x.close();
    } finally {
      await local.dispose();
    }
  });

  it('the dashboard moves a camera to another slot; the camera is told', async () => {
    const local = await startHub();
    try {
      const d = await connectDashboard(local);
      const cam = await connectCamera(local, 'phone-m', 'r0c0');
      d.send({ type: 'moveCamera', deviceId: 'phone-m', slot: 'r1c1', requestId: 'mv1' });
      expect(await d.next('ack')).toMatchObject({ ref: 'moveCamera', requestId: 'mv1' });
      expect(await cam.next('slotAssigned')).toMatchObject({ slot: 'r1c1' });
      d.send({ type: 'moveCamera', deviceId: 'nobody', slot: 'r0c0' });
      expect(await d.next('error')).toMatchObject({ code: 'unknownCamera' });
      d.send({ type: 'moveCamera', deviceId: 'phone-m', slot: 'r9c9' });
      expect(await d.nextNew((m) => m.type === 'error' && m.code === 'unknownSlot')).toBeTruthy();
      cam.close();
      d.close();
    } finally {
      await local.dispose();
    }
  });

  it('every slot of a full grid held by connected phones gives noFreeSlot', async () => {
    const local = await startHub();
    try {
      const d = await connectDashboard(local);
      d.send({ type: 'setGrid', grid: { rows: 1, cols: 1, spacingM: [1, 1] } });
      await d.next('ack');
      const a = await connect(local, { role: 'camera', token: local.joinToken('any'), deviceId: 'only' });
      await expect(connect(local, { role: 'camera', token: local.joinToken('any'), deviceId: 'extra' })).rejects.toMatchObject({
        code: 'noFreeSlot',
      });
      a.close();
      d.close();
    } finally {
      await local.dispose();
    }
  });
});

describe('rate limits', () => {
  it('a robot flooding pings gets rateLimited, and the socket is closed after sustained abuse', async () => {
    const local = await startHub({ consumerRatePerS: 20 });
    try {
      const r = await connectRobot(local);
      for (let i = 0; i < 60; i++) r.send({ type: 'ping', clientTimeMs: i });
      await r.next((m) => m.type === 'error' && m.code === 'rateLimited');
      const pongs = r.messages.filter((m) => m.type === 'pong').length;
      expect(pongs).toBeLessThanOrEqual(21);
      for (let i = 0; i < 200; i++) r.send({ type: 'ping', clientTimeMs: i });
      const closed = await r.waitClosed();
      expect(closed.code).toBe(1008);
    } finally {
      await local.dispose();
    }
  });
});
