// Registration from the robots' own passes, with one phone late (the simulator under the real hand-off policy): poses
// and lags solved together, ready by predicted uncertainty, the lag applied to fusion, guard rails in words.
import { describe, expect, it } from 'vitest';
import type { Detections } from '@roundel/protocol';
import { runPasses } from './passes-harness.ts';
import { JointRegistration } from './joint-registration.ts';
import { lineScene } from '@roundel/scene';
import { SimWorld, waypointsPath } from '../sim/index.ts';

describe("registration from the robot's passes, a late phone corrected", () => {
  it('1 × 3 line, overlap 1.5 marker diameters, 1 m/s, tape up to 1.5° / 5 cm, r0c1 67 ms late: ready from its passes; the next pass ≤ 5 mm median under every camera', () => {
    const r = runPasses({ overlapDiameters: 1.5, speedMps: 1, lagsMs: { r0c1: 67 }, seed: 3 });
    expect(r.passesToRegister, r.refusals.join('; ')).not.toBeNull();
    expect(r.passesToRegister!).toBeLessThanOrEqual(5);
    for (const e of r.errors) {
      expect(Math.abs(e.yawDeg), `${e.slot} yaw`).toBeLessThanOrEqual(0.2);
      expect(e.posM, `${e.slot} position`).toBeLessThanOrEqual(0.005);
      expect(Math.abs(e.lagMs), `${e.slot} lag`).toBeLessThanOrEqual(10);
      expect(e.appliedLagMs, `${e.slot} lag in use`).not.toBeNull();
      expect(Math.abs(e.appliedLagMs!), `${e.slot} lag in use`).toBeLessThanOrEqual(10);
    }
    // the predicted uncertainty is honest: each error within 4 of its predicted σ (+ a floor)
    for (const c of r.result.cameras) {
      const e = r.errors.find((x) => x.slot === c.slot)!;
      expect(Math.abs(e.yawDeg)).toBeLessThanOrEqual(4 * c.yawStdDeg + 0.01);
      expect(e.posM).toBeLessThanOrEqual(4 * c.posStdM + 0.0005);
    }
    for (const slot of ['r0c0', 'r0c1', 'r0c2']) {
      expect(r.world[slot]?.median, `${slot} median`).toBeLessThanOrEqual(0.005);
      expect(r.world[slot]?.p99, `${slot} p99`).toBeLessThanOrEqual(0.015);
    }
    expect(r.allTrackIds, 'one track id through registration and lag correction').toHaveLength(1);
    expect(r.gapFrames).toBeLessThanOrEqual(3);
  });

  it('2 × 2 grid, two robots, r1c1 100 ms late: ready within three laps; every camera ≤ 5 mm median, one track per robot', () => {
    const r = runPasses({ rows: 2, cols: 2, overlapDiameters: 2, speedMps: 0.5, lagsMs: { r1c1: 100 }, seed: 5, robots: 2 });
    expect(r.passesToRegister, r.refusals.join('; ')).not.toBeNull();
    expect(r.passesToRegister!).toBeLessThanOrEqual(3);
    for (const e of r.errors) {
      expect(Math.abs(e.yawDeg), `${e.slot} yaw`).toBeLessThanOrEqual(0.2);
      expect(e.posM, `${e.slot} position`).toBeLessThanOrEqual(0.005);
      expect(Math.abs(e.lagMs), `${e.slot} lag`).toBeLessThanOrEqual(10);
    }
    for (const slot of ['r0c0', 'r0c1', 'r1c0', 'r1c1']) expect(r.world[slot]?.median, `${slot} median`).toBeLessThanOrEqual(0.005);
    expect(r.allTrackIds).toHaveLength(2);
  });

  it('one pass in one direction is not enough: not ready, and each overlap says in words what to drive', () => {
    const r = runPasses({ overlapDiameters: 1.5, speedMps: 1, lagsMs: { r0c1: 67 }, seed: 3, maxPasses: 1 });
    expect(r.passesToRegister).toBeNull();
    expect(r.refusals[0]).toMatch(/^not ready: r0c1 .*known to ±/);
    for (const o of r.result.overlaps) expect(o.guidance).toMatch(new RegExp(`^drive (through|a robot through) ${o.a}\\|${o.b}`));
    // the unregistered grid: the tape errors show (and the lag is not applied before registration)
    expect(r.all.median).toBeGreaterThan(0.01);
  });
});

describe('guard rails', () => {
  /** Feeds a JointRegistration with a SimWorld's frames for `seconds` (every camera running). */
  function feed(world: SimWorld, seconds: number, rewrite?: (slot: string, m: Detections) => Detections, estimateNoise = false) {
    const reg = new JointRegistration({ grid: world.grid(), estimateNoise });
    for (let f = 0; f < seconds * world.fps; f++)
      for (const m of world.step())
        if (m.message.type === 'detections') {
          const msg = rewrite ? rewrite(m.slotId, m.message) : m.message;
          reg.observe(m.slotId, msg, msg.captureTimeMs);
        }
    return reg.progress();
  }
  const LAP: [number, number][] = [
    [-0.6, 0.2],
    [3.0, 0.2],
    [3.0, -0.2],
    [-0.6, -0.2],
  ];
  const back = (speed: number) =>
    waypointsPath(
      [
        [-0.6, 0.2],
        [3.0, 0.2],
        [3.0, -0.2],
        [-0.6, -0.2],
        [-0.6, 0.25],
        [3.0, 0.25],
      ],
      speed,
      0.5,
    );

  /** A 1 × 2 line, tape up to 1° / 3 cm, r0c1 40 ms late, one robot through the overlap six times (three each way). */
  const sixCrossings = () =>
    new SimWorld({
      rows: 1,
      cols: 2,
      spacingM: [2.2, 1.6],
      seed: 6,
      noiseModel: 'geometry',
      targets: [
        {
          path: waypointsPath(
            [0, 1, 2].flatMap(() => LAP),
            0.8,
            0.5,
          ),
        },
      ],
      placementErrors: { seed: 8, maxYawDeg: 1, maxPositionM: 0.03 },
      sceneLagMs: { r0c1: 40 },
    });

  it('refuses a camera that would move further than tape can be off, saying so', () => {
    const world = new SimWorld({
      rows: 1,
      cols: 2,
      spacingM: [2.0, 1.6],
      seed: 2,
      noiseModel: 'geometry',
      targets: [{ path: back(0.5) }],
      placementErrors: { perSlot: { r0c0: { yawDeg: 0, dxM: 0, dyM: 0 }, r0c1: { yawDeg: 0.5, dxM: 0.2, dyM: 0 } } },
    });
    const r = feed(world, 25);
    expect(r.ready).toBe(false);
    expect(r.refusals.join(' ')).toMatch(
      /r0c1 would turn .* and move 2\d\d mm from where the grid puts it, more than tape placement can be off/,
    );
  });

  it('refuses a registration over a lag that changed while collecting (a phone that got busy), naming the camera; steady, the same drive is accepted', () => {
    const drive = (change: number) => {
      const world = sixCrossings();
      // from the middle of the drive on, r0c1's frames show the world `change` ms later still
      const half = world.startTimeMs + 14_000;
      return feed(world, 30, (slot, m) =>
        slot === 'r0c1' && m.captureTimeMs > half ? { ...m, captureTimeMs: m.captureTimeMs + change } : m,
      );
    };
    const steady = drive(0);
    expect(steady.ready, steady.refusals.join('; ')).toBe(true);
    const r = drive(35);
    expect(r.ready).toBe(false);
    expect(r.refusals.join(' ')).toMatch(
      /r0c1's frames got later while collecting: 4\d ms behind in the first half of the crossings, 7\d ms in the second/,
    );
  });

  it("the browser line rig's scene 6 (three passes out, back, out): a half of the crossings that saw an overlap one way only is no lag change", () => {
    // the halves split the six crossings 3 | 3: the first holds r0c0|r0c1 forward only, the second r0c1|r0c2 forward
    // only, so each half knows one late camera's lag from its prior alone; tiny residuals once shrank that prior to a
    // ±6.9 ms spread and refused every run: "19 ms behind in the first half of the crossings, 54 ms in the second"
    const scene = lineScene({
      cameras: 3,
      seed: 6,
      passes: 3,
      speedMps: 1,
      rig: { heightM: 2, spacingM: [2.126, 1.549], placementErrors: { maxYawDeg: 1.5, maxPositionM: 0.05, seed: 6 } },
    });
    const traj = scene.targets[0].trajectory;
    const world = new SimWorld({
      rows: 1,
      cols: 3,
      spacingM: scene.rig.spacingM,
      heightM: scene.rig.heightM,
      camera: scene.rig.cameras[0].model,
      fps: scene.fps,
      seed: 6,
      noiseModel: 'geometry',
      placementErrors: { perSlot: Object.fromEntries(scene.rig.cameras.map((c) => [c.slot, c.error])) },
      sceneLagMs: { r0c1: 54, r0c2: 34 },
      targets: [{ path: (t) => [traj.at(t).x, traj.at(t).y] }],
    });
    const r = feed(world, scene.phases.find((p) => p.name === 'wand')!.toS);
    expect(r.ready, r.refusals.join('; ')).toBe(true);
    for (const [slot, lag] of [
      ['r0c1', 54],
      ['r0c2', 34],
    ] as const)
      expect(Math.abs(r.cameras.find((c) => c.slot === slot)!.lagMs - lag), slot).toBeLessThan(3);
  });

  it("re-times a camera's views when the hub learns its clock better while collecting: not a lag that changed", () => {
    // r0c1's first clock offset is 25 ms off (a slow first ping), a quicker ping corrects it in the middle of the drive
    const drive = (retime: boolean) => {
      const world = sixCrossings();
      const reg = new JointRegistration({ grid: world.grid() });
      let offsetMs = 25;
      if (retime) reg.retimeWith((slot) => (slot === 'r0c1' ? offsetMs : 0));
      const half = world.startTimeMs + 14_000;
      for (let f = 0; f < 30 * world.fps; f++)
        for (const m of world.step())
          if (m.message.type === 'detections') {
            if (m.message.captureTimeMs > half) offsetMs = 0;
            reg.observe(m.slotId, m.message, m.message.captureTimeMs + (m.slotId === 'r0c1' ? offsetMs : 0));
          }
      return reg.progress();
    };
    const without = drive(false);
    expect(without.ready).toBe(false);
    expect(without.refusals.join(' ')).toMatch(/r0c1's frames got/);
    const r = drive(true);
    expect(r.ready, r.refusals.join('; ')).toBe(true);
    const c = r.cameras.find((x) => x.slot === 'r0c1')!;
    expect(Math.abs(c.lagMs - 40)).toBeLessThan(3);
  });

  it('is never ready from views the model does not explain (a camera whose frame times jitter by ±60 ms)', () => {
    const world = () =>
      new SimWorld({
        rows: 1,
        cols: 2,
        spacingM: [2.3, 1.6],
        seed: 3,
        noiseModel: 'geometry',
        targets: [{ path: back(0.8) }],
        placementErrors: { seed: 4, maxYawDeg: 1, maxPositionM: 0.03 },
      });
    const jitter = () => {
      let k = 0;
      return (slot: string, m: Detections) => (slot === 'r0c1' ? { ...m, captureTimeMs: m.captureTimeMs + ((k++ * 7919) % 121) - 60 } : m);
    };
    // jittered views do not lie on a constant-velocity track (those windows are dropped) and what is left fits badly:
    // scaled by its χ²/dof, the predicted uncertainty stays far above what is needed
    const r = feed(world(), 25, jitter());
    expect(r.ready).toBe(false);
    expect(r.refusals[0]).toMatch(/^not ready: r0c1 .*known to ±/);
    // with the noise read from the residuals (estimateNoise), the fit reads the jitter itself, and the residual says why
    const n = feed(world(), 25, jitter(), true);
    expect(n.ready).toBe(false);
    expect(n.timeJitterMs).toBeGreaterThan(10);
    expect(n.refusals.join(' ')).toMatch(/the cameras still disagree by [\d.]+ mm RMS/);
  });
});
