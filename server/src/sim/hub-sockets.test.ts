// The thesis scenario through the real hub: createHub on port 0 (TLS), virtual cameras and a robot on real WebSockets.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import type { CameraInfo, Pose } from '@roundel/protocol';
import { afterEach, beforeEach, describe, expect, it } from 'vitest';
import { createHub, createLogger, type Hub } from '../index.ts';
import {
  connectClient,
  type HubMessage,
  lineCrossingPath,
  occluded,
  playRealtime,
  SimWorld,
  stillPath,
  switchPath,
  waypointsPath,
  WsCamera,
} from './index.ts';

const ADMIN = 'sim-test-admin-token-0123456789';
let hub: Hub;
let dataDir: string;
let logLines: string[] = [];

beforeEach(async () => {
  logLines = [];
  dataDir = mkdtempSync(join(tmpdir(), 'roundel-sim-hub-'));
  hub = await createHub({ port: 0, host: '127.0.0.1', dataDir, adminToken: ADMIN, logger: createLogger('warn', (l) => logLines.push(l)) });
});
afterEach(async () => {
  await hub?.close();
  rmSync(dataDir, { recursive: true, force: true });
});

const client = (role: 'dashboard' | 'robot', token: string, onMessage: (m: HubMessage) => void) =>
  connectClient(hub.wsUrl, token, role, onMessage);

interface Run {
  commands: string[];
  poses: Pose[];
  events: { kind: string; camera: string; targetId?: string }[];
  errors: string[];
  cameras: CameraInfo[];
}

/** Sets the grid (and settings) from a dashboard, connects a robot and the world's cameras, plays `ms` of real time. */
async function run(world: SimWorld, ms: number, handoff?: Record<string, number>): Promise<Run> {
  const out: Run = { commands: [], poses: [], events: [], errors: [], cameras: [] };
  const acks = new Map<string, () => void>();
  const acked = (id: string) => new Promise<void>((r) => acks.set(id, r));
  const dash = await client('dashboard', ADMIN, (m) => {
    if (m.type === 'ack' && typeof m.requestId === 'string') acks.get(m.requestId)?.();
    if (m.type === 'event') out.events.push(m.event as Run['events'][number]);
    if (m.type === 'cameras') out.cameras = m.cameras as CameraInfo[];
    if (m.type === 'error') out.errors.push(`${m.code}: ${m.message}`);
  });
  const g = acked('g');
  dash.send(JSON.stringify({ type: 'setGrid', requestId: 'g', grid: world.grid() }));
  await g;
  if (handoff) {
    const a = acked('s');
    dash.send(JSON.stringify({ type: 'setSettings', requestId: 's', handoff }));
    await a;
  }
  const robot = await client('robot', hub.readToken, (m) => {
    if (m.type === 'poses') out.poses.push(...(m.targets as Pose[]));
  });
  robot.send(JSON.stringify({ type: 'subscribe', targets: 'all' }));
  const cams = world.cameras.map(
    (c) => new WsCamera(world, c, { url: hub.wsUrl, token: ADMIN, onCommand: (type) => out.commands.push(`${type} ${c.slotId}`) }),
  );
  await Promise.all(cams.map((c) => c.connect()));
  await new Promise((r) => setTimeout(r, Math.max(0, world.startTimeMs - Date.now())));
  await playRealtime(world, cams, ms);
  await new Promise((r) => setTimeout(r, 200));
  for (const c of cams) {
    c.close();
    out.errors.push(...c.errors);
  }
  robot.close();
  dash.close();
  return out;
}

const sorted = (xs: string[]) => [...xs].sort();

describe('hand-off through the real hub', () => {
  it('a target crossing two cameras and back: exactly the expected pause/resume messages reach the phones, one continuous track reaches the robot', async () => {
    // 1 m/s (twice the Coordinator-only test) to keep the run short: r0c0 centre → r0c1 centre → back.
    const world = new SimWorld({
      rows: 1,
      cols: 2,
      startTimeMs: Date.now() + 1500,
      targets: [
        {
          path: waypointsPath(
            [
              [0, 0],
              [2.2, 0],
              [0, 0],
            ],
            1,
            0.5,
          ),
        },
      ],
    });

    let acked!: () => void;
    const gridSet = new Promise<void>((r) => {
      acked = r;
    });
    const dash = await client('dashboard', ADMIN, (m) => {
      if (m.type === 'ack' && m.requestId === 'g') acked();
    });
    dash.send(JSON.stringify({ type: 'setGrid', requestId: 'g', grid: world.grid() }));
    await gridSet;

    const poses: Pose[] = [];
    const robot = await client('robot', hub.readToken, (m) => {
      if (m.type === 'poses') poses.push(...(m.targets as Pose[]));
    });
    robot.send(JSON.stringify({ type: 'subscribe', targets: 'all' }));

    const commands: string[] = [];
    const cams = world.cameras.map(
      (c) => new WsCamera(world, c, { url: hub.wsUrl, token: ADMIN, onCommand: (type) => commands.push(`${type} ${c.slotId}`) }),
    );
    await Promise.all(cams.map((c) => c.connect()));
    await new Promise((r) => setTimeout(r, Math.max(0, world.startTimeMs - Date.now())));
    await playRealtime(world, cams, 6_500);
    await new Promise((r) => setTimeout(r, 200));
    for (const c of cams) c.close();
    robot.close();
    dash.close();

    expect(commands).toEqual(['pause r0c1', 'resume r0c1', 'pause r0c0', 'resume r0c0', 'pause r0c1']);
    expect(cams.flatMap((c) => c.errors)).toEqual([]);
    const ids = new Set(poses.map((p) => p.targetId));
    expect(ids).toEqual(new Set(['t1']));
    const times = poses.map((p) => p.timeMs!);
    let gap = 0;
    for (let i = 1; i < times.length; i++) gap = Math.max(gap, times[i] - times[i - 1]);
    expect(gap).toBeLessThanOrEqual(2 * (1000 / 30) + 5);
    expect(poses.length).toBeGreaterThan(30 * 6);
    // Positions follow the truth (hub clock = sim clock here).
    const err = poses
      .map((p) => {
        const t = world.truth(p.timeMs!)[0]!;
        return Math.hypot(p.position[0] - t[0], p.position[1] - t[1]);
      })
      .sort((a, b) => a - b);
    expect(err[Math.floor(err.length / 2)]).toBeLessThan(0.01);
    expect(poses.some((p) => p.cameras.length === 2)).toBe(true);
    expect(logLines.filter((l) => /error/i.test(l))).toEqual([]);
  }, 30_000);

  it("tells the dashboard which camera's frames show the world late, and by how much", async () => {
    // a robot going back and forth through the overlap at 0.35 m/s; r0c1's frames show the world 120 ms late
    const world = new SimWorld({
      rows: 1,
      cols: 2,
      startTimeMs: Date.now() + 1500,
      sceneLagMs: { r0c1: 120 },
      targets: [{ path: lineCrossingPath([0.8, 0], [1.4, 0], 0.35) }],
    });
    const r = await run(world, 8_000);
    expect(r.errors).toEqual([]);
    const lag = Object.fromEntries(r.cameras.map((c) => [c.slot, c.lag]));
    expect(Math.abs(lag.r0c1!.ms - 120), JSON.stringify(lag)).toBeLessThanOrEqual(15);
    expect(lag.r0c0!.ms).toBe(0);
    expect(lag.r0c1!.stdMs).toBeLessThan(10);
  }, 30_000);

  it('recovers a lost target (ring 1, then ring 2) with hand-off settings changed at run time by the dashboard', async () => {
    // Under r0c1 until hidden at 1.5 s; reappears under r0c3 at 2 s. lostTimeoutMs 800 and recoverWidenMs 1000 instead of 1000/2000.
    const path = occluded(switchPath(stillPath([2.2, 0]), stillPath([6.6, 0]), 2), [[1.5, 2]]);
    const world = new SimWorld({ rows: 1, cols: 4, startTimeMs: Date.now() + 2500, targets: [{ path }] });
    const r = await run(world, 5_000, { lostTimeoutMs: 800, recoverWidenMs: 1000 });
    expect(r.errors).toEqual([]);
    expect(sorted(r.commands.slice(0, 3))).toEqual(['pause r0c0', 'pause r0c2', 'pause r0c3']);
    expect(sorted(r.commands.slice(3, 5))).toEqual(['resume r0c0', 'resume r0c2']);
    expect(r.commands[5]).toBe('resume r0c3');
    expect(sorted(r.commands.slice(6))).toEqual(['pause r0c0', 'pause r0c1', 'pause r0c2']);
    const kinds = r.events.filter((e) => e.kind === 'lost' || e.kind === 'recovered').map((e) => `${e.kind} ${e.camera} ${e.targetId}`);
    expect(kinds).toEqual(['lost r0c1 t1', 'recovered r0c3 t1']);
    expect(new Set(r.poses.map((p) => p.targetId))).toEqual(new Set(['t1']));
    const last = r.poses[r.poses.length - 1];
    expect(Math.hypot(last.position[0] - 6.6, last.position[1])).toBeLessThan(0.01);
  }, 30_000);

  it('two targets crossing different edges at once resume both neighbours; the last active camera is never paused', async () => {
    const world = new SimWorld({
      rows: 1,
      cols: 3,
      startTimeMs: Date.now() + 2500,
      targets: [
        {
          path: waypointsPath(
            [
              [2.2, 0.3],
              [0, 0.3],
            ],
            1,
            0.5,
          ),
        },
        {
          path: waypointsPath(
            [
              [2.2, -0.3],
              [4.4, -0.3],
            ],
            1,
            0.5,
          ),
        },
      ],
    });
    const r = await run(world, 4_000);
    expect(r.errors).toEqual([]);
    expect(sorted(r.commands.slice(0, 2))).toEqual(['pause r0c0', 'pause r0c2']);
    expect(sorted(r.commands.slice(2, 4))).toEqual(['resume r0c0', 'resume r0c2']);
    expect(r.commands.slice(4)).toEqual(['pause r0c1']);
    expect(new Set(r.poses.map((p) => p.targetId))).toEqual(new Set(['t1', 't2']));
  }, 30_000);
});
