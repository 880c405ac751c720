// Clock sync with four timestamps, device reports, refused joins, lost calibrations and recording downloads,
// through a real hub on port 0 and real sockets.
import { mkdtempSync, rmSync } from 'node:fs';
import { request } from 'node:https';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { McapStreamReader } from '@mcap/core';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import type { CameraInfo, Cameras, ErrorMessage, Pose } from '@roundel/protocol';
import { ClockDrift, driftMsPerMin, lastPongProblem } from './camera-health.ts';
import { createHub, type Hub } from './hub/hub.ts';
import { createLogger } from './log.ts';
import { HubClient as Client, SimWorld, stillPath, type HubMessage as Msg } from './sim/index.ts';

const ADMIN = 'camera-health-admin-token-0123456789';
const sleep = (ms: number) => new Promise((r) => setTimeout(r, ms));

function get(url: string): Promise<{ status: number; headers: Record<string, string | string[] | undefined>; body: Buffer }> {
  return new Promise((resolve, reject) => {
    request(url, { rejectUnauthorized: false, family: 4 }, (res) => {
      const chunks: Buffer[] = [];
      res.on('data', (c: Buffer) => chunks.push(c));
      res.on('end', () => resolve({ status: res.statusCode ?? 0, headers: res.headers, body: Buffer.concat(chunks) }));
    })
      .on('error', reject)
      .end();
  });
}

const camOf = (m: Msg, deviceId: string) => (m as unknown as Cameras).cameras.find((c) => c.deviceId === deviceId);

let hub: Hub;
let dataDir: string;
let dash: Client;

beforeAll(async () => {
  dataDir = mkdtempSync(join(tmpdir(), 'roundel-camera-health-'));
  hub = await createHub({ port: 0, host: '127.0.0.1', dataDir, adminToken: ADMIN, logger: createLogger('error') });
  dash = await Client.hello(hub.wsUrl, { role: 'dashboard', token: ADMIN });
  await dash.next((m) => m.type === 'welcome');
  dash.send({ type: 'setGrid', requestId: 'g', grid: { rows: 1, cols: 2, spacingM: [2.2, 1.6] } });
  await dash.next((m) => m.type === 'ack' && m.ref === 'setGrid');
}, 30_000);

afterAll(async () => {
  dash?.close();
  await hub?.close();
  rmSync(dataDir, { recursive: true, force: true });
});

describe('clock sync with four timestamps (ping.lastPong)', () => {
  it('estimates a +3 s camera clock within a few ms through real sockets, and poses carry a sane latency', async () => {
    const OFFSET_MS = 3000; // camera clock = hub clock + 3 s
    const world = new SimWorld({ rows: 1, cols: 1, startTimeMs: Date.now() + 300, targets: [{ path: stillPath([0.2, 0.1]) }] });
    world.cameras[0].clockOffsetMs = OFFSET_MS;
    const cam = await Client.hello(hub.wsUrl, { role: 'camera', token: ADMIN, deviceId: 'clock-cam', slot: 'r0c0', name: 'clock' });
    await cam.next((m) => m.type === 'welcome');
    const robot = await Client.hello(hub.wsUrl, { role: 'robot', token: ADMIN });
    await robot.next((m) => m.type === 'welcome');
    const camNow = () => Date.now() + OFFSET_MS;
    let lastPong: { clientSendMs: number; serverTimeMs: number; clientReceiveMs: number } | undefined;
    cam.ws.on('message', (d) => {
      const m = JSON.parse(String(d));
      if (m.type === 'pong') lastPong = { clientSendMs: m.clientTimeMs, serverTimeMs: m.serverTimeMs, clientReceiveMs: camNow() };
      if (m.type === 'pause' || m.type === 'resume') world.apply('sim-r0c0', m);
    });
    const end = Date.now() + 2500;
    let lastPingMs = 0;
    while (Date.now() < end) {
      for (const m of world.step()) {
        const wait = m.receiveTimeMs - Date.now();
        if (wait > 1) await sleep(wait);
        cam.send(m.message);
      }
      if (Date.now() - lastPingMs > 100) {
        lastPingMs = Date.now();
        cam.send(lastPong ? { type: 'ping', clientTimeMs: camNow(), lastPong } : { type: 'ping', clientTimeMs: camNow() });
      }
      const ahead = world.timeMs - Date.now();
      if (ahead > 1) await sleep(ahead);
    }
    const msg = await dash.next((m) => m.type === 'cameras' && (camOf(m, 'clock-cam')?.clock?.samples ?? 0) >= 10, 3000, true);
    const clock = camOf(msg, 'clock-cam')!.clock!;
    expect(clock.rttMs).not.toBeNull();
    expect(clock.rttMs!).toBeLessThan(20);
    expect(Math.abs(clock.offsetMs - -OFFSET_MS)).toBeLessThan(5);
    // targets in view are the coordinator's: its camera sees the one still target
    expect(camOf(msg, 'clock-cam')!.targetsInView).toBe(1);
    const poses = robot.messages.filter((m) => m.type === 'poses').flatMap((m) => m.targets as Pose[]);
    expect(poses.length).toBeGreaterThan(10);
    const late = poses.slice(-20).map((p) => p.latencyMs);
    // sim: 5 ms processing + 1 ms network; a wrong offset would show as ~3000 ms (or clamped to 0)
    for (const l of late) {
      expect(l).toBeGreaterThanOrEqual(0);
      expect(l).toBeLessThan(60);
    }
    expect(late.some((l) => l >= 3)).toBe(true);
    // a forged lastPong is answered with badMessage, the connection carries on
    cam.send({
      type: 'ping',
      clientTimeMs: camNow(),
      lastPong: { clientSendMs: camNow(), serverTimeMs: Date.now() + 60_000, clientReceiveMs: camNow() },
    });
    const err = await cam.next((m): m is ErrorMessage => m.type === 'error' && m.ref === 'ping', 3000, true);
    expect(err.code).toBe('badMessage');
    cam.send({ type: 'ping', clientTimeMs: camNow() });
    await cam.next((m) => m.type === 'pong', 3000, true);
    robot.close();
    cam.close();
    // gone from the coordinator: offline, nothing in view, no clock
    const gone = await dash.next((m) => m.type === 'cameras' && camOf(m, 'clock-cam')?.connected === false, 3000, true);
    expect(camOf(gone, 'clock-cam')).toMatchObject({ state: 'offline', targetsInView: 0 });
    expect(camOf(gone, 'clock-cam')!.clock).toBeUndefined();
  }, 20_000);

  it('rejects unusable samples and fits drift in ms per minute', () => {
    const now = 1_000_000;
    expect(lastPongProblem({ clientSendMs: 10, serverTimeMs: now - 5, clientReceiveMs: 12 }, now)).toBeNull();
    expect(lastPongProblem({ clientSendMs: 10, serverTimeMs: now - 5, clientReceiveMs: 9 }, now)).toMatch(/before/);
    expect(lastPongProblem({ clientSendMs: 10, serverTimeMs: now + 500, clientReceiveMs: 12 }, now)).toMatch(/serverTimeMs/);
    // offset grows 6 ms per minute, one sample every 10 s
    const samples = Array.from({ length: 12 }, (_, i) => ({ hubMs: now + i * 10_000, offsetMs: -3000 + i, rttMs: 2 + (i % 3) }));
    expect(driftMsPerMin(samples)).toBeCloseTo(6, 1);
    expect(driftMsPerMin(samples.slice(0, 2))).toBeNull();
  });

  it("shows the coordinator's clock with the device's drift, and nothing before a full sample", () => {
    const drift = new ClockDrift();
    expect(drift.info('d', { offsetMs: -3000, rttMs: 2 })).toBeUndefined(); // no sample of this device yet
    for (let i = 0; i < 12; i++) drift.add('d', 1_000_000 + i * 10_000, { offsetMs: -3000 + i, rttMs: 2 + (i % 3) });
    expect(drift.info('d', null)).toBeUndefined(); // no camera in the coordinator
    expect(drift.info('d', { offsetMs: -2990.04, rttMs: null })).toBeUndefined(); // one-way bound only
    expect(drift.info('d', { offsetMs: -2988.96, rttMs: 2.04 })).toEqual({ offsetMs: -2989, rttMs: 2, driftMsPerMin: 6, samples: 12 });
  });
});

describe('device reports, refused joins and lost calibrations in `cameras`', () => {
  it('stores the deviceReport, names a second phone on a taken slot, flags a lost calibration', async () => {
    const a = await Client.hello(hub.wsUrl, { role: 'camera', token: hub.joinToken('r0c1'), deviceId: 'phone-a', slot: 'r0c1', name: 'A' });
    await a.next((m) => m.type === 'welcome');
    a.send({ type: 'status', state: 'searching', fps: 30, msPerFrame: 4, resolution: { width: 640, height: 480 } });
    a.send({
      type: 'deviceReport',
      results: [
        { width: 640, height: 480, fps: 30, msPerFrame: 2.1 },
        { width: 1280, height: 720, fps: 24.5, msPerFrame: 9.8 },
      ],
      userAgent: 'test',
    });
    await a.next((m) => m.type === 'ack' && m.ref === 'deviceReport');
    let m = await dash.next((x) => x.type === 'cameras' && camOf(x, 'phone-a')?.deviceReport !== undefined, 3000);
    expect(camOf(m, 'phone-a')!.deviceReport!.results.map((r) => `${r.width}x${r.height}@${r.fps}`)).toEqual([
      '640x480@30',
      '1280x720@24.5',
    ]);

    const b = await Client.hello(hub.wsUrl, { role: 'camera', token: hub.joinToken('r0c1'), deviceId: 'phone-b', slot: 'r0c1', name: 'B' });
    const err = await b.next((x) => x.type === 'error');
    expect(err.code).toBe('slotTaken');
    m = await dash.next(
      (x) => x.type === 'cameras' && ((x as unknown as Cameras).rejected ?? []).some((r) => r.deviceId === 'phone-b'),
      3000,
    );
    const rej = (m as unknown as Cameras).rejected!.find((r) => r.deviceId === 'phone-b')!;
    expect(rej).toMatchObject({ slot: 'r0c1', code: 'slotTaken', heldBy: 'phone-a', name: 'B' });

    a.send({
      type: 'calibration',
      calibration: {
        width: 640,
        height: 480,
        fx: 500,
        fy: 500,
        cx: 319.5,
        cy: 239.5,
        k1: 0,
        k2: 0,
        p1: 0,
        p2: 0,
        k3: 0,
        rms: 0.3,
        views: 12,
        createdAt: new Date().toISOString(),
      },
    });
    await a.next((x) => x.type === 'ack' && x.ref === 'calibration');
    m = await dash.next((x) => x.type === 'cameras' && camOf(x, 'phone-a')?.calibration !== null, 3000, true);
    expect(camOf(m, 'phone-a')!.calibrationLost).toBeUndefined();
    a.send({ type: 'status', state: 'searching', fps: 30, msPerFrame: 4, resolution: { width: 1280, height: 720 } });
    m = await dash.next((x) => x.type === 'cameras' && camOf(x, 'phone-a')?.calibrationLost === true, 3000, true);
    expect((camOf(m, 'phone-a') as CameraInfo).calibration).toBeNull();
    a.close();
    b.close();
  });
});

describe('recording downloads (/api/recordings)', () => {
  it('lists recordings with size and duration and downloads CSV and MCAP that parse; no token, no traversal', async () => {
    const world = new SimWorld({
      rows: 1,
      cols: 1,
      startTimeMs: Date.now() + 200,
      targets: [{ path: stillPath([0.1, 0.1]) }, { path: stillPath([-0.3, 0.2]) }],
    });
    const cam = await Client.hello(hub.wsUrl, { role: 'camera', token: ADMIN, deviceId: 'rec-cam', slot: 'r0c0' });
    await cam.next((m) => m.type === 'welcome');
    dash.send({ type: 'recording', requestId: 'r1', action: 'start' });
    await dash.next((m) => m.type === 'ack' && m.ref === 'recording', 3000, true);
    const during = JSON.parse(String((await get(`${hub.url}/api/recordings?token=${ADMIN}`)).body)).recordings;
    expect(during[0].active).toBe(true);
    const refused = await get(`${hub.url}/api/recordings/${during[0].files[0].name}?token=${ADMIN}`);
    expect(refused.status).toBe(409);
    const end = Date.now() + 1500;
    while (Date.now() < end) {
      for (const m of world.step()) {
        const wait = m.receiveTimeMs - Date.now();
        if (wait > 1) await sleep(wait);
        cam.send(m.message);
      }
      const ahead = world.timeMs - Date.now();
      if (ahead > 1) await sleep(ahead);
    }
    dash.send({ type: 'recording', requestId: 'r2', action: 'stop' });
    await dash.next((m) => m.type === 'ack' && m.ref === 'recording', 3000, true);
    cam.close();

    const list = await get(`${hub.url}/api/recordings?token=${ADMIN}`);
    expect(list.status).toBe(200);
    const rec = JSON.parse(String(list.body)).recordings[0];
    expect(rec.active).toBe(false);
    expect(rec.files.map((f: { format: string }) => f.format)).toEqual(['csv', 'mcap']);
    expect(rec.durationMs).toBeGreaterThan(800);
    expect(rec.durationMs).toBeLessThan(2500);
    expect(rec.rows).toBeGreaterThan(20);
    expect(rec.bytes).toBe(rec.files[0].bytes + rec.files[1].bytes);

    const csv = await get(`${hub.url}/api/recordings/${encodeURIComponent(rec.files[0].name)}?token=${ADMIN}`);
    expect(csv.status).toBe(200);
    expect(csv.headers['content-disposition']).toBe(`attachment; filename="${rec.files[0].name}"`);
    const lines = String(csv.body).trim().split('\n');
    expect(lines[0]).toMatch(/^time_ms,target,x,y,z/);
    expect(lines.length - 1).toBe(rec.rows);
    expect(lines.slice(1).every((l) => l.split(',').length === lines[0].split(',').length)).toBe(true);
    expect(csv.body.length).toBe(rec.files[0].bytes);

    const mcap = await get(`${hub.url}/api/recordings/${encodeURIComponent(rec.files[1].name)}?token=${ADMIN}`);
    expect(mcap.status).toBe(200);
    expect(mcap.headers['content-disposition']).toContain('.mcap"');
    const reader = new McapStreamReader();
    reader.append(new Uint8Array(mcap.body));
    let messages = 0,
      footer = false;
    for (let r; (r = reader.nextRecord());) {
      if (r.type === 'Message') messages++;
      if (r.type === 'Footer') footer = true;
    }
    expect(footer).toBe(true);
    expect(messages).toBeGreaterThan(20);

    expect((await get(`${hub.url}/api/recordings`)).status).toBe(401);
    expect((await get(`${hub.url}/api/recordings/${rec.files[0].name}`)).status).toBe(401);
    for (const bad of ['..%2F..%2Fsettings.json', '%2e%2e%2fslots.json', '..%5Cslots.json', 'nope.csv', 'slots.json', '.hidden.csv']) {
      const r = await get(`${hub.url}/api/recordings/${bad}?token=${ADMIN}`);
      expect([400, 404], bad).toContain(r.status);
      expect(String(r.body)).not.toContain('"rows"');
    }
  }, 20_000);
});
