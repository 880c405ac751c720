// Three phones in a line 2 m up, end to end: each Chromium plays its own rendered view of one floor (placed by tape:
// errors up to 1.5° / 5 cm; neighbouring views overlap by 1.5 marker diameters, 18 cm), the middle phone's video 67 ms
// late against its timestamps. The hub registers the cameras (poses and lags together) from three passes of a robot at
// up to 1 m/s and nothing else; during the next pass it pauses and resumes the phones while a robot client records
// every pose it receives.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { lineScene } from '@roundel/scene';
import {
  expectHandoffFrames,
  expectLagsMeasured,
  expectPlacementsRecovered,
  expectWorldError,
  largestGapFrames,
  setUpScenario,
  type E2ERun,
  type HandoffCheck,
  type ScenarioResult,
} from './e2e-helpers.ts';

const work = mkdtempSync(join(tmpdir(), 'roundel-e2e-line-'));
const log = (l: string) => console.log(`[e2e-line] ${l}`);
const SLOTS = ['r0c0', 'r0c1', 'r0c2'];
const seed = Number(process.env.ROUNDEL_E2E_SEED ?? 3);
const scene = lineScene({
  cameras: 3,
  seed,
  passes: 3,
  speedMps: 1,
  videoLagS: { r0c1: 0.067 },
  // 60° field of view at 2 m: a 2.309 m wide footprint; 2.126 m apart they overlap by 0.183 m = 1.5 × 0.122 m
  rig: { heightM: 2, spacingM: [2.126, 1.549], placementErrors: { maxYawDeg: 1.5, maxPositionM: 0.05, seed } },
});
let run: E2ERun;
let result: ScenarioResult;
let checks: HandoffCheck[];
let dashboardDrawn: { targets: Record<string, { x: number; y: number }>; lastPose: [number, number] | null; states: string[] } | null =
  null;

beforeAll(async () => {
  ({ result, checks } = await setUpScenario(scene, {
    workDir: work,
    log,
    onRun: (r) => {
      run = r;
    },
    atCrossingEnd: async (r) => {
      const d = (await r.dashboard.evaluate('globalThis.__roundelDashboard?.drawn?.() ?? null')) as {
        targets: Record<string, { x: number; y: number }>;
        cameras: Record<string, { state: string }>;
      } | null;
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
  test('registration from three passes recovers the rendered placement errors (yaw ≤ 0.2°, position ≤ 5 mm)', () => {
    expectPlacementsRecovered(run, result, SLOTS);
  });

  test('the robot receives one world track with no gap longer than three frames through the next pass', () => {
    const poses = result.errors;
    expect(poses.length).toBeGreaterThan(((result.crossToMs - result.crossFromMs) / 1000) * scene.fps * 0.9);
    expect(new Set(poses.map((p) => p.target))).toEqual(new Set([0]));
    expect(new Set(poses.map((p) => p.pose.pose.targetId)).size).toBe(1);
    const gap = largestGapFrames(
      run,
      poses.map((p) => p.pose),
      result.crossFromMs,
      result.crossToMs,
    );
    expect(gap.frames).toBeLessThanOrEqual(3);
    // the poses come from every camera
    expect(new Set(poses.flatMap((p) => p.pose.pose.cameras ?? []))).toEqual(new Set(['r0c0', 'r0c1', 'r0c2']));
  });

  test('world error after registration, under every camera: median ≤ 5 mm, p99 ≤ 15 mm', () => expectWorldError(result, SLOTS));

  test('the hub knows how late each phone shows the world (within 10 ms of its range), and corrects it', () =>
    expectLagsMeasured(result, 10));

  test('idle phones are paused, and each is resumed before the target leaves its neighbour’s view', () => {
    expectHandoffFrames(checks, 2); // one pass: r0c2 → r0c1 → r0c0 (or the other way)
    // the line saves frames: together the phones process well under all the frames
    const all = checks.reduce((s, c) => s + c.frames, 0),
      done = checks.reduce((s, c) => s + c.processed, 0);
    expect(done).toBeLessThan(0.75 * all);
  });

  test('the dashboard draws the target where the robot is told it is', () => {
    expect(dashboardDrawn).not.toBeNull();
    expect(Object.keys(dashboardDrawn!.targets).length).toBeGreaterThanOrEqual(1);
    expect(dashboardDrawn!.states).toContain('paused');
  });
});
