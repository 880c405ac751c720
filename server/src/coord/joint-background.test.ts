// The fit from passes in a worker thread: the same result as solved in line, and the caller never waits for it.
import { describe, expect, it } from 'vitest';
import { SimWorld, waypointsPath } from '../sim/index.ts';
import { JointRegistration } from './joint-registration.ts';
import { BackgroundJointSolver } from './joint-background.ts';

describe('BackgroundJointSolver', () => {
  it('solves in a worker thread what the hub collects, with the result solved in line, without blocking', async () => {
    const LAP: [number, number][] = [
      [-0.6, 0.2],
      [5.3, 0.2],
      [5.3, -0.2],
      [-0.6, -0.2],
    ];
    const world = new SimWorld({
      rows: 1,
      cols: 3,
      spacingM: [2.3, 1.6],
      seed: 6,
      noiseModel: 'geometry',
      targets: [{ path: waypointsPath([...LAP, ...LAP], 1, 0.5) }],
      placementErrors: { seed: 8, maxYawDeg: 1, maxPositionM: 0.03 },
      sceneLagMs: { r0c1: 40 },
    });
    const options = { grid: world.grid() };
    const inWorker = new JointRegistration(options),
      inLine = new JointRegistration(options);
    const warnings: string[] = [];
    const bg = new BackgroundJointSolver(inWorker, options, (m) => warnings.push(m));
    for (let f = 0; f < 30 * world.fps; f++)
      for (const m of world.step())
        if (m.message.type === 'detections') {
          inWorker.observe(m.slotId, m.message, m.message.captureTimeMs);
          inLine.observe(m.slotId, m.message, m.message.captureTimeMs);
        }
    const t0 = performance.now();
    bg.kick();
    const kickMs = performance.now() - t0;
    const expected = inLine.progress(); // the same solve in line, timed for the comparison below
    const t1 = performance.now();
    for (let i = 0; i < 200 && (inWorker.stale || !inWorker.latest()); i++) await new Promise((r) => setTimeout(r, 50));
    bg.close();
    expect(warnings).toEqual([]);
    const got = inWorker.latest()!;
    expect(got, 'a result came back').toBeDefined();
    expect(inWorker.stale).toBe(false);
    expect(got.ready).toBe(expected.ready);
    expect(got.ready, expected.refusals.join('; ')).toBe(true);
    for (const c of expected.cameras) {
      const w = got.cameras.find((x) => x.slot === c.slot)!;
      expect(Math.abs(w.pose.theta - c.pose.theta)).toBeLessThan(1e-9);
      expect(Math.hypot(w.pose.tx - c.pose.tx, w.pose.ty - c.pose.ty)).toBeLessThan(1e-9);
      expect(Math.abs(w.lagMs - c.lagMs)).toBeLessThan(1e-6);
    }
    // handing the views over costs the caller a small part of solving them
    expect(kickMs).toBeLessThan(Math.max(20, (t1 - t0 - kickMs) / 2));
    // the result is kept for the caller, and a new kick without new views starts nothing
    bg.kick();
    expect(bg.result()).toBe(got);
  });

  it('solveAll: the views collected so far solved in the worker (an accept), while a solve on fewer views was running', async () => {
    const world = new SimWorld({
      rows: 1,
      cols: 2,
      spacingM: [2.2, 1.6],
      seed: 3,
      noiseModel: 'geometry',
      targets: [
        {
          path: waypointsPath(
            [
              [-0.6, 0.2],
              [3.0, 0.2],
              [3.0, -0.2],
              [-0.6, -0.2],
              [-0.6, 0.2],
              [3.0, 0.2],
            ],
            0.8,
            0.5,
          ),
        },
      ],
      sceneLagMs: { r0c1: 40 },
    });
    const options = { grid: world.grid() };
    const joint = new JointRegistration(options);
    const bg = new BackgroundJointSolver(joint, options);
    const feed = (seconds: number) => {
      for (let f = 0; f < seconds * world.fps; f++)
        for (const m of world.step()) if (m.message.type === 'detections') joint.observe(m.slotId, m.message, m.message.captureTimeMs);
    };
    feed(8);
    bg.kick(); // a solve on the first 8 s is in flight
    feed(12);
    const inLine = new JointRegistration(options);
    inLine.load(joint.snapshot());
    const expected = inLine.progress();
    await bg.solveAll();
    bg.close();
    expect(joint.stale, 'the latest result is on every view').toBe(false);
    const got = joint.latest()!;
    // (the worker started from the first solve's estimate: the same optimum within its convergence, 1 µm)
    for (const c of expected.cameras) {
      const w = got.cameras.find((x) => x.slot === c.slot)!;
      expect(Math.hypot(w.pose.tx - c.pose.tx, w.pose.ty - c.pose.ty)).toBeLessThan(1e-6);
    }
    // nothing new: resolves at once
    await bg.solveAll();
  });
});
