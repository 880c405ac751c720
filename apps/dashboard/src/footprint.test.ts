import { describe, expect, it } from 'vitest';
import { defaultCameraModel, floorFootprint } from './footprint.ts';

const DOWN = { R: [1, 0, 0, 0, -1, 0, 0, 0, -1], t: [1, 2, 2] as [number, number, number] };

describe('floorFootprint', () => {
  it('a camera 2 m above the floor looking down sees a rectangle of 2·(w/2)/f by 2·(h/2)/f metres per metre of height', () => {
    const cam = defaultCameraModel(640, 480); // f = 500 px
    const p = floorFootprint(cam, DOWN);
    // image top-left → world (x − 1.28, y + 0.96): image v points along world −y
    const want = [[1 - 1.28, 2 + 0.96], [1 + 1.28, 2 + 0.96], [1 + 1.28, 2 - 0.96], [1 - 1.28, 2 - 0.96]];
    p.forEach((q, i) => { expect(q[0]).toBeCloseTo(want[i][0], 9); expect(q[1]).toBeCloseTo(want[i][1], 9); });
  });

  it('barrel distortion widens the outline (more floor per pixel at the edges); samples follow each edge', () => {
    const cam = { ...defaultCameraModel(640, 480), k1: -0.2 };
    const p = floorFootprint(cam, DOWN, 4);
    expect(p).toHaveLength(16);
    expect(p[0][0]).toBeLessThan(1 - 1.28);
    expect(p[0][1]).toBeGreaterThan(2 + 0.96);
  });

  it('rays that do not reach the floor (camera tilted above the horizon) stop at 30 m', () => {
    const c = Math.cos(1.4), s = Math.sin(1.4); // tilt the optical axis 80° from straight down toward world +y
    const tilted = { R: [1, 0, 0, 0, -c, s, 0, -s, -c], t: [0, 0, 1] as [number, number, number] };
    const p = floorFootprint(defaultCameraModel(640, 480), tilted);
    for (const q of p) expect(Math.hypot(q[0], q[1])).toBeLessThanOrEqual(30 + 1e-9);
    expect(Math.max(...p.map((q) => q[1]))).toBeGreaterThan(5);
  });
});
