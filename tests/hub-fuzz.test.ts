// Fuzzing every role's socket with malformed, truncated, oversized and wrongly typed messages; and checking that
// nothing can be read without a token.
import { request } from 'node:https';
import WebSocket from 'ws';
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
import { rng, type Rng } from './fuzz-rng.ts';

const MAX_BYTES = 4096;

const calibration = {
  width: 1280,
  height: 720,
  fx: 1000,
  fy: 1000,
  cx: 640,
  cy: 360,
  k1: 0,
  k2: 0,
  p1: 0,
  p2: 0,
  k3: 0,
  rms: 0.2,
  views: 12,
  createdAt: '2026-12-12T10:00:00.000Z',
};

const VALID: Record<'camera' | 'dashboard' | 'robot', () => Record<string, unknown>[]> = {
  camera: () => [
    detections(1),
    {
      type: 'status',
      state: 'active',
      fps: 30,
      msPerFrame: 5,
      resolution: { width: 1280, height: 720 },
      battery: { level: 0.5, charging: false },
    },
    { type: 'calibration', calibration: structuredClone(calibration) },
    { type: 'deviceReport', results: [{ width: 1280, height: 720, fps: 30, msPerFrame: 4 }] },
    { type: 'ping', clientTimeMs: 123 },
  ],
  dashboard: () => [
    { type: 'subscribe', targets: ['t1', 't2'], streams: ['poses'] },
    { type: 'ping', clientTimeMs: 5 },
    { type: 'setGrid', requestId: 'r', grid: { rows: 2, cols: 2, spacingM: [1, 1] } },
    { type: 'moveCamera', deviceId: 'x', slot: 'r0c1' },
    { type: 'setSettings', handoff: { edgeThreshold: 0.2 }, detector: { maxFps: 20 } },
    { type: 'setWorldFrame', worldFrame: { source: 'manual', originSlot: 'r0c0', transform: { theta: 0, tx: 0, ty: 0 } } },
    { type: 'recording', action: 'start', formats: ['csv'] },
  ],
  robot: () => [
    { type: 'subscribe', targets: 'all' },
    { type: 'ping', clientTimeMs: 9 },
  ],
};

/** Messages that are valid for some other role only → `forbidden`. */
const FOREIGN: Record<'camera' | 'dashboard' | 'robot', () => Record<string, unknown>[]> = {
  camera: () => [
    { type: 'subscribe', targets: 'all' },
    { type: 'setGrid', grid: { rows: 1, cols: 1, spacingM: [1, 1] } },
    { type: 'recording', action: 'stop' },
  ],
  dashboard: () => [detections(2), { type: 'status', state: 'paused', fps: 0, msPerFrame: 0, resolution: { width: 640, height: 480 } }],
  robot: () => [detections(3), ...VALID.dashboard().filter((m) => m.type !== 'ping' && m.type !== 'subscribe')],
};

/** Every path (below the root `type`) of a JSON value. */
function paths(v: unknown, prefix: (string | number)[] = []): (string | number)[][] {
  const out: (string | number)[][] = [];
  if (Array.isArray(v))
    v.forEach((x, i) => {
      out.push([...prefix, i]);
      out.push(...paths(x, [...prefix, i]));
    });
  else if (v && typeof v === 'object')
    for (const [k, x] of Object.entries(v)) {
      if (prefix.length === 0 && k === 'type') continue;
      out.push([...prefix, k]);
      out.push(...paths(x, [...prefix, k]));
    }
  return out;
}

/** A value no schema field of `v`'s kind accepts. */
function wrongType(v: unknown, r: Rng): unknown {
  if (typeof v === 'number') return r.pick(['12', 'NaN', true, null, [], {}]);
  if (typeof v === 'string') return r.pick([42, false, {}, null]);
  if (typeof v === 'boolean') return r.pick(['true', 1, []]);
  if (Array.isArray(v)) return r.pick(['list', 7, { 0: 1 }]);
  if (v === null) return r.pick(['null', 0, false]);
  return r.pick([7, 'object', true]);
}

function setPath(obj: Record<string, unknown>, path: (string | number)[], value: unknown): void {
  let cur: Record<string | number, unknown> = obj;
  for (let i = 0; i < path.length - 1; i++) cur = cur[path[i]] as Record<string | number, unknown>;
  cur[path[path.length - 1]] = value;
}

interface Case {
  data: string | Buffer;
  code: string;
}

/** One malformed message for a role's socket with the error code the hub must answer. */
function fuzzCase(role: 'camera' | 'dashboard' | 'robot', r: Rng): Case {
  const kind = r.int(10);
  const base = r.pick(VALID[role]());
  switch (kind) {
    case 0:
    case 1: {
      // truncated JSON
      const text = JSON.stringify(base);
      return { data: text.slice(0, r.int(text.length)), code: 'badJson' };
    }
    case 2:
    case 3:
    case 4: {
      // a field of the wrong type, anywhere in the message
      const ps = paths(base);
      const p = r.pick(ps);
      let cur: unknown = base;
      for (const k of p) cur = (cur as Record<string | number, unknown>)[k];
      setPath(base, p, wrongType(cur, r));
      return { data: JSON.stringify(base), code: 'badMessage' };
    }
    case 5: // oversized (still under ws maxPayload)
      return { data: JSON.stringify({ ...base, pad: 'x'.repeat(MAX_BYTES + r.int(3 * MAX_BYTES)) }), code: 'tooLarge' };
    case 6: // unknown type, or the type of another role
      if (r.next() < 0.5)
        return {
          data: JSON.stringify({ ...base, type: r.pick(['teleport', 'Detections', '', 'x'.repeat(100), 'welcome', 'poses', 'pause']) }),
          code: 'unknownType',
        };
      return { data: JSON.stringify(r.pick(FOREIGN[role]())), code: 'forbidden' };
    case 7: // JSON that is not an object with a string type
      return {
        data: r.pick([
          '123',
          '"hello"',
          'null',
          'true',
          '[]',
          '[{"type":"ping","clientTimeMs":1}]',
          '{"type":5}',
          '{}',
          '{"clientTimeMs":1}',
          '['.repeat(1500) + ']'.repeat(1500),
        ]),
        code: 'badMessage',
      };
    case 8: {
      // binary frame that is not UTF-8
      const b = Buffer.alloc(1 + r.int(200));
      for (let i = 0; i < b.length; i++) b[i] = r.int(256);
      b[0] = 0xff;
      return { data: b, code: 'badJson' };
    }
    default: {
      // numbers out of range / NaN-ish values in otherwise valid JSON
      if (role === 'camera') {
        const d = detections(1) as unknown as { frameWidth: number; targets: { score: number; ellipse: { b: number } }[] };
        const which = r.int(3);
        if (which === 0) d.frameWidth = -5;
        else if (which === 1) d.targets[0].score = 7;
        else d.targets[0].ellipse.b = 0;
        return { data: JSON.stringify(d), code: 'badMessage' };
      }
      return { data: JSON.stringify({ type: 'subscribe', targets: r.pick(['some', ['bad id!'], [1, 2]]) }), code: 'badMessage' };
    }
  }
}

/** Sends `count` fuzz messages in batches and checks each error reply's code, in order. */
async function fuzzSocket(client: TestClient, role: 'camera' | 'dashboard' | 'robot', count: number, seed: number) {
  const r = rng(seed);
  const expected: string[] = [];
  const errors = () => client.messages.filter((m) => m.type === 'error');
  const errorCount = () => client.counts.get('error') ?? 0;
  const batch = 1000;
  for (let sent = 0; sent < count; sent += batch) {
    for (let i = 0; i < batch && sent + i < count; i++) {
      const c = fuzzCase(role, r);
      expected.push(c.code);
      client.ws.send(c.data, { binary: Buffer.isBuffer(c.data) });
    }
    const want = expected.length;
    const deadline = Date.now() + 20_000;
    while (errorCount() < want) {
      if (client.closed) throw new Error(`${role} socket closed after ${errorCount()} errors: ${JSON.stringify(client.closed)}`);
      if (Date.now() > deadline)
        throw new Error(`${role}: only ${errorCount()} of ${want} replies; last sent ${String(expected.slice(-3))}`);
      await sleep(5);
    }
  }
  const got = errors().map((m) => m.code as string);
  return { expected, got };
}

describe('fuzz', () => {
  let hub: TestHub;
  beforeAll(async () => {
    // Plain WS: this suite is about message handling, and TLS would double its run time (the TLS path is covered elsewhere).
    hub = await startHub({
      tls: false,
      maxMessageBytes: MAX_BYTES,
      cameraRatePerS: 10_000_000,
      consumerRatePerS: 10_000_000,
      cameraBudgetMsPerS: 1000,
    });
  });
  afterAll(async () => {
    await hub?.dispose();
  });

  it('≥ 100,000 bad messages across every role: each gets its error code, nothing crashes, valid clients keep receiving poses', async () => {
    // A valid camera and robot that must not notice the fuzzing.
    const goodCam = await connectCamera(hub, 'good-phone', 'r1c1');
    const goodRobot = await connectRobot(hub);
    let frame = 0;
    const feed = setInterval(() => goodCam.send(detections(frame++, [0.05, 0.05, 2])), 20);
    await goodRobot.next('poses', 5000);
    const posesBefore = goodRobot.messages.filter((m) => m.type === 'poses').length;

    const cam = await connectCamera(hub, 'fuzz-phone', 'r0c0');
    const dash = await connectDashboard(hub);
    const robot = await connectRobot(hub);
    const ros = await TestClient.open(`${hub.rosbridgeUrl}?token=${hub.readToken}`, hub);

    const rosFuzz = (async () => {
      const r = rng(99);
      let sent = 0;
      const expected: string[] = [];
      for (let b = 0; b < 10; b++) {
        for (let i = 0; i < 1000; i++) {
          const k = r.int(5);
          const sub = { op: 'subscribe', id: `s${i}`, topic: '/roundel/t1/pose', type: 'geometry_msgs/PoseStamped' };
          if (k === 0) {
            const t = JSON.stringify(sub);
            ros.ws.send(t.slice(0, r.int(t.length)));
            expected.push('badJson');
          } else if (k === 1) {
            ros.ws.send(JSON.stringify({ op: r.pick(['fly', 'auth', 'png', '']) }));
            expected.push('unknownType');
          } else if (k === 2) {
            ros.ws.send(JSON.stringify({ ...sub, topic: r.pick([5, null, [], '']) }));
            expected.push('badMessage');
          } else if (k === 3) {
            ros.ws.send(JSON.stringify({ ...sub, pad: 'x'.repeat(MAX_BYTES) }));
            expected.push('tooLarge');
          } else {
            ros.ws.send(JSON.stringify({ ...sub, topic: '/etc/passwd' }));
            expected.push('unknown topic');
          }
          sent++;
        }
        while (ros.messages.length < sent) {
          if (ros.closed) throw new Error('rosbridge socket closed');
          await sleep(5);
        }
      }
      return { expected, got: (ros.messages as unknown as { msg: string }[]).map((m) => m.msg) };
    })();

    const t0 = Date.now();
    const [c, d, rb, rs] = await Promise.all([
      fuzzSocket(cam, 'camera', 35_000, 1),
      fuzzSocket(dash, 'dashboard', 30_000, 2),
      fuzzSocket(robot, 'robot', 30_000, 3),
      rosFuzz,
    ]);
    const elapsedMs = Date.now() - t0;
    clearInterval(feed);

    const total = c.expected.length + d.expected.length + rb.expected.length + rs.expected.length;
    expect(total).toBeGreaterThanOrEqual(100_000);
    expect(c.got).toEqual(c.expected);
    expect(d.got).toEqual(d.expected);
    expect(rb.got).toEqual(rb.expected);
    rs.expected.forEach((want, i) => expect(rs.got[i].startsWith(want)).toBe(true));
    // Every category was exercised.
    expect(new Set([...c.expected, ...d.expected, ...rb.expected])).toEqual(
      new Set(['badJson', 'badMessage', 'tooLarge', 'unknownType', 'forbidden']),
    );

    // The valid clients saw poses throughout and no error; every socket is still open.
    const posesDuring = goodRobot.messages.filter((m) => m.type === 'poses').length - posesBefore;
    expect(posesDuring).toBeGreaterThan(Math.min(20, elapsedMs / 200));
    expect(goodRobot.messages.filter((m) => m.type === 'error')).toEqual([]);
    expect(goodCam.messages.filter((m) => m.type === 'error')).toEqual([]);
    for (const x of [goodCam, goodRobot, cam, dash, robot, ros]) expect(x.closed).toBeNull();
    expect(hub.stats.internalErrors).toBe(0);
    for (const x of [goodCam, goodRobot, cam, dash, robot, ros]) x.close();
  });

  it('before hello, every kind of bad first message gets exactly one error and a close', async () => {
    const r = rng(7);
    const firsts: { data: string | Buffer; code: string }[] = [];
    for (let i = 0; i < 60; i++) {
      const k = i % 6;
      if (k === 0) firsts.push({ data: fuzzCase('camera', r).data, code: 'notAuthenticated' });
      else if (k === 1)
        firsts.push({
          data: JSON.stringify({
            type: 'hello',
            protocolVersion: PROTOCOL_VERSION,
            role: r.pick(['camera', 'dashboard', 'robot']),
            token: 'A'.repeat(1 + r.int(100)),
            slot: 'r0c0',
          }),
          code: 'badToken',
        });
      else if (k === 2)
        firsts.push({ data: JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'robot' }), code: 'badToken' });
      else if (k === 3)
        firsts.push({
          data: JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'admin', token: hub.adminToken }),
          code: 'badMessage',
        });
      else if (k === 4) firsts.push({ data: JSON.stringify(detections(i)), code: 'notAuthenticated' });
      else
        firsts.push({
          data: JSON.stringify({
            type: 'hello',
            protocolVersion: PROTOCOL_VERSION,
            role: 'dashboard',
            token: hub.adminToken,
            pad: 'x'.repeat(MAX_BYTES),
          }),
          code: 'notAuthenticated',
        });
    }
    await Promise.all(
      firsts.map(async (f) => {
        const s = await TestClient.open(hub.wsUrl, hub);
        s.ws.send(f.data, { binary: Buffer.isBuffer(f.data) });
        const closed = await s.waitClosed();
        expect(closed.code).toBe(1008);
        expect(s.messages.map((m) => m.code)).toEqual([f.code]);
      }),
    );
  });

  it('a frame beyond the WebSocket limit closes only that socket (1009); the hub carries on', async () => {
    const robot = await connectRobot(hub);
    const other = await connectRobot(hub);
    robot.ws.send('x'.repeat(2 * 1024 * 1024));
    const closed = await robot.waitClosed();
    expect(closed.code).toBe(1009);
    other.send({ type: 'ping', clientTimeMs: 1 });
    expect(await other.next('pong')).toBeTruthy();
    other.close();
  });
});

describe('nothing is readable without a token', () => {
  let hub: TestHub;
  beforeAll(async () => {
    hub = await startHub();
  });
  afterAll(async () => {
    await hub?.dispose();
  });

  function httpGet(path: string): Promise<{ status: number; body: string }> {
    return new Promise((resolve, reject) => {
      const req = request({ host: '127.0.0.1', port: hub.port, path, ca: hub.caCert ?? undefined, servername: 'localhost' }, (res) => {
        let body = '';
        res.on('data', (c) => (body += c));
        res.on('end', () => resolve({ status: res.statusCode ?? 0, body }));
      });
      req.on('error', reject);
      req.end();
    });
  }

  it('sockets without the right token get one error and none of the poses, cameras, config or calibrations', async () => {
    const cam = await connectCamera(hub, 'secret-phone', 'r0c0');
    cam.send({ type: 'calibration', calibration });
    const reply = await cam.next((m) => m.type === 'ack' || m.type === 'error');
    expect(reply).toMatchObject({ type: 'ack' });
    let frame = 0;
    const feed = setInterval(() => cam.send(detections(frame++)), 20);
    const watcher = await connectRobot(hub);
    await watcher.next('poses');

    const attempts = [
      null,
      { role: 'robot', token: 'not-a-token-not-a-token' },
      { role: 'robot', token: hub.joinToken('r0c0') },
      { role: 'dashboard', token: hub.readToken },
      { role: 'dashboard', token: hub.joinToken('r0c0') },
      { role: 'dashboard', token: hub.adminToken.slice(0, -1) + (hub.adminToken.endsWith('A') ? 'B' : 'A') },
      { role: 'camera', token: hub.readToken, slot: 'r0c1', deviceId: 'intruder' },
    ];
    const sockets = await Promise.all(
      attempts.map(async (hello) => {
        const s = await TestClient.open(hub.wsUrl, hub);
        if (hello) s.send({ type: 'hello', protocolVersion: PROTOCOL_VERSION, ...hello });
        else s.send({ type: 'subscribe', targets: 'all' });
        return s;
      }),
    );
    await Promise.all(sockets.map((s) => s.waitClosed()));
    await sleep(100);
    clearInterval(feed);
    for (const s of sockets) {
      expect(s.messages).toHaveLength(1);
      expect(s.messages[0].type).toBe('error');
      expect(s.raw.join('')).not.toMatch(/"poses"|"cameras"|"config"|fx|calibration|t[0-9]+"/);
    }
    watcher.close();
    cam.close();
  });

  it('HTTP: /api routes need the admin token; data files and keys are never served', async () => {
    for (const path of ['/api/config', '/api/join/r0c0', '/api/join/any?format=png']) {
      for (const token of ['', `?token=${hub.readToken}`, `?token=${hub.joinToken('r0c0')}`, '?token=wrong']) {
        const p = path.includes('?') && token ? `${path}&${token.slice(1)}` : `${path}${token}`;
        const r = await httpGet(p);
        expect(r.status, p).toBe(401);
        expect(r.body).not.toMatch(/"fx"|"grid"|slot=r|token=[A-Za-z0-9_-]{10}/);
      }
    }
    const ok = await httpGet(`/api/config?token=${hub.adminToken}`);
    expect(ok.status).toBe(200);
    expect(JSON.parse(ok.body)).toHaveProperty('calibrations');
    for (const path of [
      '/tokens.json',
      '/.data/tokens.json',
      '/calibrations.json',
      '/certs/ca.key',
      '/certs/server.key',
      '/../.data/tokens.json',
    ]) {
      const r = await httpGet(path);
      expect(r.status, path).not.toBe(200);
      expect(r.body).not.toContain(hub.adminToken);
    }
    expect((await httpGet('/ca.crt')).body).not.toContain('PRIVATE KEY');
  });

  it('the rosbridge endpoint refuses a socket without the read token before any data', async () => {
    const statuses = await Promise.all(
      ['', '?token=', `?token=${hub.joinToken('r0c0')}`].map(
        (q) =>
          new Promise<number>((resolve) => {
            const ws = new WebSocket(`${hub.rosbridgeUrl}${q}`, { ca: hub.caCert ?? undefined });
            ws.on('unexpected-response', (_req, res) => resolve(res.statusCode ?? 0));
            ws.on('open', () => resolve(101));
            ws.on('error', () => undefined);
          }),
      ),
    );
    expect(statuses).toEqual([401, 401, 401]);
  });
});

describe('connect() helper sanity', () => {
  it('rejects with the hub error code', async () => {
    const hub = await startHub();
    try {
      await expect(connect(hub, { role: 'robot', token: 'nope-nope-nope-nope' })).rejects.toMatchObject({ code: 'badToken' });
      const d = await connectDashboard(hub);
      d.close();
    } finally {
      await hub.dispose();
    }
  });
});
