// One marker gives one track: a coded marker is never published under a second, plain t<n> name beside its m<id>
// (regressions of the dashboard-registration suite's "marker IDs and headings" scene), and lost tracks never take a
// detection a live track explains.
import { computeEdgeDistances, HandoffEvent, type DetectedTarget, type Detections, type Pose } from '@roundel/protocol';
import { describe, expect, it } from 'vitest';
import { driveCoordinator, SimWorld, type SimOptions, stillPath, waypointsPath } from '../sim/index.ts';
import { Coordinator, toHandoffEvent } from './index.ts';

const W = 640,
  H = 480;
const grid = { rows: 1, cols: 2, spacingM: [2.2, 1.6] as [number, number], cameraHeightM: 2 };

/** A detection of a floor point (world x, y) by a downward camera at (slotXM, 0, 2). */
function seen(slotXM: number, world: [number, number], extra: Partial<DetectedTarget> = {}): DetectedTarget {
  const p: [number, number, number] = [world[0] - slotXM, -world[1], 2];
  const u = (500 * p[0]) / p[2] + 319.5,
    v = (500 * p[1]) / p[2] + 239.5;
  return {
    ellipse: { cx: u, cy: v, a: 15, b: 15, angle: 0 },
    u,
    v,
    positionCam: p,
    normalCam: [0, 0, -1],
    stdM: [0.002, 0.002, 0.01],
    edgeDistances: computeEdgeDistances({ cx: u, cy: v, a: 15, b: 15, angle: 0 }, W, H),
    score: 0.9,
    ...extra,
  };
}

function frame(frameId: number, captureTimeMs: number, targets: DetectedTarget[]): Detections {
  return { type: 'detections', frameId, captureTimeMs, frameWidth: W, frameHeight: H, processingMs: 5, targets };
}

const near = (p: Pose, at: [number, number], r: number) => Math.hypot(p.position[0] - at[0], p.position[1] - at[1]) < r;

// The dashboard-registration suite's 1 × 3 line: r0c1 and r0c2 are not where the tape grid says.
const PLACEMENT: NonNullable<SimOptions['placementErrors']> = {
  perSlot: {
    r0c0: { yawDeg: 0, dxM: 0, dyM: 0 },
    r0c1: { yawDeg: 1.2, dxM: 0.04, dyM: -0.03 },
    r0c2: { yawDeg: -0.6, dxM: -0.02, dyM: 0.04 },
  },
};

describe('one marker, one track', () => {
  // The hub of tests/dashboard-registration.test.ts: a plain marker is wanded through the overlaps, its phones
  // reconnect with a new scene (coded m3 still, a plain roundel, coded m12 moving) and the wand's track is lost by then.
  // The lost plain track used to be "recovered" by m3's first detection (the first one nothing explained): published
  // once as t1 at m3's spot and renamed m3 a frame later, which left a second track at m3 on the dashboard.
  for (const gapMs of [600, 1500, 3000])
    it(`a lost plain track is not recovered by a coded marker's detection (new scene ${gapMs} ms after the old one)`, () => {
      const w1 = new SimWorld({
        rows: 1,
        cols: 3,
        seed: 3,
        placementErrors: PLACEMENT,
        targets: [
          {
            path: waypointsPath(
              [
                [0, 0],
                [1.1, 0.2],
                [2.2, -0.2],
              ],
              0.5,
            ),
          },
        ],
      });
      let now = w1.timeMs;
      const coord = new Coordinator({ grid: w1.grid(), now: () => now });
      const before = driveCoordinator(w1, coord, {
        frames: 120,
        onFrame: (_f, t) => {
          now = t;
        },
      });
      expect([...new Set(before.poses.map((p) => p.targetId))]).toEqual(['t1']);
      for (const c of w1.cameras) coord.removeCamera(c.slotId);
      const M3: [number, number] = [0.5, 0.3],
        PLAIN: [number, number] = [-0.6, -0.4];
      const w2 = new SimWorld({
        rows: 1,
        cols: 3,
        seed: 5,
        startTimeMs: w1.timeMs + gapMs,
        placementErrors: PLACEMENT,
        targets: [
          { path: stillPath(M3), id: 3 },
          { path: stillPath(PLAIN) },
          {
            path: waypointsPath(
              [
                [1.6, -0.4],
                [2.8, -0.4],
              ],
              0.4,
            ),
            id: 12,
          },
        ],
      });
      for (let t = w1.timeMs; t < w2.startTimeMs; t += 50) coord.tick((now = t));
      const after = driveCoordinator(w2, coord, {
        frames: 120,
        onFrame: (_f, t) => {
          now = t;
        },
      });
      const atM3 = after.poses.filter((p) => near(p, M3, 0.3));
      expect(atM3.length).toBeGreaterThan(100);
      expect([...new Set(atM3.map((p) => p.targetId))]).toEqual(['m3']);
      expect(atM3.every((p) => p.markerId === 3)).toBe(true);
      // the plain roundel and m12 each under one name (the plain one may carry on the lost wand track's t1)
      expect(new Set(after.poses.filter((p) => near(p, PLAIN, 0.3)).map((p) => p.targetId)).size).toBe(1);
      expect(new Set(after.poses.filter((p) => p.position[0] > 1.3).map((p) => p.targetId))).toEqual(new Set(['m12']));
      expect(
        coord
          .tracks()
          .filter((t) => !t.lost && t.confirmed)
          .map((t) => t.targetId)
          .sort(),
      ).toEqual(expect.arrayContaining(['m12', 'm3']));
    });

  it('a coded marker appearing where a plain track was just lost starts its own m<id> track', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    const poses: Pose[] = [];
    let f = 0;
    for (; f < 30; f++) poses.push(...c.onDetections('r0c0', frame(f, 1000 + f * 33, [seen(0, [0.5, 0.3])]), 1006 + f * 33).poses);
    expect(new Set(poses.map((p) => p.targetId))).toEqual(new Set(['t1']));
    c.tick(1000 + f * 33 + 1500); // t1 lost
    expect(c.tracks().find((t) => t.targetId === 't1')!.lost).toBe(true);
    poses.length = 0;
    // 6 cm away (inside the gate of the lost t1), read as marker 3
    for (let k = 0; k < 30; k++, f++) {
      const t = 3000 + k * 33;
      poses.push(...c.onDetections('r0c0', frame(f, t, [seen(0, [0.56, 0.3], { id: 3, idConfidence: 0.9 })]), t + 6).poses);
    }
    expect(poses.length).toBeGreaterThan(20);
    expect(new Set(poses.map((p) => p.targetId))).toEqual(new Set(['m3']));
  });

  it('a lost track does not take a detection a live track explains, even when it is nearer', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    let f = 0;
    // a plain marker at (0.60, 0.3), seen for 1 s, then taken away: t1, lost
    for (; f < 30; f++) c.onDetections('r0c0', frame(f, 1000 + f * 33, [seen(0, [0.6, 0.3])]), 1006 + f * 33);
    c.tick(1000 + 30 * 33 + 1100);
    // coded m3 at (0.46, 0.3), 14 cm from where t1 was lost
    const poses: Pose[] = [];
    for (let k = 0; k < 30; k++, f++) {
      const t = 3000 + k * 33;
      poses.push(...c.onDetections('r0c0', frame(f, t, [seen(0, [0.46, 0.3], { id: 3, idConfidence: 0.9 })]), t + 6).poses);
    }
    expect(poses.at(-1)!.targetId).toBe('m3');
    // m3 moves toward the lost t1's spot and its ID is not read for a while: those views stay m3's
    poses.length = 0;
    for (let k = 0; k < 20; k++, f++) {
      const t = 4000 + k * 33;
      poses.push(...c.onDetections('r0c0', frame(f, t, [seen(0, [0.46 + 0.005 * (k + 1), 0.3])]), t + 6).poses);
    }
    expect(poses.length).toBe(20);
    expect(new Set(poses.map((p) => p.targetId))).toEqual(new Set(['m3']));
    expect(c.tracks().find((t) => t.targetId === 't1')?.lost).toBe(true);
  });

  it('a lost coded track is taken up by a read of its ID even beside a live plain track', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    let f = 0;
    // m3 at (0.62, 0.3) and a plain marker at (0.50, 0.3) for 1 s; then m3 is hidden for 1.5 s (lost)
    for (; f < 30; f++)
      c.onDetections(
        'r0c0',
        frame(f, 1000 + f * 33, [seen(0, [0.62, 0.3], { id: 3, idConfidence: 0.9 }), seen(0, [0.5, 0.3])]),
        1006 + f * 33,
      );
    for (let k = 0; k < 45; k++, f++) {
      const t = 1000 + f * 33;
      c.onDetections('r0c0', frame(f, t, [seen(0, [0.5, 0.3])]), t + 6);
      c.tick(t + 10);
    }
    expect(c.tracks().find((t) => t.targetId === 'm3')!.lost).toBe(true);
    // back at (0.60, 0.3), read as 3, in a frame where the plain marker is missed: m3 again, not the plain track
    const t = 1000 + f * 33;
    const out = c.onDetections('r0c0', frame(f, t, [seen(0, [0.6, 0.3], { id: 3, idConfidence: 0.9 })]), t + 6);
    expect(out.poses.map((p) => p.targetId)).toEqual(['m3']);
    expect(out.events.map((e) => e.reason)).toEqual(['m3 found again by r0c0']);
  });

  it("two cameras' views of a coded marker in their overlap, one without the ID, placement error 12 cm: one track", () => {
    // r0c0 (A) reads marker 3 at (1.10, 0.3); r0c1 (B), misplaced, sees it 12 cm off and reads no ID. B's first view
    // is beyond the gate (a plain track is born), its next ones are within it but nearer that plain track.
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    const poses: Pose[] = [];
    const events: string[] = [];
    for (let f = 0; f < 90; f++) {
      const t = 1000 + f * 33;
      const a = c.onDetections('r0c0', frame(f, t, [seen(0, [1.1, 0.3], { id: 3, idConfidence: 0.9 })]), t + 6);
      const bAt: [number, number] = f < 10 ? [1.1, 0.3] : f === 10 ? [1.27, 0.3] : [1.22, 0.3];
      const b = c.onDetections('r0c1', frame(f, t + 10, f < 8 ? [] : [seen(2.2, bAt)]), t + 16);
      poses.push(...a.poses, ...b.poses);
      events.push(...[...a.events, ...b.events].map((e) => e.reason));
    }
    expect(new Set(poses.map((p) => p.targetId))).toEqual(new Set(['m3']));
    expect(poses.filter((p) => p.cameras.length === 2).length).toBeGreaterThan(60);
    expect(
      c
        .tracks()
        .filter((t) => !t.lost)
        .map((t) => t.targetId),
    ).toEqual(['m3']);
    expect(events.filter((e) => /merged/.test(e))).toEqual([]); // the duplicate was never published, so no event
  });

  it('the same with the seeded simulator: r0c1 misplaced by 10 cm and 2°, without ID reads', () => {
    const w = new SimWorld({
      rows: 1,
      cols: 3,
      seed: 7,
      placementErrors: {
        perSlot: { r0c0: { yawDeg: 0, dxM: 0, dyM: 0 }, r0c1: { yawDeg: 2, dxM: 0.07, dyM: -0.07 }, r0c2: { yawDeg: 0, dxM: 0, dyM: 0 } },
      },
      targets: [{ path: stillPath([1.1, 0.3]), id: 3 }],
    });
    const step = w.step.bind(w);
    w.step = () =>
      step().map((m) =>
        m.message.type !== 'detections' || m.slotId !== 'r0c1'
          ? m
          : { ...m, message: { ...m.message, targets: m.message.targets.map(({ id: _id, ...t }) => t) } },
      );
    let now = w.timeMs;
    const coord = new Coordinator({ grid: w.grid(), now: () => now });
    const log = driveCoordinator(w, coord, {
      frames: 300,
      onFrame: (_f, t) => {
        now = t;
      },
    });
    expect(new Set(log.poses.map((p) => p.targetId))).toEqual(new Set(['m3']));
    expect(log.poses.filter((p) => p.cameras.length === 2).length).toBeGreaterThan(250);
  });

  it('a plain marker beside a coded one is not merged into it when a camera has seen both at once', () => {
    // B sees a plain marker 10 cm from coded m3 (A reads m3) and, in most frames, m3 too (without its ID).
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    const poses: Pose[] = [];
    for (let f = 0; f < 90; f++) {
      const t = 1000 + f * 33;
      poses.push(...c.onDetections('r0c0', frame(f, t, [seen(0, [1.1, 0.3], { id: 3, idConfidence: 0.9 })]), t + 6).poses);
      const bTargets = f % 5 === 4 ? [seen(2.2, [1.2, 0.3])] : [seen(2.2, [1.1, 0.3]), seen(2.2, [1.2, 0.3])];
      poses.push(...c.onDetections('r0c1', frame(f, t + 10, bTargets), t + 16).poses);
    }
    const names = new Set(poses.map((p) => p.targetId));
    expect(names).toEqual(new Set(['m3', 't1']));
    const t1 = poses.filter((p) => p.targetId === 't1');
    expect(t1.length).toBeGreaterThan(80);
    expect(t1.every((p) => near(p, [1.2, 0.3], 0.01))).toBe(true);
    expect(poses.filter((p) => p.targetId === 'm3').every((p) => near(p, [1.1, 0.3], 0.01))).toBe(true);
  });

  it('a published plain track whose ID is read late is renamed with a renamed event (old id, new id), and gets no more poses', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    const poses: Pose[] = [];
    const events: ReturnType<typeof toHandoffEvent>[] = [];
    for (let f = 0; f < 60; f++) {
      const t = 1000 + f * 33;
      // too small to decode for the first second, then read as marker 3
      const out = c.onDetections('r0c0', frame(f, t, [seen(0, [0.5, 0.3], f < 30 ? {} : { id: 3, idConfidence: 0.9 })]), t + 6);
      poses.push(...out.poses);
      events.push(...out.events.map(toHandoffEvent));
    }
    const renamed = events.filter((e) => e.kind === 'renamed');
    expect(renamed).toEqual([
      expect.objectContaining({ targetId: 't1', renamedTo: 'm3', camera: 'r0c0', reason: expect.stringContaining('marker ID 3') }),
    ]);
    const firstM3 = poses.findIndex((p) => p.targetId === 'm3');
    expect(firstM3).toBeGreaterThan(0);
    expect(poses.slice(0, firstM3).every((p) => p.targetId === 't1')).toBe(true);
    expect(poses.slice(firstM3).every((p) => p.targetId === 'm3')).toBe(true);
    expect(HandoffEvent.parse(renamed[0])).toEqual(renamed[0]);
  });
});
