import { describe, expect, it } from 'vitest';
import { defaultCameraModel, floorFootprint, idealCamera } from '@roundel/geometry';
import { clipConvex, polygonArea } from './footprint.ts';

const DOWN = { R: [1, 0, 0, 0, -1, 0, 0, 0, -1], t: [1, 2, 2] as [number, number, number] };

describe('floorFootprint', () => {
  it('a camera 2 m above the floor looking down sees a rectangle of 2·(w/2)/f by 2·(h/2)/f metres per metre of height', () => {
    const cam = idealCamera(640, 480, 500);
    const p = floorFootprint(cam, DOWN);
    // image top-left → world (x − 1.28, y + 0.96): image v points along world −y
    const want = [
      [1 - 1.28, 2 + 0.96],
      [1 + 1.28, 2 + 0.96],
      [1 + 1.28, 2 - 0.96],
      [1 - 1.28, 2 - 0.96],
    ];
    p.forEach((q, i) => {
      expect(q[0]).toBeCloseTo(want[i][0], 9);
      expect(q[1]).toBeCloseTo(want[i][1], 9);
    });
  });

  it('barrel distortion widens the outline (more floor per pixel at the edges); samples follow each edge', () => {
    const cam = { ...idealCamera(640, 480, 500), k1: -0.2 };
    const p = floorFootprint(cam, DOWN, 4);
    expect(p).toHaveLength(16);
    expect(p[0][0]).toBeLessThan(1 - 1.28);
    expect(p[0][1]).toBeGreaterThan(2 + 0.96);
  });

  it('rays that do not reach the floor (camera tilted above the horizon) stop at 30 m', () => {
    const c = Math.cos(1.4),
      s = Math.sin(1.4); // tilt the optical axis 80° from straight down toward world +y
    const tilted = { R: [1, 0, 0, 0, -c, s, 0, -s, -c], t: [0, 0, 1] as [number, number, number] };
    const p = floorFootprint(defaultCameraModel(640, 480), tilted);
    for (const q of p) expect(Math.hypot(q[0], q[1])).toBeLessThanOrEqual(30 + 1e-9);
    expect(Math.max(...p.map((q) => q[1]))).toBeGreaterThan(5);
  });
});

describe('clipConvex', () => {
  const rect = (x0: number, y0: number, x1: number, y1: number): [number, number][] => [
    [x0, y0],
    [x1, y0],
    [x1, y1],
    [x0, y1],
  ];

  it('two neighbouring footprints overlap in the strip between them, whatever their orientation', () => {
    const a = rect(-1.28, -0.96, 1.28, 0.96),
      b = rect(2.2 - 1.28, -0.96, 2.2 + 1.28, 0.96);
    for (const [s, c] of [
      [a, b],
      [b, [...a].reverse()],
      [[...b].reverse(), a],
    ]) {
      const o = clipConvex(s, c);
      expect(polygonArea(o)).toBeCloseTo(0.36 * 1.92, 9);
      for (const [x] of o) {
        expect(x).toBeGreaterThanOrEqual(2.2 - 1.28 - 1e-9);
        expect(x).toBeLessThanOrEqual(1.28 + 1e-9);
      }
    }
  });

  it('footprints that do not touch have no overlap; a rotated square is cut along the clip edges', () => {
    expect(clipConvex(rect(0, 0, 1, 1), rect(2, 0, 3, 1))).toEqual([]);
    const diamond: [number, number][] = [
      [1, 0],
      [2, 1],
      [1, 2],
      [0, 1],
    ];
    expect(polygonArea(clipConvex(rect(0, 0, 2, 2), diamond))).toBeCloseTo(2, 9);
    expect(polygonArea(clipConvex(rect(1, 0, 3, 2), diamond))).toBeCloseTo(1, 9);
  });
});
