// Cameras that disagree in time: one whose frames show the world late (an unreported capture latency, a fake camera's
// file player that fell behind: the cause of the 2 × 2 browser run's split tracks), and frames that reach the hub after a
// later frame of another camera. One track per target, no gaps, and late frames still count.
import { computeEdgeDistances, type DetectedTarget, type Detections } from '@roundel/protocol';
import { describe, expect, it } from 'vitest';
import { driveCoordinator, SimWorld, waypointsPath } from '../sim/index.ts';
import { Coordinator } from './index.ts';
import { runPasses } from './passes-harness.ts';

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

function run(lagSlot: string, lagMs: number, noiseModel: 'simple' | 'geometry', seed: number) {
  const fps = 15;
  const world = new SimWorld({
    rows: 2,
    cols: 2,
    fps,
    seed,
    noiseModel,
    placementErrors: { seed: seed + 10 },
    sceneLagMs: { [lagSlot]: lagMs },
    targets: [{ path: waypointsPath(twice(SQUARE), 0.35, 1) }, { path: waypointsPath(twice(SQUARE_B), 0.35, 1) }],
  });
  const coord = new Coordinator({ grid: world.grid(), now: () => world.timeMs });
  const log = driveCoordinator(world, coord, { frames: fps * 48 });
  const times = new Map<string, number[]>();
  for (const p of log.poses) {
    const ts = times.get(p.targetId) ?? [];
    ts.push(p.timeMs!);
    times.set(p.targetId, ts);
  }
  let gapMs = 0;
  for (const ts of times.values()) for (let i = 1; i < ts.length; i++) gapMs = Math.max(gapMs, ts[i] - ts[i - 1]);
  return {
    tracks: [...times.keys()],
    gapFrames: Math.round(gapMs / (1000 / fps)) - 1,
    overlapPoses: log.poses.filter((p) => (p.cameras?.length ?? 0) > 1).length,
  };
}

describe('a camera whose frames show the world late', () => {
  // 250 ms at 0.35 m/s: its views lie 9 cm behind its neighbours' in every overlap (the gate is 15 cm); before each
  // camera's own views were followed, 0.2 s was enough to split tracks (10 of 12 such runs at 250 ms)
  for (const slot of ['r0c0', 'r0c1', 'r1c0', 'r1c1'])
    it(`${slot} 250 ms late: still one track per target, no gap longer than one frame`, () => {
      for (const [noise, seed] of [
        ['simple', 1],
        ['geometry', 2],
      ] as const) {
        const r = run(slot, 250, noise, seed);
        expect(r.tracks, `${noise} noise`).toHaveLength(2);
        expect(r.gapFrames, `${noise} noise`).toBeLessThanOrEqual(1);
        expect(r.overlapPoses, `${noise} noise: fused in overlaps`).toBeGreaterThan(20);
      }
    });
});

describe('a 150 ms-late phone in a registered line, 30 fps (the hand-off checks of the passes sweep)', () => {
  /** Every pose of the evaluated pass in time order per track: the published times never go back. */
  const monotonic = (poses: { targetId: string; timeMs?: number }[]) => {
    const last = new Map<string, number>();
    for (const p of poses) {
      if ((last.get(p.targetId) ?? -Infinity) > p.timeMs!) return false;
      last.set(p.targetId, p.timeMs!);
    }
    return true;
  };
  for (const [ov, v, why] of [
    // before: the late camera handing over to an on-time one left a hole of its lag in the published times (4 frames),
    // and before registration the unknown lag (22 cm at 1.5 m/s) put its views beyond the gate: the track split
    [2, 1.5, 'no hole where the late camera hands over; one track through registration'],
    // before: the late phone, resumed for the target, was paused after 15 empty frames just before it showed the
    // target (5 of them showed the world before the resume): a 25-frame gap
    [1.5, 1, 'the late phone the target heads into is not paused before it shows the target'],
    // before: the target left r0c0 while the late r0c1 did not show it yet and r0c1 was paused (a 25-frame gap)
    [1.5, 0.2, 'a camera the target heads into stays on until it sees it'],
  ] as const)
    it(`overlap ${ov} marker diameters at ${v} m/s: ${why}`, () => {
      const r = runPasses({ overlapDiameters: ov, speedMps: v, lagsMs: { r0c1: 150 }, seed: 1 });
      expect(r.passesToRegister, r.refusals.join('; ')).not.toBeNull();
      expect(r.gapFrames).toBeLessThanOrEqual(1);
      expect(r.allTrackIds).toHaveLength(1);
      expect(monotonic(r.poses), 'published times never go back').toBe(true);
      for (const slot of ['r0c0', 'r0c1', 'r0c2']) expect(r.world[slot]?.median, slot).toBeLessThanOrEqual(0.005);
    });
});

describe("the simulator's late cameras", () => {
  it('rejects a lag for a slot outside the grid or a lag that is not a number, naming it', () => {
    const targets = [
      {
        path: waypointsPath(
          [
            [0, 0],
            [1, 0],
          ],
          0.3,
        ),
      },
    ];
    expect(() => new SimWorld({ rows: 1, cols: 2, targets, sceneLagMs: { r0c2: 100 } })).toThrow(
      'sim: sceneLagMs key "r0c2" is not a slot of the 1 × 2 grid',
    );
    expect(() => new SimWorld({ rows: 1, cols: 2, targets, sceneLagMs: { r0c1: Number.NaN } })).toThrow(
      'sim: sceneLagMs.r0c1 must be a number of ms in [-10000, 10000], got NaN',
    );
  });

  it("renders a late camera's view from the world as it was lagMs before its capture time", () => {
    const path = waypointsPath(
      [
        [0, 0],
        [2, 0],
      ],
      0.5,
    );
    const late = new SimWorld({ rows: 1, cols: 1, randomPhase: false, noisePx: 0, targets: [{ path }], sceneLagMs: { r0c0: 200 } });
    const onTime = new SimWorld({ rows: 1, cols: 1, randomPhase: false, noisePx: 0, targets: [{ path }] });
    const d = late.detect(late.cameras[0], late.startTimeMs + 1000, 5),
      e = onTime.detect(onTime.cameras[0], onTime.startTimeMs + 800, 5);
    expect(d.targets[0].u).toBeCloseTo(e.targets[0].u, 9);
    expect(d.captureTimeMs).toBe(e.captureTimeMs + 200);
  });
});

describe('a frame that reaches the hub after a later frame of another camera', () => {
  const W = 640,
    H = 480;
  const at = (x: number, y: number): DetectedTarget => {
    // a camera 2 m above the floor looking straight down at world (x, y) from its own nadir (0, 0) or (2, 0)
    const u = (500 * x) / 2 + 319.5,
      v = (500 * -y) / 2 + 239.5;
    return {
      ellipse: { cx: u, cy: v, a: 15, b: 15, angle: 0 },
      u,
      v,
      positionCam: [x, -y, 2],
      normalCam: [0, 0, -1],
      stdM: [0.002, 0.002, 0.01],
      edgeDistances: computeEdgeDistances({ cx: u, cy: v, a: 15, b: 15, angle: 0 }, W, H),
      score: 0.9,
    };
  };
  const msg = (frameId: number, captureTimeMs: number, t: DetectedTarget): Detections => ({
    type: 'detections',
    frameId,
    captureTimeMs,
    frameWidth: W,
    frameHeight: H,
    processingMs: 5,
    targets: [t],
  });

  it('is fused into the estimate, moved forward along the velocity, instead of being dropped', () => {
    let now = 0;
    const c = new Coordinator({ grid: { rows: 1, cols: 2, spacingM: [2, 2], cameraHeightM: 2 }, now: () => now });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    const v = 0.5; // m/s along world x, through the overlap around x = 1
    const xAt = (ms: number) => 0.8 + (v * (ms - 10_000)) / 1000;
    let late = 0,
      fusedWithLate = 0;
    for (let i = 0; i < 20; i++) {
      const tA = 10_000 + i * 66.7;
      now = tA + 10;
      c.onPing('r0c0', now, now); // clocks agree
      c.onPing('r0c1', now, now);
      const pa = c.onDetections('r0c0', msg(i, tA, at(xAt(tA), 0)), now).poses;
      // B's frame was captured 60 ms before A's but arrives after it (a slower phone)
      const tB = tA - 60;
      now = tA + 12;
      const pb = c.onDetections('r0c1', msg(i, tB, at(xAt(tB) - 2, 0)), now).poses;
      if (i < 5) continue;
      late++;
      expect(pa).toHaveLength(1);
      if (pb.length === 1 && pb[0].cameras?.length === 2) {
        fusedWithLate++;
        // the late view, moved forward by 60 ms at the track's velocity, agrees with A's: the estimate stays on the line
        expect(Math.abs(pb[0].position[0] - xAt(tA))).toBeLessThan(0.005);
        expect(pb[0].timeMs).toBe(tA);
      }
    }
    expect(fusedWithLate).toBe(late);
  });

  it('is dropped when it is older than the estimate by more than 500 ms', () => {
    let now = 0;
    const c = new Coordinator({ grid: { rows: 1, cols: 2, spacingM: [2, 2], cameraHeightM: 2 }, now: () => now });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    for (let i = 0; i < 10; i++) {
      now = 10_000 + i * 66.7;
      c.onPing('r0c0', now, now); // clocks agree
      c.onPing('r0c1', now, now);
      c.onDetections('r0c0', msg(i, now, at(0.9, 0)), now + 5);
    }
    const r = c.onDetections('r0c1', msg(0, now - 600, at(-1.1, 0)), now + 6);
    expect(r.poses).toEqual([]);
  });
});
