import { describe, expect, it } from 'vitest';
import { projectPoint, rotationFromTiltYaw } from '@roundel/scene';
import { asymmetricGridObjectPoints, calibrationCoverage, type Vec2, type Vec3 } from './index.ts';

const cam = { width: 640, height: 480, fx: 600, fy: 600, cx: 319.5, cy: 239.5, k1: 0, k2: 0, p1: 0, p2: 0, k3: 0 };
const obj = asymmetricGridObjectPoints(11, 4, 0.02);

/** Image points of the grid centred at `position` (camera frame) with rotation R. */
function view(position: Vec3, R: number[]): { imagePoints: Vec2[]; objectPoints: Vec3[] } {
  const imagePoints = obj.map(([x, y]) => {
    const lx = x - 0.07,
      ly = y - 0.1;
    return projectPoint(cam, [
      position[0] + R[0] * lx + R[1] * ly,
      position[1] + R[3] * lx + R[4] * ly,
      position[2] + R[6] * lx + R[7] * ly,
    ]) as Vec2;
  });
  return { imagePoints, objectPoints: obj };
}

describe('calibrationCoverage', () => {
  it('names the image parts and tilts still missing after two frontal centre views', () => {
    const c = calibrationCoverage([view([0, 0, 0.9], rotationFromTiltYaw(0)), view([0.01, 0, 0.9], rotationFromTiltYaw(0.05))], 640, 480);
    expect(c.complete).toBe(false);
    expect(c.cells.filter((x) => x.covered).map((x) => `${x.row}${x.col}`)).toEqual(['11']);
    expect(c.tilts.frontal).toBe(2);
    expect(c.missing[0]).toMatch(/top-left, top, top-right, left, right, bottom-left, bottom, bottom-right/);
    expect(c.missing).toContain('tilt the sheet about 30° so its left side is farther from the camera');
    expect(c.missing).toContain('take 8 more views');
  });

  it('classifies tilt directions: the side that recedes', () => {
    // Rotating about the image y axis by +30°: plane normal gets +x, so the left side recedes.
    const leftView = view([0, 0, 0.6], rotationFromTiltYaw(Math.PI / 6, Math.PI / 2));
    const left = calibrationCoverage([leftView], 640, 480, { camera: cam }).views[0];
    expect(left.direction).toBe('left');
    expect(left.tiltDeg).toBeCloseTo(30, 1);
    // Without a camera (default focal 0.8 × 640 px instead of 600) the tilt is still roughly right.
    expect(Math.abs(calibrationCoverage([leftView], 640, 480).views[0].tiltDeg - 30)).toBeLessThan(6);
    const right = calibrationCoverage([view([0, 0, 0.6], rotationFromTiltYaw(-Math.PI / 6, Math.PI / 2))], 640, 480).views[0];
    expect(right.direction).toBe('right');
    const up = calibrationCoverage([view([0, 0, 0.6], rotationFromTiltYaw(-Math.PI / 6, 0))], 640, 480).views[0];
    expect(up.direction).toBe('up');
    const down = calibrationCoverage([view([0, 0, 0.6], rotationFromTiltYaw(Math.PI / 6, 0))], 640, 480).views[0];
    expect(down.direction).toBe('down');
  });

  it('is complete with 3 × 3 positions and all tilts', () => {
    const views = [];
    const tilts: [number, number][] = [
      [0, 0],
      [0.5, Math.PI / 2],
      [-0.5, Math.PI / 2],
      [0.5, 0],
      [-0.5, 0],
    ];
    for (let r = -1; r <= 1; r++)
      for (let c = -1; c <= 1; c++)
        views.push(view([c * 0.17, r * 0.12, 0.9], rotationFromTiltYaw(...tilts[(r + 1) * 3 + c + 1 < 5 ? (r + 1) * 3 + c + 1 : 0])));
    views.push(view([0, 0, 0.7], rotationFromTiltYaw(0.5, Math.PI / 2)));
    const cov = calibrationCoverage(views, 640, 480);
    expect(cov.missing).toEqual([]);
    expect(cov.complete).toBe(true);
  });
});
