// Lag estimation from overlaps (lag.ts through the Coordinator): a camera whose frames show the world late is named,
// with about the right lag, and on-time cameras are not.
import { describe, expect, it } from 'vitest';
import { driveCoordinator, lineCrossingPath, SimWorld, waypointsPath } from '../sim/index.ts';
import { Coordinator } from './index.ts';
import { LagEstimator } from './lag.ts';

type V2 = [number, number];
const SQUARE: V2[] = [
  [0, 0],
  [2.2, 0],
  [2.2, -1.6],
  [0, -1.6],
  [0, 0],
];
const SQUARE_B: V2[] = [
  [2.2, -1.6],
  [0, -1.6],
  [0, 0],
  [2.2, 0],
  [2.2, -1.6],
];
const twice = (p: V2[]): V2[] => [...p, ...p.slice(1)];

/** Lags the hub reports after a 2 × 2 run with two robots going round, cameras registered at their true poses. */
function gridLags(lagSlot: string, lagMs: number, seed: number): Record<string, number | null> {
  const world = new SimWorld({
    rows: 2,
    cols: 2,
    fps: 15,
    seed,
    noiseModel: 'geometry',
    placementErrors: { seed: seed + 10 },
    sceneLagMs: { [lagSlot]: lagMs },
    targets: [{ path: waypointsPath(twice(SQUARE), 0.35, 1) }, { path: waypointsPath(twice(SQUARE_B), 0.35, 1) }],
  });
  const coord = new Coordinator({ grid: world.grid(), now: () => world.timeMs });
  for (const c of world.cameras) coord.setSlotPose(c.slotId, world.trueWorldFromCamera(c.cameraId));
  driveCoordinator(world, coord, { frames: 15 * 48 });
  return Object.fromEntries(coord.cameraStates().map((c) => [c.slot, c.lag?.ms ?? null]));
}

describe('lag of a camera behind its neighbours', () => {
  it('names the late camera of a registered 2 × 2 grid with its lag within 10 ms, and puts the others within 10 ms of 0', () => {
    for (const [slot, lag, seed] of [
      ['r0c0', 167, 1],
      ['r1c1', 80, 2],
      ['r0c1', 0, 3],
    ] as const) {
      const lags = gridLags(slot, lag, seed);
      for (const [s, l] of Object.entries(lags)) {
        expect(l, `${s} (${slot} ${lag} ms late)`).not.toBeNull();
        expect(Math.abs(l! - (s === slot ? lag : 0)), `${s} (${slot} ${lag} ms late): ${JSON.stringify(lags)}`).toBeLessThanOrEqual(10);
      }
    }
  });

  it('tells a placement offset from a lag when the target also stands still in the overlap', () => {
    // r0c1 placed 2 cm off along the travel, not registered: from moving views alone that reads as 57 ms at 0.35 m/s
    const still: V2 = [1.1, 0.1];
    const path = waypointsPath([[0.3, 0.1], still, [1.9, 0.1], still, [0.3, 0.1], still, [1.9, 0.1], still, [0.3, 0.1]], 0.35, 0);
    const held = (t: number) => {
      // stand 2 s at each pass of the middle of the overlap
      const legS = 0.8 / 0.35;
      const k = Math.floor(t / (legS + 2));
      const inLeg = t - k * (legS + 2);
      return path(Math.min(k * legS + Math.min(inLeg, legS), 8 * legS));
    };
    for (const lagMs of [0, 120]) {
      const world = new SimWorld({
        rows: 1,
        cols: 2,
        fps: 15,
        seed: 4,
        noiseModel: 'geometry',
        sceneLagMs: { r0c1: lagMs },
        placementErrors: { perSlot: { r0c0: { yawDeg: 0, dxM: 0, dyM: 0 }, r0c1: { yawDeg: 0, dxM: 0.02, dyM: 0 } } },
        targets: [{ path: held }],
      });
      const coord = new Coordinator({ grid: world.grid(), now: () => world.timeMs });
      driveCoordinator(world, coord, { frames: 15 * 34 });
      const lag = coord.cameraStates().find((c) => c.slot === 'r0c1')!.lag;
      expect(lag, `r0c1 ${lagMs} ms late`).not.toBeNull();
      expect(Math.abs(lag!.ms - lagMs), `r0c1 ${lagMs} ms late: ${JSON.stringify(lag)}`).toBeLessThanOrEqual(10);
    }
  });

  it('reports nothing without moving views in an overlap, and forgets a camera that leaves', () => {
    const world = new SimWorld({
      rows: 1,
      cols: 2,
      fps: 15,
      seed: 5,
      sceneLagMs: { r0c1: 100 },
      targets: [{ path: lineCrossingPath([0.4, 0], [1.8, 0], 0.35) }],
    });
    const coord = new Coordinator({ grid: world.grid(), now: () => world.timeMs });
    expect(coord.cameraStates().every((c) => c.lag === null)).toBe(true);
    driveCoordinator(world, coord, { frames: 15 * 30 });
    expect(coord.cameraStates().find((c) => c.slot === 'r0c1')!.lag!.ms).toBeGreaterThan(90);
    coord.removeCamera('r0c1');
    expect(coord.cameraStates().map((c) => c.lag)).toEqual([null]);
  });

  it('ignores samples it cannot use', () => {
    const e = new LagEstimator();
    expect(e.addSample('a', { timeMs: 0, z: [0, 0, 0] }, 'a', [0, 0, 0], [1, 0])).toBe(false); // same camera
    expect(e.addSample('a', { timeMs: 0, z: [1, 0, 0] }, 'b', [0, 0, 0], [1, 0])).toBe(false); // 1 m apart: another target
    expect(e.addSample('a', { timeMs: 0, z: [0, 0, 0] }, 'b', [0, 0, 0], [0.06, 0])).toBe(false); // neither still nor moving
    expect(e.addSample('a', { timeMs: 0, z: [0, 0, 0] }, 'b', [0, 0, 0], [Number.NaN, 0])).toBe(false);
    expect(e.lags().size).toBe(0);
  });
});
