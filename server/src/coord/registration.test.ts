// Automatic registration ("wanding") against simulated cameras with unknown placement errors (no sockets).
import { describe, expect, it } from 'vitest';
import { type Detections, RegistrationMessage } from '@roundel/protocol';
import { stillPath } from '../sim/index.ts';
import {
  driveRegistration,
  grid2x2WandPoints,
  lineWandPoints,
  loopPath,
  percentile,
  setupWand,
  trueFloorPose,
} from './registration-harness.ts';
import { RegistrationNotReadyError, RegistrationSession } from './registration-session.ts';
import { floorPoseOf, pose3Of, Registration } from './registration.ts';

const FPS = 30;
const deg = (rad: number) => (rad * 180) / Math.PI;
const mm = (m: number) => (m * 1000).toFixed(2);

/** Wands one loop (there and back), checks the recovered poses, accepts them, runs the loop again; returns the numbers. */
function wandAndAccept(rows: number, cols: number, seed: number) {
  const { path, periodS } = loopPath(rows === 1 ? lineWandPoints(cols) : grid2x2WandPoints(), 0.5);
  const run = setupWand({
    rows,
    cols,
    seed,
    targets: [{ path }],
    clockOffsetSpreadMs: 400,
    placementErrors: { maxYawDeg: 1, maxPositionM: 0.01, seed: seed * 7 + 1 },
  });
  const frames = Math.ceil(periodS * FPS);
  const before = driveRegistration(run, { frames });
  const result = run.reg.solve();
  const errors = result.cameras.map((c) => {
    const t = trueFloorPose(run.world, c.slot);
    return {
      slot: c.slot,
      yawDeg: Math.abs(deg(c.pose.theta - t.theta)),
      posM: Math.hypot(c.pose.tx - t.tx, c.pose.ty - t.ty),
      placedYawDeg: deg(run.world.cameras.find((x) => x.slotId === c.slot)!.yawRad),
    };
  });
  // Accept: the hub stores these as the slots' registered poses.
  for (const [slot, pose] of Object.entries(run.reg.poses(result))) run.coord.setSlotPose(slot, pose);
  const after = driveRegistration(run, { frames, collect: false });
  const stats = (xs: { errorM: number }[]) => ({
    median: percentile(
      xs.map((p) => p.errorM),
      50,
    ),
    p99: percentile(
      xs.map((p) => p.errorM),
      99,
    ),
  });
  return { result, errors, before: stats(before), after: stats(after) };
}

function report(name: string, r: ReturnType<typeof wandAndAccept>): void {
  const lines = [
    `${name}: registration ${r.result.ready ? 'ready' : 'NOT ready'}, ${r.result.outliers} outliers rejected, ${r.result.iterations} GN iterations`,
  ];
  for (const o of r.result.overlaps)
    lines.push(
      `  overlap ${o.a}|${o.b}: ${o.pairs} pairs (${o.inliers} inliers), spread ${mm(o.spreadM)} mm, residual ${mm(o.residualRmsM)} mm, yaw σ ${o.yawStdDeg.toFixed(4)}°, ${o.ready ? 'ready' : o.reason}`,
    );
  for (const e of r.errors) {
    const c = r.result.cameras.find((x) => x.slot === e.slot)!;
    lines.push(
      `  ${e.slot}: placed yaw ${e.placedYawDeg.toFixed(3)}°, recovered Δyaw ${c.deltaYawDeg.toFixed(3)}° Δ(${mm(c.deltaM[0])}, ${mm(c.deltaM[1])}) mm; error yaw ${e.yawDeg.toFixed(4)}°, position ${mm(e.posM)} mm; residual ${mm(c.residualRmsM)} mm over ${c.pairs} pairs`,
    );
  }
  lines.push(
    `  world error of the fused track: before median ${mm(r.before.median)} mm p99 ${mm(r.before.p99)} mm → after median ${mm(r.after.median)} mm p99 ${mm(r.after.p99)} mm`,
  );
  console.log(lines.join('\n'));
}

function expectRecovered(r: ReturnType<typeof wandAndAccept>): void {
  expect(r.result.ready).toBe(true);
  for (const e of r.errors) {
    expect(e.yawDeg, `${e.slot} yaw`).toBeLessThan(0.2);
    expect(e.posM, `${e.slot} position`).toBeLessThan(0.005);
  }
  expect(r.after.median).toBeLessThan(r.before.median);
  expect(r.after.p99).toBeLessThan(r.before.p99);
}

describe('automatic registration (wanding)', () => {
  it('recovers the placement errors of a 1 × 3 line (yaw < 0.2°, position < 5 mm) and the fused track error drops after accepting', () => {
    const r = wandAndAccept(1, 3, 3);
    report('1 × 3 line', r);
    expectRecovered(r);
    expect(r.result.overlaps.filter((o) => o.ready).map((o) => `${o.a}|${o.b}`)).toEqual(['r0c0|r0c1', 'r0c1|r0c2']);
  });

  it('recovers the placement errors of a 2 × 2 grid, refined over all overlaps at once', () => {
    const r = wandAndAccept(2, 2, 11);
    report('2 × 2 grid', r);
    expectRecovered(r);
    expect(r.result.overlaps.filter((o) => o.ready).length).toBeGreaterThanOrEqual(4);
  });

  it('rejects outlier observations (k · MAD) and still recovers the poses', () => {
    const { path, periodS } = loopPath(lineWandPoints(2), 0.5);
    const run = setupWand({
      rows: 1,
      cols: 2,
      seed: 5,
      targets: [{ path }],
      placementErrors: { maxYawDeg: 1, maxPositionM: 0.01, seed: 9 },
    });
    let n = 0,
      corrupted = 0;
    const corrupt = (slot: string, msg: Detections): Detections => {
      if (slot !== 'r0c1' || !msg.targets.length || n++ % 15 !== 7) return msg;
      corrupted++;
      // A wrong detection 5–15 cm off (a reflection, a bad ellipse): same message otherwise.
      return {
        ...msg,
        targets: msg.targets.map((t) => ({
          ...t,
          positionCam: t.positionCam && [t.positionCam[0] + 0.05 + (0.1 * ((n * 37) % 11)) / 11, t.positionCam[1] - 0.06, t.positionCam[2]],
        })),
      };
    };
    driveRegistration(run, { frames: Math.ceil(periodS * FPS), corrupt });
    const res = run.reg.solve();
    const c = res.cameras.find((x) => x.slot === 'r0c1')!;
    const t = trueFloorPose(run.world, 'r0c1');
    console.log(
      `outliers: ${corrupted} corrupted frames of r0c1, ${res.outliers} pairs rejected; error yaw ${Math.abs(deg(c.pose.theta - t.theta)).toFixed(4)}°, position ${mm(Math.hypot(c.pose.tx - t.tx, c.pose.ty - t.ty))} mm`,
    );
    expect(corrupted).toBeGreaterThan(10);
    // Each corrupted frame spoils about two pairs (as the point and as an interpolation end).
    expect(res.outliers).toBeGreaterThanOrEqual(corrupted);
    expect(res.ready).toBe(true);
    expect(Math.abs(deg(c.pose.theta - t.theta))).toBeLessThan(0.2);
    expect(Math.hypot(c.pose.tx - t.tx, c.pose.ty - t.ty)).toBeLessThan(0.005);
  });

  it('reports an overlap with too little spread (the marker held in one spot) as not ready', () => {
    const run = setupWand({ rows: 1, cols: 2, seed: 2, targets: [{ path: stillPath([1.1, 0.2]) }], placementErrors: { seed: 4 } });
    driveRegistration(run, { frames: 90 });
    const res = run.reg.progress();
    const ov = res.overlaps[0];
    console.log(`still marker: ${ov.pairs} pairs, spread ${mm(ov.spreadM)} mm → ${ov.ready ? 'ready' : ov.reason}`);
    expect(ov.pairs).toBeGreaterThan(100);
    expect(ov.ready).toBe(false);
    expect(ov.reason).toMatch(/spread/);
    expect(res.ready).toBe(false);
    expect(res.cameras.find((c) => c.slot === 'r0c1')!.registered).toBe(false);
    // Nothing to accept for the unregistered camera.
    expect(Object.keys(run.reg.poses(res))).toEqual(['r0c0']);
  });

  it('reports progress per overlap while collecting, and checks its options', () => {
    const { path } = loopPath(lineWandPoints(2), 0.5);
    const run = setupWand({ rows: 1, cols: 2, seed: 1, targets: [{ path }] });
    driveRegistration(run, { frames: 30 });
    const early = run.reg.progress();
    expect(early.overlaps[0].pairs).toBe(0);
    expect(early.overlaps[0].reason).toMatch(/0 of 40 pairs/);
    driveRegistration(run, { frames: 30 * 6 });
    expect(run.reg.pairCount('r0c1', 'r0c0')).toBeGreaterThan(40);
    run.reg.reset();
    expect(run.reg.pairCount('r0c0', 'r0c1')).toBe(0);
    expect(() => new Registration({ grid: run.world.grid(), minPairs: 1 })).toThrow(/minPairs must be a number in \[3, 1000000\], got 1/);
    expect(() => new Registration({ grid: run.world.grid(), originSlot: 'r5c5' })).toThrow(/originSlot r5c5/);
    expect(() => new Registration({ grid: run.world.grid(), slots: ['r0c9'] })).toThrow(/slots: r0c9/);
    // Pose helpers round-trip.
    const p = { theta: 0.01, tx: 2.2, ty: -0.003 };
    const back = floorPoseOf(pose3Of(p, 2));
    expect(back.theta).toBeCloseTo(p.theta, 12);
    expect(back.tx).toBeCloseTo(p.tx, 12);
  });

  it('a hub session: throttled progress messages that parse, accept refused until ready, poses in the world frame', () => {
    const { path, periodS } = loopPath(lineWandPoints(2), 0.5);
    const run = setupWand({ rows: 1, cols: 2, seed: 8, targets: [{ path }], placementErrors: { seed: 3 } });
    const theta = 0.3,
      tx = 1,
      ty = -2;
    run.coord.setWorldFrame({ source: 'originCamera', originSlot: 'r0c0', transform: { theta, tx, ty } });
    const session = new RegistrationSession({
      grid: run.world.grid(),
      slots: ['r0c0', 'r0c1'],
      worldTransform: { theta, tx, ty },
      now: () => run.world.timeMs,
    });
    const sent: RegistrationMessage[] = [];
    // The hub feeds the session from its detections handler and asks for progress in its tick; here the harness's registration is replaced by the session's.
    const frames = Math.ceil(periodS * FPS);
    let f = 0;
    for (; f < 20; f++)
      for (const m of run.world.step())
        if (m.message.type === 'detections') {
          run.coord.onDetections(m.slotId, m.message, m.receiveTimeMs);
          session.observe(m.slotId, m.message, run.coord.clockOf(m.slotId).toHubTime(m.message.captureTimeMs));
          const out = session.tick();
          if (out) sent.push(out);
        }
    expect(() => session.accept()).toThrow(RegistrationNotReadyError);
    expect(() => session.accept()).toThrow(/r0c1 not registered \(r0c0\|r0c1: 0 of 40 pairs\)/);
    for (; f < frames; f++)
      for (const m of run.world.step())
        if (m.message.type === 'detections') {
          run.coord.onDetections(m.slotId, m.message, m.receiveTimeMs);
          session.observe(m.slotId, m.message, run.coord.clockOf(m.slotId).toHubTime(m.message.captureTimeMs));
          const out = session.tick();
          if (out) sent.push(out);
        }
    expect(sent.length).toBeGreaterThan(periodS * 1.5);
    expect(sent.length).toBeLessThan(periodS * 2 + 2);
    for (const m of sent) expect(RegistrationMessage.safeParse(JSON.parse(JSON.stringify(m))).success).toBe(true);
    const { poses, message } = session.accept();
    expect(message.state).toBe('accepted');
    expect(message.ready).toBe(true);
    // Stored poses are world ← camera: the grid-frame solution moved by the world transform.
    // the grid-frame solution accepted: the fit from passes when it was ready, else the wand's
    const joint = session.joint.progress();
    const grid = (joint.ready ? joint.cameras : session.registration.progress().cameras).find((c) => c.slot === 'r0c1')!.pose;
    const wf = floorPoseOf(poses.r0c1);
    expect(wf.theta).toBeCloseTo(grid.theta + theta, 9);
    expect(wf.tx).toBeCloseTo(Math.cos(theta) * grid.tx - Math.sin(theta) * grid.ty + tx, 9);
    const t = trueFloorPose(run.world, 'r0c1');
    expect(Math.abs(deg(grid.theta - t.theta))).toBeLessThan(0.2);
    expect(Math.hypot(grid.tx - t.tx, grid.ty - t.ty)).toBeLessThan(0.005);
  });
});
