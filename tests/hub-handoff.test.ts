// The thesis's scenario over real sockets: a target crossing from one camera's view into its neighbour's and back.
// Cameras are simulated in lockstep (each frame waits for the hub's pong), so the run is deterministic.
import { afterEach, describe, expect, it } from 'vitest';
import { PROTOCOL_VERSION } from '@roundel/protocol';
import { connectCamera, connectDashboard, connectRobot, sleep, startHub, type Msg, type TestClient, type TestHub } from './hub-helpers.ts';

const W = 1280,
  H = 720,
  F = 1000,
  CX = 639.5,
  CY = 359.5,
  HEIGHT = 2;
type Pose3 = { R: number[]; t: number[] };

interface SimCamera {
  slot: string;
  client: TestClient;
  pose: Pose3;
  running: boolean;
  commands: string[];
  frame: number;
  pingId: number;
}

/** Camera-frame position of a world point: R^T (p − t). */
function toCamera(pose: Pose3, p: number[]): [number, number, number] {
  const d = [p[0] - pose.t[0], p[1] - pose.t[1], p[2] - pose.t[2]];
  const R = pose.R;
  return [R[0] * d[0] + R[3] * d[1] + R[6] * d[2], R[1] * d[0] + R[4] * d[1] + R[7] * d[2], R[2] * d[0] + R[5] * d[1] + R[8] * d[2]];
}

/** The detections one camera makes of world points (markers fully inside the frame only). */
function detectionsOf(cam: SimCamera, targets: number[][], captureTimeMs: number) {
  const out = [];
  for (const p of targets) {
    const pc = toCamera(cam.pose, p);
    const u = CX + (F * pc[0]) / pc[2],
      v = CY + (F * pc[1]) / pc[2];
    const r = (F * 0.061) / pc[2];
    if (u - r < 0 || u + r > W - 1 || v - r < 0 || v + r > H - 1) continue;
    out.push({
      ellipse: { cx: u, cy: v, a: r, b: r * 0.999, angle: 0 },
      u,
      v,
      positionCam: pc,
      normalCam: [0, 0, -1],
      stdM: [0.002, 0.002, 0.004],
      edgeDistances: { left: u, right: W - 1 - u, top: v, bottom: H - 1 - v },
      score: 0.9,
    });
  }
  return { type: 'detections', frameId: cam.frame++, captureTimeMs, frameWidth: W, frameHeight: H, processingMs: 2, targets: out };
}

async function setup(hub: TestHub, grid: { rows: number; cols: number; spacingM: [number, number] }) {
  const d = await connectDashboard(hub);
  d.send({ type: 'setGrid', grid: { ...grid, cameraHeightM: HEIGHT } });
  await d.next((m) => m.type === 'ack' && m.ref === 'setGrid');
  const config = await d.nextNew('config');
  const poses = new Map((config.slots as { slot: string; worldFromCamera: Pose3 }[]).map((s) => [s.slot, s.worldFromCamera]));
  const cams: SimCamera[] = [];
  for (const slot of poses.keys()) {
    const client = await connectCamera(hub, `phone-${slot}`, slot);
    const cam: SimCamera = { slot, client, pose: poses.get(slot)!, running: true, commands: [], frame: 0, pingId: 0 };
    client.ws.on('message', (data) => {
      const m = JSON.parse(data.toString()) as Msg;
      if (m.type === 'pause' || m.type === 'resume') {
        cam.commands.push(m.type);
        cam.running = m.type === 'resume';
        client.send({
          type: 'status',
          state: cam.running ? 'active' : 'paused',
          fps: 30,
          msPerFrame: 3,
          resolution: { width: W, height: H },
        });
      }
    });
    cams.push(cam);
  }
  return { dashboard: d, cams };
}

const FRAME_MS = 10;
let clock = { t0: 0, k: 0 };

/** One frame every FRAME_MS: every running camera reports what it sees; then wait until the hub has handled all of it. */
async function step(cams: SimCamera[], targets: number[][]) {
  if (clock.k === 0) clock.t0 = Date.now();
  const due = clock.t0 + FRAME_MS * clock.k++;
  const wait = due - Date.now();
  if (wait > 0) await sleep(wait);
  for (const c of cams) if (c.running) c.client.send(detectionsOf(c, targets, due));
  await Promise.all(
    cams.map((c) => {
      const id = ++c.pingId;
      c.client.send({ type: 'ping', clientTimeMs: id });
      return c.client.nextNew((m) => m.type === 'pong' && m.clientTimeMs === id);
    }),
  );
}

let hub: TestHub | undefined;
afterEach(async () => {
  clock = { t0: 0, k: 0 };
  await hub?.dispose();
  hub = undefined;
});

describe('hand-off over real sockets', () => {
  it('a target crossing two cameras and back: exactly the expected pause/resume messages and one continuous world track', async () => {
    hub = await startHub({ cameraRatePerS: 100_000 });
    const { dashboard, cams } = await setup(hub, { rows: 1, cols: 2, spacingM: [2, 1.44] });
    const robot = await connectRobot(hub);
    const [a, b] = cams;
    const y = 0.1;
    const path: number[] = [];
    for (let i = 0; i < 25; i++) path.push(0.2);
    for (let x = 0.2; x <= 2.0001; x += 0.02) path.push(x);
    for (let i = 0; i < 25; i++) path.push(2.0);
    for (let x = 2.0; x >= 0.1999; x -= 0.02) path.push(x);
    for (let i = 0; i < 25; i++) path.push(0.2);
    const truth: number[] = [];
    for (const x of path) {
      await step(cams, [[x, y, 0]]);
      truth.push(x);
    }
    // b: paused at start-up (nothing in view while a sees the target), resumed as the target nears the shared edge,
    // paused after the target went back. a: paused once the target left it, resumed on the way back.
    expect(a.commands).toEqual(['pause', 'resume']);
    expect(b.commands).toEqual(['pause', 'resume', 'pause']);
    const poses = robot.messages
      .filter((m) => m.type === 'poses')
      .flatMap((m) => m.targets as { targetId: string; position: number[]; cameras: string[] }[]);
    if (process.env.DEBUG_HANDOFF) {
      let last = '';
      for (const p of poses) {
        const k = `${p.targetId} ${p.cameras.join('+')}`;
        if (k !== last) console.log(k, p.position[0].toFixed(3));
        last = k;
      }
    }
    expect(new Set(poses.map((p) => p.targetId)).size).toBe(1);
    const xs = poses.map((p) => p.position[0]);
    expect(Math.max(...xs)).toBeGreaterThan(1.95);
    expect(Math.min(...xs.slice(-10))).toBeLessThan(0.25);
    for (const p of poses) {
      expect(Math.abs(p.position[1] - y)).toBeLessThan(0.02);
      expect(Math.abs(p.position[2])).toBeLessThan(0.02);
    }
    // Both cameras contributed somewhere along the way, and to fused poses in the overlap.
    expect(poses.some((p) => p.cameras.includes('r0c1'))).toBe(true);
    expect(poses.some((p) => p.cameras.length === 2)).toBe(true);
    // The dashboard saw every decision as an event.
    const decisions = dashboard.messages
      .filter((m) => m.type === 'event')
      .map((m) => m.event as { kind: string; camera: string })
      .filter((e) => e.kind === 'pause' || e.kind === 'resume')
      .map((e) => `${e.camera}:${e.kind}`);
    expect(decisions).toEqual(['r0c1:pause', 'r0c1:resume', 'r0c0:pause', 'r0c0:resume', 'r0c1:pause']);
    for (const c of cams) c.client.close();
    robot.close();
    dashboard.close();
  });

  it('the last active camera is never paused, however long it sees nothing', async () => {
    hub = await startHub({ cameraRatePerS: 100_000 });
    const { cams } = await setup(hub, { rows: 1, cols: 2, spacingM: [2, 1.44] });
    for (let i = 0; i < 20; i++) await step(cams, [[0.2, 0, 0]]);
    expect(cams[1].commands).toEqual(['pause']);
    for (let i = 0; i < 100; i++) await step(cams, []);
    expect(cams[0].commands).toEqual([]);
    for (const c of cams) c.client.close();
  });

  it('a camera reconnecting keeps its slot and the hub carries on tracking', async () => {
    hub = await startHub({ cameraRatePerS: 100_000 });
    const { cams } = await setup(hub, { rows: 1, cols: 2, spacingM: [2, 1.44] });
    for (let i = 0; i < 10; i++) await step(cams, [[0.2, 0, 0]]);
    cams[0].client.close();
    await cams[0].client.waitClosed();
    const again = await connectCamera(hub, 'phone-r0c0', 'r0c0');
    expect(again.messages[0]).toMatchObject({ type: 'welcome', slot: 'r0c0' });
    cams[0].client = again;
    cams[0].running = true;
    const robot = await connectRobot(hub);
    for (let i = 0; i < 10; i++) await step(cams, [[0.3, 0, 0]]);
    const poses = robot.messages.filter((m) => m.type === 'poses');
    expect(poses.length).toBeGreaterThan(0);
    for (const c of cams) c.client.close();
    robot.close();
  });
});

void PROTOCOL_VERSION;
