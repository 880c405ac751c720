// The hub trusts no number a client sends (physical plausibility at the boundary), and no pose that is not finite
// leaves it whatever happens upstream (the output assertion, driven by a coordinator whose output is corrupted).
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import * as ROSLIB from 'roslib';
import { afterEach, describe, expect, it } from 'vitest';
import { McapIndexedReader } from '@mcap/core';
import { createCoordinator } from '../server/src/coord/port.ts';
import {
  connectCamera,
  connectDashboard,
  connectRobot,
  detections,
  sleep,
  startHub,
  type Msg,
  type TestClient,
  type TestHub,
} from './hub-helpers.ts';
import { STATE_TOPICS, mcapMessages, numbersOf } from './hub-outputs.ts';

let hub: TestHub | undefined;
afterEach(async () => {
  await hub?.dispose();
  hub = undefined;
});

type Det = ReturnType<typeof detections>;
const poseCount = (c: TestClient) => c.messages.filter((m) => m.type === 'poses').length;

describe('physical plausibility at the boundary', () => {
  const cases: { field: string; change: (d: Det) => void; says: RegExp }[] = [
    {
      field: 'positionCam',
      change: (d) => {
        d.targets[0].positionCam = [1e308, 1e308, 1e308];
      },
      says: /targets\.0\.positionCam: distance .* is outside 0\.05–50 m/,
    },
    {
      field: 'positionCam behind',
      change: (d) => {
        d.targets[0].positionCam = [0.1, 0.1, -2];
      },
      says: /positionCam: z = -2 m/,
    },
    {
      field: 'positionCam near',
      change: (d) => {
        d.targets[0].positionCam = [0, 0, 0.01];
      },
      says: /positionCam: distance 0\.01 m is outside 0\.05–50 m/,
    },
    {
      field: 'stdM',
      change: (d) => {
        d.targets[0].stdM = [1e200, 1e200, 1e200];
      },
      says: /targets\.0\.stdM\.0: 1e\+200 m is outside 0\.000001–1 m/,
    },
    {
      field: 'stdM zero',
      change: (d) => {
        d.targets[0].stdM = [0.002, 0, 0.005];
      },
      says: /stdM\.1: 0 m is outside/,
    },
    {
      field: 'normalCam',
      change: (d) => {
        d.targets[0].normalCam = [0, 0, -2];
      },
      says: /normalCam: length 2 is outside 0\.99–1\.01/,
    },
    {
      field: 'u',
      change: (d) => {
        d.targets[0].u = 5000;
      },
      says: /targets\.0\.u, v: \(5000, 260\) is outside the 1280×720 frame/,
    },
    {
      field: 'ellipse',
      change: (d) => {
        d.targets[0].ellipse.cy = -900;
      },
      says: /ellipse: centre .* is outside the 1280×720 frame/,
    },
    {
      field: 'edgeDistances',
      change: (d) => {
        d.targets[0].edgeDistances.left = 1e300;
      },
      says: /edgeDistances\.left/,
    },
    {
      field: 'captureTimeMs',
      change: (d) => {
        d.captureTimeMs = 1e308;
      },
      says: /captureTimeMs: 1e\+308 is more than 86400000 ms from the hub clock/,
    },
    {
      field: 'processingMs',
      change: (d) => {
        d.processingMs = 1e9;
      },
      says: /processingMs: 1000000000 is outside 0–10000 ms/,
    },
  ];

  it('every implausible value is a badMessage naming the field and its range, and nothing of that frame reaches a robot', async () => {
    hub = await startHub({ tls: false });
    const cam = await connectCamera(hub, 'cam-a', 'r0c0');
    const robot = await connectRobot(hub);
    for (const c of cases) {
      // A good target beside the bad one: the whole frame is refused.
      const d = detections(1);
      d.targets.push({
        ...structuredClone(d.targets[0]),
        u: 300,
        v: 300,
        ellipse: { ...d.targets[0].ellipse, cx: 300, cy: 300 },
        positionCam: [-0.5, 0.1, 2],
      });
      c.change(d);
      const from = cam.messages.length;
      cam.send(d);
      const err = await cam.next((m) => m.type === 'error', 2000, from);
      expect(err, c.field).toMatchObject({ code: 'badMessage', ref: 'detections' });
      expect(err.message as string, c.field).toMatch(c.says);
    }
    await sleep(200);
    expect(poseCount(robot)).toBe(0);
    expect(hub.stats.implausibleFrames).toBe(cases.length);
    // After a frame with captureTimeMs 1e308, honest frames still give poses stamped with the hub's time.
    for (let i = 0; i < 5; i++) cam.send(detections(10 + i));
    const poses = await robot.next('poses', 3000);
    const p = (poses.targets as { timeMs?: number; latencyMs: number }[])[0];
    expect(Math.abs((p.timeMs ?? (poses.timeMs as number)) - Date.now())).toBeLessThan(5000);
    expect(p.latencyMs).toBeLessThan(5000);
  });

  it('after clock sync a capture time outside ±captureWindowMs is refused', async () => {
    hub = await startHub({ tls: false, plausibility: { captureWindowMs: 2000 } });
    const cam = await connectCamera(hub, 'cam-b', 'r0c0');
    const t0 = Date.now();
    cam.send({ type: 'ping', clientTimeMs: t0 });
    const pong = await cam.next('pong');
    cam.send({
      type: 'ping',
      clientTimeMs: Date.now(),
      lastPong: { clientSendMs: t0, serverTimeMs: pong.serverTimeMs, clientReceiveMs: Date.now() },
    });
    await sleep(100);
    cam.send(detections(1, [0.1, -0.2, 2], Date.now() - 5000));
    const err = await cam.next('error');
    expect(err.message).toMatch(/captureTimeMs: .* after clock sync; expected within ±2000 ms/);
  });

  it('ping, status and deviceReport numbers are checked too; world frame and grid values must be sane', async () => {
    hub = await startHub({ tls: false });
    const cam = await connectCamera(hub, 'cam-c', 'r0c0');
    cam.send({ type: 'ping', clientTimeMs: 1e308 });
    expect(await cam.next('error')).toMatchObject({ code: 'badMessage', ref: 'ping' });
    expect(cam.messages.some((m) => m.type === 'pong')).toBe(true);
    cam.send({ type: 'status', state: 'active', fps: 1e308, msPerFrame: 3, resolution: { width: 1280, height: 720 } });
    expect(await cam.next((m) => m.type === 'error' && m.ref === 'status')).toMatchObject({
      code: 'badMessage',
      message: expect.stringMatching(/fps: 1e\+308 is outside 0–1000/),
    });
    const d = await connectDashboard(hub);
    const bad: { msg: Record<string, unknown>; says: RegExp }[] = [
      {
        msg: { type: 'setWorldFrame', worldFrame: { source: 'manual', originSlot: 'r0c0', transform: { theta: 1e308, tx: 0, ty: 0 } } },
        says: /worldFrame\.transform\.theta/,
      },
      {
        msg: { type: 'setWorldFrame', worldFrame: { source: 'manual', originSlot: 'r0c0', transform: { theta: 0, tx: 1e9, ty: 0 } } },
        says: /worldFrame\.transform\.tx/,
      },
      { msg: { type: 'setGrid', grid: { rows: 1, cols: 2, offsetsM: { r0c1: [1e308, 0] } } }, says: /grid\.offsetsM\.r0c1\.0/ },
    ];
    for (const b of bad) {
      const from = d.messages.length;
      d.send(b.msg);
      const err = await d.next((m) => m.type === 'error', 2000, from);
      expect(err).toMatchObject({ code: 'badMessage' });
      expect(err.message as string).toMatch(b.says);
    }
    // Nothing was applied: the world frame and grid are the defaults still.
    const now = await connectDashboard(hub).then((x) => x.next('config'));
    expect(now.worldFrame).toEqual({ source: 'originCamera', originSlot: 'r0c0' });
    expect(now.grid).toEqual({ rows: 2, cols: 2, spacingM: [1, 1] });
  });
});

/** The real coordinator, with its poses corrupted on the way out: what the output assertion must catch. */
function corruptingCoordinator(init: Parameters<typeof createCoordinator>[0]) {
  const real = createCoordinator(init);
  let n = 0;
  const bad = [NaN, Infinity, -Infinity, 1e308];
  return {
    ...real,
    onDetections: (...args: Parameters<typeof real.onDetections>) => {
      const out = real.onDetections(...args);
      for (const p of out.poses) {
        const k = n++ % 5;
        if (k === 1) p.position = [bad[n % 4], p.position[1], p.position[2]];
        else if (k === 2) p.covariance = p.covariance.map((c, i) => (i === 4 ? bad[n % 4] : c));
        else if (k === 3) p.latencyMs = Infinity;
        else if (k === 4) p.velocity = [0, -1e300, 0];
      }
      return out;
    },
  };
}

describe('guarded outputs', () => {
  it('a non-finite or absurd pose is never sent, published or recorded: withheld, counted and logged', async () => {
    hub = await startHub({ tls: false, coordinator: corruptingCoordinator });
    const dash = await connectDashboard(hub);
    dash.send({ type: 'recording', action: 'start', formats: ['csv', 'mcap'] });
    await dash.next((m) => m.type === 'ack' && m.ref === 'recording');
    const robot = await connectRobot(hub);
    const ros = new ROSLIB.Ros({});
    await new Promise<void>((resolve, reject) => {
      ros.on('connection', () => resolve());
      ros.on('error', reject);
      void ros.connect(`${hub!.rosbridgeUrl}?token=${hub!.readToken}`);
    });
    const rosMsgs: unknown[] = [];
    new ROSLIB.Topic({ ros, name: '/roundel/poses', messageType: 'geometry_msgs/PoseArray' }).subscribe((m) => rosMsgs.push(m));
    new ROSLIB.Topic({ ros, name: '/roundel/t1/pose', messageType: 'geometry_msgs/PoseWithCovarianceStamped' }).subscribe((m) =>
      rosMsgs.push(m),
    );
    await sleep(100);
    const cam = await connectCamera(hub, 'cam-g', 'r0c0');
    for (let i = 0; i < 100; i++) {
      cam.send(detections(i));
      await sleep(10);
    }
    await sleep(200);
    dash.send({ type: 'recording', action: 'stop' });
    await dash.nextNew((m) => m.type === 'ack' && m.ref === 'recording');
    ros.close();

    expect(hub.stats.guardedPoses).toBeGreaterThanOrEqual(60);
    expect(
      hub.logLines.some((l) => /withheld a pose the coordinator produced \(t\d+\.(position|covariance|latencyMs|velocity)/.test(l)),
    ).toBe(true);
    const robotPoses = robot.messages.filter((m: Msg) => m.type === 'poses');
    expect(robotPoses.length).toBeGreaterThan(5);
    expect(rosMsgs.length).toBeGreaterThan(5);
    const dir = join(hub.dataDir, 'recordings');
    const files = (await import('node:fs')).readdirSync(dir);
    const csv = readFileSync(
      join(
        dir,
        files.find((f) => f.endsWith('.csv'))!,
      ),
      'utf8',
    )
      .trim()
      .split('\n')
      .slice(1);
    const mcap = await mcapMessages(
      join(
        dir,
        files.find((f) => f.endsWith('.mcap'))!,
      ),
      McapIndexedReader,
    );
    expect(csv.length).toBeGreaterThan(5);
    expect(mcap.length).toBeGreaterThan(5);
    const texts = [
      ...robotPoses.map((m) => JSON.stringify(m)),
      ...rosMsgs.map((m) => JSON.stringify(m)),
      ...mcap.filter((m) => !STATE_TOPICS.has(m.topic)).map((m) => m.json),
    ];
    for (const text of texts) {
      expect(text).not.toMatch(/null|NaN|Infinity|e\+30\d/);
      for (const x of numbersOf(JSON.parse(text))) expect(Number.isFinite(x)).toBe(true);
    }
    // camera states and events: null is "not known", every number there is finite too
    for (const m of mcap.filter((m) => STATE_TOPICS.has(m.topic))) {
      expect(m.json).not.toMatch(/NaN|Infinity|e\+30\d/);
      for (const x of numbersOf(JSON.parse(m.json), [], true)) expect(Number.isFinite(x)).toBe(true);
    }
    for (const row of csv)
      for (const cell of row.split(',').filter((_, i) => i !== 1 && i !== 17))
        expect(Number.isFinite(Number(cell)) && cell !== '', row).toBe(true);
  });
});
