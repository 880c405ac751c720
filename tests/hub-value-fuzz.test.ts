// Value fuzz: ≥ 100,000 schema-valid messages with extreme numbers (1e308, 5e-324, -0, limits ± a hair, times far
// off) through a real hub on port 0 and its whole pipeline; every robot, rosbridge and recording output is checked
// finite and plausible, and every refusal names a field.
import { readdirSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { McapIndexedReader } from '@mcap/core';
import { afterAll, describe, expect, it } from 'vitest';
import { POSE_LIMITS, parseMessage } from '@roundel/protocol';
import { TestClient, connectCamera, connectDashboard, connectRobot, startHub, type TestHub } from './hub-helpers.ts';
import { STATE_TOPICS, mcapMessages, numbersOf } from './hub-outputs.ts';
import { rng, type Rng } from './fuzz-rng.ts';

const NONNEG = [
  0,
  5e-324,
  1e-308,
  1e-7,
  1e-6,
  0.999999e-6,
  0.05,
  0.0499,
  1,
  1.0000001,
  50,
  50.001,
  1e4,
  1e15,
  1e300,
  1e308,
  2 ** 53,
] as const;
const ANY = [...NONNEG, ...NONNEG.map((x) => -x), -0.5, 719.5, 1279.5, 640] as const;
const UNIT = [0, 5e-324, 0.5, 1 - 1e-16, 1] as const;

/** A plausible target somewhere in the camera's view: extreme but physical (edges of the frame, 0.05 m or 50 m away). */
function plausibleTarget(r: Rng, now: number) {
  const dist = r.pick([0.0501, 0.3, 2, 10, 49.9]);
  const u = r.pick([0, 1, 640, 1278.9, 1279.4]),
    v = r.pick([0, 2, 360, 719.4]);
  const dir = [(u - 640) / 1000, (v - 360) / 1000, 1];
  const n = Math.hypot(dir[0], dir[1], dir[2]);
  const a = r.pick([1e-3, 1, 30, 900]);
  void now;
  return {
    ellipse: { cx: u, cy: v, a, b: a * r.pick([1, 0.5, 1e-9]), angle: r.pick([0, Math.PI / 2, -Math.PI / 2, 1e-300]) },
    u,
    v,
    positionCam: [(dir[0] / n) * dist, (dir[1] / n) * dist, (dir[2] / n) * dist],
    normalCam: r.pick([
      [0, 0, -1],
      [0, 0.6, -0.8],
      [0.995, 0, 0],
    ]),
    stdM: [r.pick([1e-6, 0.001, 1]), r.pick([1e-6, 0.5]), r.pick([1e-6, 1])],
    edgeDistances: { left: u - a, right: 1279 - u - a, top: v - a, bottom: 719 - v - a },
    score: r.pick(UNIT),
    ...(r.next() < 0.3 ? { id: r.int(30), idConfidence: r.pick(UNIT), yaw: r.pick([0, Math.PI, -Math.PI, 6.28]) } : {}),
  };
}

/** Replaces one number of a target or frame with an extreme value its schema still accepts. */
function extreme(d: { captureTimeMs: number; processingMs: number; targets: ReturnType<typeof plausibleTarget>[] }, r: Rng): void {
  const t = d.targets[r.int(d.targets.length)];
  switch (r.int(12)) {
    case 0:
      t.positionCam[r.int(3)] = r.pick(ANY);
      break;
    case 1:
      t.stdM[r.int(3)] = r.pick(NONNEG);
      break;
    case 2:
      t.normalCam[r.int(3)] = r.pick(ANY);
      break;
    case 3:
      t.u = r.pick(ANY);
      break;
    case 4:
      t.v = r.pick(ANY);
      break;
    case 5:
      t.ellipse.cx = r.pick(ANY);
      break;
    case 6:
      t.ellipse.a = r.pick(NONNEG.filter((x) => x > 0));
      t.ellipse.b = Math.min(t.ellipse.b, t.ellipse.a);
      break;
    case 7:
      t.edgeDistances.left = r.pick(ANY);
      break;
    case 8:
      d.captureTimeMs = r.pick([...ANY, d.captureTimeMs + 86_400_001, d.captureTimeMs - 86_400_001]);
      break;
    case 9:
      d.processingMs = r.pick(NONNEG);
      break;
    case 10:
      (t as { yaw?: number }).yaw = r.pick(ANY);
      break;
    default:
      t.positionCam = [r.pick(ANY), r.pick(ANY), r.pick(ANY)];
  }
}

function cameraMessage(r: Rng, frameId: number, now: number): Record<string, unknown> {
  const k = r.next();
  if (k < 0.04)
    return { type: 'status', state: 'active', fps: r.pick(NONNEG), msPerFrame: r.pick(NONNEG), resolution: { width: 1280, height: 720 } };
  if (k < 0.06) return { type: 'ping', clientTimeMs: r.pick([now, ...ANY]) };
  if (k < 0.07) return { type: 'deviceReport', results: [{ width: 1280, height: 720, fps: r.pick(NONNEG), msPerFrame: r.pick(NONNEG) }] };
  const d = {
    type: 'detections',
    frameId,
    captureTimeMs: now - 5,
    frameWidth: 1280,
    frameHeight: 720,
    processingMs: 3,
    targets: Array.from({ length: 1 + r.int(3) }, () => plausibleTarget(r, now)),
  };
  // 1 in 20 frames stays plausible (through to the coordinator and out again); the rest carry 1-3 extreme values.
  if (r.next() > 1 / 20) for (let i = 1 + r.int(3); i > 0; i--) extreme(d, r);
  return d;
}

function dashboardMessage(r: Rng): Record<string, unknown> {
  if (r.next() < 0.5) {
    return {
      type: 'setWorldFrame',
      worldFrame: {
        source: 'manual',
        originSlot: 'r0c0',
        transform: {
          theta: r.pick([0, 2 * Math.PI, -2 * Math.PI, 1e-300, 3]),
          tx: r.pick([0, 1000, -1000, 5e-324]),
          ty: r.pick([0, -1000, 999.9]),
        },
      },
    };
  }
  return {
    type: 'setGrid',
    grid: { rows: 2, cols: 2, spacingM: [r.pick([0, 1e-300, 1, 1000]), r.pick([0, 1, 1000])], cameraHeightM: r.pick([0, 1000, 2.5]) },
  };
}

describe('value fuzz', () => {
  let hub: TestHub;
  afterAll(async () => {
    await hub?.dispose();
  });

  it('≥ 100,000 schema-valid extreme-value messages: every output stays finite and plausible, every refusal names a field', async () => {
    hub = await startHub({ tls: false, cameraRatePerS: 10_000_000, consumerRatePerS: 10_000_000, cameraBudgetMsPerS: 1000 });
    const dash = await connectDashboard(hub);
    dash.send({ type: 'recording', action: 'start', formats: ['csv', 'mcap'] });
    await dash.next((m) => m.type === 'ack' && m.ref === 'recording');
    const robot = await connectRobot(hub);
    const ros = await TestClient.open(`${hub.rosbridgeUrl}?token=${hub.readToken}`, hub);
    ros.send({ op: 'subscribe', id: 'all', topic: '/roundel/poses', type: 'geometry_msgs/PoseArray' });
    for (let i = 0; i < 4; i++)
      ros.send({ op: 'subscribe', id: `t${i}`, topic: `/roundel/t${i}/pose`, type: 'geometry_msgs/PoseWithCovarianceStamped' });
    const cams = await Promise.all(['r0c0', 'r0c1', 'r1c0', 'r1c1'].map((slot, i) => connectCamera(hub, `fuzz-${i}`, slot)));

    const r = rng(2026);
    let sent = 0,
      validated = 0,
      dashSent = 0;
    const t0 = performance.now();
    for (let batch = 0; sent < 100_000; batch++) {
      const now = Date.now();
      for (let i = 0; i < 1000; i++) {
        const cam = cams[i % cams.length];
        const m = cameraMessage(r, sent, now);
        const text = JSON.stringify(m);
        // Every 50th message is checked against the schema here too: the fuzz is of values, not shapes.
        if (sent % 50 === 0) {
          expect(parseMessage('cameraToHub', text).ok, text).toBe(true);
          validated++;
        }
        cam.ws.send(text);
        sent++;
      }
      if (batch % 10 === 0) {
        dash.send(dashboardMessage(r));
        sent++;
        dashSent++;
      }
      // Flow control: each camera's pong comes after every frame it sent before.
      await Promise.all(
        cams.map((c) => {
          const id = Date.now() + Math.random();
          c.send({ type: 'ping', clientTimeMs: id });
          return c.next((m) => m.type === 'pong' && m.clientTimeMs === id, 20_000);
        }),
      );
    }
    const elapsedMs = performance.now() - t0;
    dash.send({ type: 'recording', action: 'stop' });
    // (the recorder first writes out what is queued: many thousand messages on every Foxglove and ROS 2 channel)
    await dash.nextNew((m) => m.type === 'ack' && m.ref === 'recording', 60_000);

    // Every refusal is a plausibility verdict naming a field (never a schema error, never internal).
    const errors = cams.flatMap((c) => c.messages.filter((m) => m.type === 'error'));
    for (const e of errors) {
      expect(e.code).toBe('badMessage');
      expect(e.message as string).toMatch(
        /^(detections: (targets\.\d+\.[a-zA-Z, .]+|captureTimeMs|processingMs)|ping: clientTimeMs|status: (fps|msPerFrame)|deviceReport: (fps|msPerFrame))/,
      );
    }
    const dashErrors = dash.messages.filter((m) => m.type === 'error');
    const poses = robot.messages.filter((m) => m.type === 'poses');
    const rosPublished = ros.messages.filter((m) => (m as { op?: string }).op === 'publish');
    const files = readdirSync(join(hub.dataDir, 'recordings'));
    const csv = readFileSync(
      join(
        hub.dataDir,
        'recordings',
        files.find((f) => f.endsWith('.csv'))!,
      ),
      'utf8',
    )
      .trim()
      .split('\n')
      .slice(1);
    const mcap = await mcapMessages(
      join(
        hub.dataDir,
        'recordings',
        files.find((f) => f.endsWith('.mcap'))!,
      ),
      McapIndexedReader,
    );
    console.log(
      `[value fuzz] ${sent} messages (${dashSent} dashboard) in ${(elapsedMs / 1000).toFixed(1)} s, ${validated} schema-checked here; ` +
        `${errors.length} refused as implausible (${hub.stats.implausibleFrames} frames), ${dashErrors.length} dashboard refusals; outputs: ${poses.length} robot poses messages, ` +
        `${rosPublished.length} rosbridge publishes, ${csv.length} CSV rows, ${mcap.length} MCAP messages; withheld at the output ${hub.stats.guardedPoses}; internal errors ${hub.stats.internalErrors}`,
    );
    expect(sent).toBeGreaterThanOrEqual(100_000);
    expect(errors.length).toBeGreaterThan(50_000);
    expect(poses.length).toBeGreaterThan(500);
    expect(rosPublished.length).toBeGreaterThan(500);
    expect(csv.length).toBeGreaterThan(500);
    expect(hub.stats.internalErrors).toBe(0);
    for (const e of dashErrors) expect(e.code).toMatch(/badWorldFrame|badGrid/);

    // Plain loops, one expect on the list of violations: millions of numbers are checked.
    const L = POSE_LIMITS;
    const bad: string[] = [];
    const check = (ok: boolean, what: () => string) => {
      if (!ok && bad.length < 20) bad.push(what());
    };
    for (const m of poses) {
      for (const p of m.targets as { position: number[]; velocity: number[]; covariance: number[]; latencyMs: number }[]) {
        for (const x of p.position) check(Math.abs(x) <= L.maxWorldM, () => `position ${x}`);
        for (const x of p.velocity) check(Math.abs(x) <= L.maxSpeedMps, () => `velocity ${x}`);
        for (const x of p.covariance) check(Math.abs(x) <= L.maxVarianceM2, () => `covariance ${x}`);
        check(p.latencyMs >= 0 && p.latencyMs <= L.maxAgeMs, () => `latencyMs ${p.latencyMs}`);
      }
    }
    let numbers = 0;
    const outputs: [unknown, boolean][] = [
      ...poses.map((v) => [v, false] as [unknown, boolean]),
      ...rosPublished.map((v) => [v, false] as [unknown, boolean]),
      ...mcap.map((m) => [JSON.parse(m.json), STATE_TOPICS.has(m.topic)] as [unknown, boolean]),
    ];
    for (const [v, nullIsUnknown] of outputs) {
      for (const x of numbersOf(v, [], nullIsUnknown)) {
        numbers++;
        check(Number.isFinite(x), () => `${x} in ${JSON.stringify(v).slice(0, 200)}`);
      }
    }
    for (const row of csv)
      row.split(',').forEach((cell, i) => {
        if (i !== 1 && i !== 17) {
          numbers++;
          check(cell !== '' && Number.isFinite(Number(cell)), () => `CSV row ${row}`);
        }
      });
    console.log(`[value fuzz] ${numbers} output numbers checked`);
    expect(bad).toEqual([]);
    for (const c of [...cams, robot, ros, dash]) expect(c.closed).toBeNull();
  }, 120_000);
});
