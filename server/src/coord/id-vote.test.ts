import { computeEdgeDistances, type DetectedTarget, type Detections, type Pose } from '@roundel/protocol';
import { describe, expect, it } from 'vitest';
import { Coordinator } from './index.ts';
import { DEFAULT_ID_VOTE_SETTINGS, IdVote } from './id-vote.ts';

const W = 640,
  H = 480;
const grid = { rows: 1, cols: 2, spacingM: [2, 2] as [number, number], cameraHeightM: 2 };

/** A target below a downward camera at camera-frame (x, y, 2) with an optional ID read and in-plane yaw. */
function target(x: number, y: number, read?: { id: number; conf?: number; yaw?: number }): DetectedTarget {
  const u = (500 * x) / 2 + 319.5,
    v = (500 * y) / 2 + 239.5;
  const t: DetectedTarget = {
    ellipse: { cx: u, cy: v, a: 15, b: 15, angle: 0 },
    u,
    v,
    positionCam: [x, y, 2],
    normalCam: [0, 0, -1],
    stdM: [0.001, 0.001, 0.01],
    edgeDistances: computeEdgeDistances({ cx: u, cy: v, a: 15, b: 15, angle: 0 }, W, H),
    score: 0.9,
  };
  if (read) {
    t.id = read.id;
    t.idConfidence = read.conf ?? 0.9;
    if (read.yaw !== undefined) t.yaw = read.yaw;
  }
  return t;
}

const dets = (frameId: number, captureTimeMs: number, targets: DetectedTarget[]): Detections => ({
  type: 'detections',
  frameId,
  captureTimeMs,
  frameWidth: W,
  frameHeight: H,
  processingMs: 5,
  targets,
});

const angleDiff = (a: number, b: number) => Math.abs(((a - b + 3 * Math.PI) % (2 * Math.PI)) - Math.PI);

describe('marker IDs in the hub', () => {
  it('a momentary misread (even three frames in a row, at full confidence) never changes a published ID', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    const poses: Pose[] = [];
    for (let i = 0; i < 120; i++) {
      const t = 1000 + i * 33;
      // frames 40-42 read ID 4, frames 80-89 read nothing (blur), the rest read 3
      const read = i >= 40 && i < 43 ? { id: 4, conf: 1 } : i >= 80 && i < 90 ? undefined : { id: 3 };
      poses.push(...c.onDetections('r0c0', dets(i, t, [target(0.01 * i, 0, read)]), t + 5).poses);
    }
    expect(poses.length).toBeGreaterThan(110);
    expect(new Set(poses.map((p) => p.targetId))).toEqual(new Set(['m3']));
    expect(poses.every((p) => p.markerId === 3 && p.idConfidence! > 0.5 && p.idConfidence! <= 1)).toBe(true);
    expect(c.tracks().map((t) => [t.targetId, t.markerId])).toEqual([['m3', 3]]);
  });

  it('the first reads decide: a track is published only once its ID is confirmed, never under a guessed one', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    const names: string[] = [];
    // a wrong first read, then the right ones
    for (let i = 0; i < 10; i++) {
      const t = 1000 + i * 33;
      const read = i === 0 ? { id: 9, conf: 0.6 } : { id: 2, conf: 0.8 };
      for (const p of c.onDetections('r0c0', dets(i, t, [target(0, 0, read)]), t + 5).poses) names.push(p.targetId);
    }
    expect(names.length).toBeGreaterThan(5);
    expect(new Set(names)).toEqual(new Set(['m2']));
  });

  it('two robots crossing keep their IDs although the reads near the crossing are swapped or missing', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    const byName = new Map<string, number[]>();
    for (let i = 0; i < 100; i++) {
      const t = 1000 + i * 33;
      // robot 1 moves +x, robot 5 moves −x, 6 cm apart in y: they pass at frame 50
      const x1 = -0.5 + 0.02 * i,
        x5 = 0.5 - 0.02 * i;
      const near = Math.abs(x1 - x5) < 0.12;
      const r1 = near ? (i % 2 ? { id: 5, conf: 0.7 } : undefined) : { id: 1 };
      const r5 = near ? (i % 2 ? { id: 1, conf: 0.7 } : undefined) : { id: 5 };
      for (const p of c.onDetections('r0c0', dets(i, t, [target(x1, 0, r1), target(x5, 0.06, r5)]), t + 5).poses) {
        const a = byName.get(p.targetId) ?? [];
        a.push(p.position[0]);
        byName.set(p.targetId, a);
        expect(p.markerId).toBe(p.targetId === 'm1' ? 1 : 5);
      }
    }
    expect([...byName.keys()].sort()).toEqual(['m1', 'm5']);
    // world x = camera x below r0c0: m1 ends on the right, m5 on the left
    expect(byName.get('m1')!.at(-1)!).toBeGreaterThan(1.3);
    expect(byName.get('m5')!.at(-1)!).toBeLessThan(-1.3);
  });

  it('reads from two cameras vote together; a camera that keeps misreading at low confidence is outvoted', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    c.addCamera('r0c1');
    const names = new Set<string>();
    for (let i = 0; i < 60; i++) {
      const t = 1000 + i * 33;
      // world (1, 0): camera A sees it at camera x = 1, camera B (2 m to the right) at x = −1
      for (const p of c.onDetections('r0c0', dets(i, t, [target(1, 0, { id: 7, conf: 0.9 })]), t + 5).poses) names.add(p.targetId);
      for (const p of c.onDetections('r0c1', dets(i, t + 2, [target(-1, 0, { id: 8, conf: 0.3 })]), t + 7).poses) names.add(p.targetId);
    }
    expect([...names]).toEqual(['m7']);
    expect(c.tracks().filter((t) => t.confirmed)).toHaveLength(1);
  });

  it('publishes the heading in the world frame (downward camera: world yaw = −plane yaw) and holds it briefly', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    let last: Pose | undefined;
    for (let i = 0; i < 10; i++) {
      const t = 1000 + i * 33;
      last = c.onDetections('r0c0', dets(i, t, [target(0.2, 0.1, { id: 3, yaw: 0.5 })]), t + 5).poses[0] ?? last;
    }
    expect(angleDiff(last!.yaw!, -0.5)).toBeLessThan(1e-9);
    // a frame without a read keeps the last heading; after YAW_HOLD_MS it is gone
    const held = c.onDetections('r0c0', dets(10, 1000 + 10 * 33, [target(0.2, 0.1)]), 1000 + 10 * 33 + 5).poses[0];
    expect(held.markerId).toBe(3);
    expect(angleDiff(held.yaw!, -0.5)).toBeLessThan(1e-9);
    const later = c.onDetections('r0c0', dets(11, 1000 + 10 * 33 + 600, [target(0.2, 0.1)]), 1000 + 10 * 33 + 605).poses[0];
    expect(later.yaw).toBeUndefined();
  });

  it('a track first seen without a readable ID is published as t<n>, then takes its marker name once the ID is read', () => {
    const c = new Coordinator({ grid, now: () => 0 });
    c.addCamera('r0c0');
    const names: string[] = [];
    for (let i = 0; i < 40; i++) {
      const t = 1000 + i * 33;
      const p = c.onDetections('r0c0', dets(i, t, [target(0, 0, i >= 20 ? { id: 6 } : undefined)]), t + 5).poses[0];
      if (p) names.push(`${p.targetId}:${p.markerId ?? '-'}`);
    }
    expect(names[0]).toBe('t1:-');
    expect(names.at(-1)).toBe('m6:6');
    const switches = names.filter((n, k) => k > 0 && n !== names[k - 1]);
    expect(switches).toEqual(['m6:6']);
  });

  it('sustained contrary reads do change the ID (the vote is not stuck), and settings are checked', () => {
    const s = { ...DEFAULT_ID_VOTE_SETTINGS };
    const v = new IdVote();
    for (let i = 0; i < 300; i++) v.add(3, 0.9, i * 33, s);
    expect(v.decide(s, () => false)).toBe(3);
    v.id = 3;
    let t = 300 * 33,
      switchedAfterMs = -1;
    for (let i = 0; i < 400 && switchedAfterMs < 0; i++, t += 33) {
      v.add(4, 0.9, t, s);
      if (v.decide(s, () => false) === 4) switchedAfterMs = t - 300 * 33;
    }
    // log2(5) ≈ 2.3 half-lives of nothing but ID 4 (4x the votes), not a frame or two
    expect(switchedAfterMs).toBeGreaterThan(2500);
    expect(switchedAfterMs).toBeLessThan(8000);
    expect(() => new Coordinator({ grid, settings: { tracking: { idSwitchRatio: 0.5 } } })).toThrow(
      'settings.tracking.idSwitchRatio must be a number in [1, 1000000], got 0.5',
    );
    expect(() => new Coordinator({ grid, settings: { tracking: { idVoteHalfLifeMs: 0 } } })).toThrow(
      /idVoteHalfLifeMs must be a number in \[1, 3600000\]/,
    );
  });
});
