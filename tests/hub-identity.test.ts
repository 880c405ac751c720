// Identity: a deviceId proves nothing without the device secret of its first join; join tokens rotate per slot and
// the read token can be revoked, from the dashboard.
import WebSocket from 'ws';
import { afterEach, describe, expect, it } from 'vitest';
import {
  TestClient,
  connect,
  connectCamera,
  connectDashboard,
  connectRobot,
  sleep,
  startHub,
  storedDeviceSecret,
  type TestHub,
} from './hub-helpers.ts';

let hub: TestHub | undefined;
afterEach(async () => {
  await hub?.dispose();
  hub = undefined;
});

const slotOf = async (h: TestHub, deviceId: string) => {
  const d = await connectDashboard(h);
  const cfg = await d.next('config');
  d.close();
  return (cfg.slots as { slot: string; deviceId: string | null }[]).find((s) => s.deviceId === deviceId)?.slot ?? null;
};

describe('device secrets', () => {
  it("a hello with another phone's deviceId (another slot's join token, or the any token) leaves that phone connected and in its slot", async () => {
    hub = await startHub({ tls: false });
    const d = await connectDashboard(hub);
    d.send({ type: 'setGrid', requestId: 'g', grid: { rows: 1, cols: 4, spacingM: [1, 1] } });
    await d.next((m) => m.type === 'ack' && m.ref === 'setGrid');
    const victim = await connectCamera(hub, 'phone-r0c3', 'r0c3');
    const secret = victim.messages[0].deviceSecret as string;
    expect(secret).toMatch(/^[A-Za-z0-9_-]{32}$/);
    expect(storedDeviceSecret(hub, 'phone-r0c3')).toBe(secret);

    const attempts = [
      { token: hub.joinToken('r0c0'), slot: 'r0c0' },
      { token: hub.joinToken('any') },
      { token: hub.joinToken('any'), slot: 'r0c3' },
      { token: hub.joinToken('any'), deviceSecret: 'A'.repeat(32) },
      { token: hub.joinToken('r0c3'), slot: 'r0c3', deviceSecret: secret.slice(0, -1) + (secret.endsWith('A') ? 'B' : 'A') },
    ];
    for (const a of attempts) {
      const err = await connect(hub, { role: 'camera', deviceId: 'phone-r0c3', deviceSecret: undefined, ...a }).then(
        () => null,
        (e: { code: string; message: string }) => e,
      );
      expect(err?.code, JSON.stringify(a)).toBe('badDeviceSecret');
      expect(err?.message).toMatch(/belongs to a phone that joined before/);
    }
    await sleep(100);
    expect(victim.closed).toBeNull();
    expect(await slotOf(hub, 'phone-r0c3')).toBe('r0c3');
    victim.send({ type: 'ping', clientTimeMs: Date.now() });
    expect(await victim.nextNew('pong')).toBeTruthy();
    // The dashboard is told who tried.
    const cams = await d.nextNew(
      (m) =>
        m.type === 'cameras' && Array.isArray(m.rejected) && (m.rejected as { code: string }[]).some((r) => r.code === 'badDeviceSecret'),
      2000,
    );
    expect(cams).toBeTruthy();

    // Offline, its slot still cannot be claimed with its deviceId alone.
    victim.close();
    await victim.waitClosed();
    await expect(
      connect(hub, { role: 'camera', token: hub.joinToken('any'), deviceId: 'phone-r0c3', deviceSecret: undefined }),
    ).rejects.toMatchObject({ code: 'badDeviceSecret' });
    // The phone itself, with its secret: its slot back, and no new secret.
    const back = await connect(hub, { role: 'camera', token: hub.joinToken('any'), deviceId: 'phone-r0c3' });
    expect(back.messages[0]).toMatchObject({ type: 'welcome', slot: 'r0c3' });
    expect(back.messages[0].deviceSecret).toBeUndefined();
    // Its own newer connection replaces the older one.
    const again = await connect(hub, { role: 'camera', token: hub.joinToken('r0c3'), deviceId: 'phone-r0c3', slot: 'r0c3' });
    expect((await back.waitClosed()).code).toBe(4000);
    expect(again.messages[0]).toMatchObject({ slot: 'r0c3' });
    d.close();
    again.close();
  });

  it('the secret survives a restart (devices.json keeps only its SHA-256)', async () => {
    hub = await startHub({ tls: false });
    const cam = await connectCamera(hub, 'phone-x', 'r0c1');
    const secret = cam.messages[0].deviceSecret as string;
    cam.close();
    const dataDir = hub.dataDir;
    await hub.close();
    const { readFileSync } = await import('node:fs');
    const devices = readFileSync(`${dataDir}/devices.json`, 'utf8');
    expect(devices).not.toContain(secret);
    expect(devices).toMatch(/"secretSha256": "[0-9a-f]{64}"/);
    hub = await startHub({ tls: false, dataDir });
    await expect(
      connect(hub, { role: 'camera', token: hub.joinToken('r0c1'), slot: 'r0c1', deviceId: 'phone-x', deviceSecret: undefined }),
    ).rejects.toMatchObject({ code: 'badDeviceSecret' });
    const ok = await connect(hub, {
      role: 'camera',
      token: hub.joinToken('r0c1'),
      slot: 'r0c1',
      deviceId: 'phone-x',
      deviceSecret: secret,
    });
    expect(ok.messages[0]).toMatchObject({ slot: 'r0c1' });
    ok.close();
  });
});

describe('token rotation from the dashboard', () => {
  it("rotating one slot's join token refuses the old one, keeps every other slot's, and lasts across a restart", async () => {
    hub = await startHub({ tls: false });
    const old = { r0c1: hub.joinToken('r0c1'), r0c0: hub.joinToken('r0c0'), any: hub.joinToken('any') };
    const d = await connectDashboard(hub);
    const from = d.messages.length;
    d.send({ type: 'rotateJoinToken', requestId: 'rot', slot: 'r0c1' });
    expect(await d.next((m) => m.type === 'ack' && m.ref === 'rotateJoinToken', 5000, from)).toMatchObject({ requestId: 'rot' });
    const config = await d.next('config', 5000, from);
    const fresh = hub.joinToken('r0c1');
    expect(fresh).not.toBe(old.r0c1);
    expect((config.slots as { slot: string; joinUrl: string }[]).find((s) => s.slot === 'r0c1')?.joinUrl).toContain(`token=${fresh}`);
    await expect(connect(hub, { role: 'camera', token: old.r0c1, slot: 'r0c1', deviceId: 'p1' })).rejects.toMatchObject({
      code: 'badToken',
    });
    (await connect(hub, { role: 'camera', token: fresh, slot: 'r0c1', deviceId: 'p1' })).close();
    expect(hub.joinToken('r0c0')).toBe(old.r0c0);
    expect(hub.joinToken('any')).toBe(old.any);
    d.send({ type: 'rotateJoinToken', slot: 'r9c9' });
    expect(await d.nextNew('error')).toMatchObject({ code: 'unknownSlot', ref: 'rotateJoinToken' });
    const robot = await connectRobot(hub);
    robot.send({ type: 'rotateJoinToken', slot: 'r0c0' });
    expect(await robot.next('error')).toMatchObject({ code: 'forbidden' });
    robot.close();
    d.close();
    const dataDir = hub.dataDir;
    await hub.close();
    hub = await startHub({ tls: false, dataDir });
    expect(hub.joinToken('r0c1')).toBe(fresh);
    expect(hub.joinToken('r0c0')).toBe(old.r0c0);
  });

  it('revoking the read token closes the robots and rosbridge clients holding it; the new one works, admin robots stay', async () => {
    hub = await startHub({ tls: false });
    const oldRead = hub.readToken;
    const robot = await connectRobot(hub);
    const adminRobot = await connect(hub, { role: 'robot', token: hub.adminToken });
    const ros = await TestClient.open(`${hub.rosbridgeUrl}?token=${oldRead}`, hub);
    const d = await connectDashboard(hub);
    const from = d.messages.length;
    d.send({ type: 'rotateReadToken', requestId: 'rr' });
    expect(await d.next((m) => m.type === 'ack' && m.ref === 'rotateReadToken', 5000, from)).toMatchObject({ requestId: 'rr' });
    const config = await d.next('config', 5000, from);
    const newRead = config.readToken as string;
    expect(newRead).toBe(hub.readToken);
    expect(newRead).not.toBe(oldRead);
    expect(await robot.waitClosed()).toMatchObject({ code: 1008 });
    expect(robot.messages.at(-1)).toMatchObject({ type: 'error', code: 'badToken' });
    expect((await ros.waitClosed()).code).toBe(1008);
    expect(adminRobot.closed).toBeNull();
    await expect(connect(hub, { role: 'robot', token: oldRead })).rejects.toMatchObject({ code: 'badToken' });
    const status = await new Promise<number>((resolve) => {
      const ws = new WebSocket(`${hub!.rosbridgeUrl}?token=${oldRead}`);
      ws.on('unexpected-response', (_q, res) => resolve(res.statusCode ?? 0));
      ws.on('open', () => resolve(101));
      ws.on('error', () => undefined);
    });
    expect(status).toBe(401);
    (await connect(hub, { role: 'robot', token: newRead })).close();
    (await TestClient.open(`${hub.rosbridgeUrl}?token=${newRead}`, hub)).close();
    const dataDir = hub.dataDir;
    adminRobot.close();
    d.close();
    await hub.close();
    hub = await startHub({ tls: false, dataDir });
    expect(hub.readToken).toBe(newRead);
  });
});
