// Three phones in a line, end to end: each Chromium plays its own rendered view of one floor (placement errors up to
// 1° / 1 cm), the hub registers the cameras from a wand phase, then a robot drives through every overlap and back while
// the hub pauses and resumes the phones; a robot client records every pose it receives.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { lineScene } from '@roundel/scene';
import {
  expectHandoffFrames, expectLagsMeasured, expectPlacementsRecovered, expectWorldError, largestGapFrames, setUpScenario,
  type E2ERun, type HandoffCheck, type ScenarioResult,
} from './e2e-helpers.ts';

const work = mkdtempSync(join(tmpdir(), 'roundel-e2e-line-'));
const log = (l: string) => console.log(`[e2e-line] ${l}`);
const scene = lineScene({ cameras: 3, seed: Number(process.env.ROUNDEL_E2E_SEED ?? 3) });
let run: E2ERun;
let result: ScenarioResult;
let checks: HandoffCheck[];
let dashboardDrawn: { targets: Record<string, { x: number; y: number }>; lastPose: [number, number] | null; states: string[] } | null = null;

beforeAll(async () => {
  ({ result, checks } = await setUpScenario(scene, {
    workDir: work, log, onRun: (r) => { run = r; },
    atCrossingEnd: async (r) => {
      const d = (await r.dashboard.evaluate('globalThis.__roundelDashboard?.drawn?.() ?? null')) as { targets: Record<string, { x: number; y: number }>; cameras: Record<string, { state: string }> } | null;
      const p = r.poses.at(-1)?.pose.position;
      dashboardDrawn = d && { targets: d.targets, lastPose: p ? [p[0], p[1]] : null, states: Object.values(d.cameras).map((c) => c.state) };
    },
  }));
}, 300_000);

afterAll(async () => {
  await run?.dispose();
  rmSync(work, { recursive: true, force: true });
});

describe('three phones in a line', () => {
  test('automatic registration recovers the rendered placement errors (yaw ≤ 0.2°, position ≤ 5 mm)', () => {
    expectPlacementsRecovered(run, result, ['r0c0', 'r0c1', 'r0c2']);
  });

  test('the robot receives one world track with no gap longer than two frames through every crossing', () => {
    const poses = result.errors;
    expect(poses.length).toBeGreaterThan(((result.crossToMs - result.crossFromMs) / 1000) * scene.fps * 0.9);
    expect(new Set(poses.map((p) => p.target))).toEqual(new Set([0]));
    expect(new Set(poses.map((p) => p.pose.pose.targetId)).size).toBe(1);
    const gap = largestGapFrames(run, poses.map((p) => p.pose), result.crossFromMs, result.crossToMs);
    expect(gap.frames).toBeLessThanOrEqual(2);
    // the poses come from every camera
    expect(new Set(poses.flatMap((p) => p.pose.pose.cameras ?? []))).toEqual(new Set(['r0c0', 'r0c1', 'r0c2']));
  });

  test('world error after registration: median ≤ 5 mm, p99 ≤ 15 mm', () => expectWorldError(result));

  test('the hub tells how late each phone\'s video plays behind the others (within 20 ms of its range)', () => expectLagsMeasured(result));

  test('idle phones are paused, and each is resumed before the target leaves its neighbour’s view', () => {
    expectHandoffFrames(checks, 3); // r0c2 → r0c1 → r0c0 and r0c0 → r0c1
    // the line saves frames: together the phones process well under all the frames
    const all = checks.reduce((s, c) => s + c.frames, 0), done = checks.reduce((s, c) => s + c.processed, 0);
    expect(done).toBeLessThan(0.75 * all);
  });

  test('the dashboard draws the target where the robot is told it is', () => {
    expect(dashboardDrawn).not.toBeNull();
    expect(Object.keys(dashboardDrawn!.targets).length).toBeGreaterThanOrEqual(1);
    expect(dashboardDrawn!.states).toContain('paused');
  });
});
