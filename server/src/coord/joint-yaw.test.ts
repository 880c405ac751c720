// Coded markers' headings in registration from passes: one simultaneous view fixes two cameras' relative yaw.
import { describe, expect, it } from 'vitest';
import type { Detections } from '@roundel/protocol';
import { SimWorld } from '../sim/index.ts';
import { JointRegistration } from './joint-registration.ts';
import { headingNoise } from './joint-yaw.ts';
import { wrap } from './floor-pose.ts';
import { trueFloorPose } from './registration-harness.ts';
import type { View } from './joint-segments.ts';

const DEG = Math.PI / 180;

/** Two cameras 2.3 m apart (a 0.26 m overlap); one marker standing still in the overlap for `seconds`. */
function stillInOverlap(o: { id?: number; seconds: number; rewrite?: (slot: string, m: Detections) => Detections }) {
  const world = new SimWorld({
    rows: 1,
    cols: 2,
    spacingM: [2.3, 1.6],
    seed: 7,
    noiseModel: 'geometry',
    yawNoiseDeg: 0.5,
    targets: [{ path: () => [1.15, 0.1], headingRad: 0.7, ...(o.id === undefined ? {} : { id: o.id }) }],
    placementErrors: { perSlot: { r0c0: { yawDeg: 0, dxM: 0, dyM: 0 }, r0c1: { yawDeg: 1.2, dxM: 0.02, dyM: -0.015 } } },
  });
  const reg = new JointRegistration({ grid: world.grid() });
  for (let f = 0; f < o.seconds * world.fps; f++)
    for (const m of world.step())
      if (m.message.type === 'detections') {
        const msg = o.rewrite ? o.rewrite(m.slotId, m.message) : m.message;
        reg.observe(m.slotId, msg, msg.captureTimeMs);
      }
  const r = reg.progress();
  const c = r.cameras.find((x) => x.slot === 'r0c1')!;
  const t = trueFloorPose(world, 'r0c1');
  return { r, c, yawErrDeg: wrap(c.pose.theta - t.theta) / DEG, posErrM: Math.hypot(c.pose.tx - t.tx, c.pose.ty - t.ty) };
}

describe("coded markers' headings tie the cameras' yaws", () => {
  it('a plain marker standing still in an overlap leaves the yaw open (one point turns freely about itself)', () => {
    const { c } = stillInOverlap({ seconds: 4 });
    expect(c.yawStdDeg).toBeGreaterThan(0.3);
    expect(c.ready).toBe(false);
    expect(c.reason).toMatch(/yaw known to ±/);
  });

  it('a coded one fixes it: yaw and position of the second camera from 4 s of one still marker', () => {
    const { c, yawErrDeg, posErrM } = stillInOverlap({ id: 5, seconds: 4 });
    expect(c.yawStdDeg).toBeLessThanOrEqual(0.066);
    expect(Math.abs(yawErrDeg)).toBeLessThanOrEqual(Math.max(0.05, 4 * c.yawStdDeg));
    expect(posErrM).toBeLessThanOrEqual(0.002);
    // a still marker cannot tell a lag: the registration says so rather than guessing
    expect(c.reason).toMatch(/lag known to ±/);
  });

  it('misread headings (one read in sixteen a quarter turn off) are rejected, not averaged in', () => {
    let k = 0;
    const { r, c, yawErrDeg } = stillInOverlap({
      id: 5,
      seconds: 4,
      rewrite: (slot, m) =>
        slot === 'r0c1' && k++ % 16 === 3 ? { ...m, targets: m.targets.map((t) => ({ ...t, yaw: (t.yaw ?? 0) + Math.PI / 2 })) } : m,
    });
    expect(Math.abs(yawErrDeg)).toBeLessThanOrEqual(Math.max(0.05, 4 * c.yawStdDeg));
    expect(c.yawStdDeg).toBeLessThanOrEqual(0.066);
    expect(r.yawOutliers).toBeGreaterThan(0);
  });

  it("a camera's heading noise is read from its own views (second differences, robust to a turn)", () => {
    let seed = 11;
    const rnd = () => ((seed = (seed * 16807) % 2147483647) - 1) / 2147483646;
    const gauss = () => Math.sqrt(-2 * Math.log(1 - rnd())) * Math.cos(2 * Math.PI * rnd());
    const views: View[] = [];
    // a marker turning at 20°/s, read every 33 ms with 0.8° noise, and across the ±π wrap
    for (let i = 0; i < 300; i++)
      views.push({ tMs: i * 33, q: [0, 0], varM2: 1e-6, track: 'm1', yaw: wrap(3 + 20 * DEG * i * 0.033 + 0.8 * DEG * gauss()) });
    expect(headingNoise(views) / DEG).toBeGreaterThan(0.8 * 0.8);
    expect(headingNoise(views) / DEG).toBeLessThan(0.8 * 1.25);
    // too few reads: the default, not a guess from three
    expect(headingNoise(views.slice(0, 5)) / DEG).toBeCloseTo(0.5, 6);
  });
});
