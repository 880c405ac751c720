// Four phones in a 2 × 2 grid 2 m up, end to end: each Chromium plays its own rendered view (placed by tape: errors up
// to 1.5° / 5 cm; neighbouring views overlap by 1.5 marker diameters), r1c1's video 100 ms late against its timestamps.
// Two robots lap the square of cameras on opposite sides at up to 1 m/s: the hub registers poses and lags from three
// laps and nothing else; during the next lap it pauses and resumes the phones; a robot client records every pose.
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { gridScene } from '@roundel/scene';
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
} from '../e2e-helpers.ts';

const work = mkdtempSync(join(tmpdir(), 'roundel-e2e-grid-'));
const log = (l: string) => console.log(`[e2e-grid] ${l}`);
const seed = Number(process.env.ROUNDEL_E2E_SEED ?? 5);
const scene = gridScene({
  seed,
  passes: 3,
  speedMps: 1,
  videoLagS: { r1c1: 0.1 },
  rig: { heightM: 2, spacingM: [2.126, 1.549], placementErrors: { maxYawDeg: 1.5, maxPositionM: 0.05, seed } },
});
const SLOTS = ['r0c0', 'r0c1', 'r1c0', 'r1c1'];
let run: E2ERun;
let result: ScenarioResult;
let checks: HandoffCheck[];
let dashboardTargets = 0;

beforeAll(async () => {
  ({ result, checks } = await setUpScenario(scene, {
    workDir: work,
    log,
    onRun: (r) => {
      run = r;
    },
    atCrossingEnd: async (r) => {
      const d = (await r.dashboard.evaluate('globalThis.__roundelDashboard?.drawn?.() ?? null')) as {
        targets: Record<string, unknown>;
      } | null;
      dashboardTargets = d ? Object.keys(d.targets).length : 0;
    },
  }));
}, 300_000);

afterAll(async () => {
  await run?.dispose();
  rmSync(work, { recursive: true, force: true });
});

describe('four phones in a 2 × 2 grid, two targets', () => {
  test('registration from three laps recovers the rendered placement errors (yaw ≤ 0.2°, position ≤ 5 mm)', () => {
    expectPlacementsRecovered(run, result, SLOTS);
  });

  test('the robot receives one world track per target with no gap longer than three frames through the next lap', () => {
    expect(new Set(result.errors.map((p) => p.target))).toEqual(new Set([0, 1]));
    for (const t of [0, 1]) {
      const poses = result.errors.filter((p) => p.target === t);
      expect(poses.length, `target ${t} poses`).toBeGreaterThan(((result.crossToMs - result.crossFromMs) / 1000) * scene.fps * 0.9);
      expect(new Set(poses.map((p) => p.pose.pose.targetId)).size, `target ${t} track ids`).toBe(1);
      const gap = largestGapFrames(
        run,
        poses.map((p) => p.pose),
        result.crossFromMs,
        result.crossToMs,
      );
      expect(gap.frames, `target ${t} gap`).toBeLessThanOrEqual(3);
      expect(new Set(poses.flatMap((p) => p.pose.pose.cameras ?? [])), `target ${t} seen by`).toEqual(new Set(SLOTS));
    }
    // the two tracks are different tracks
    const ids = [0, 1].map((t) => result.errors.find((p) => p.target === t)!.pose.pose.targetId);
    expect(ids[0]).not.toBe(ids[1]);
  });

  test('world error after registration, under every camera: median ≤ 5 mm, p99 ≤ 15 mm', () => expectWorldError(result, SLOTS));

  test('the hub knows how late each phone shows the world (within 10 ms of its range), and corrects it', () =>
    expectLagsMeasured(result, 10));

  test('idle phones are paused, and each is resumed before a target leaves its neighbour’s view', () => {
    expectHandoffFrames(checks, 6); // each target crosses the four overlaps once
    expect(
      checks.some((c) => c.frames - c.needed >= 30),
      'some phone had nothing to do for 2 s',
    ).toBe(true);
  });

  test('the dashboard draws both targets', () => {
    expect(dashboardTargets).toBeGreaterThanOrEqual(2);
  });
});
