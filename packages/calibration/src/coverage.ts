import type { CameraModel, Vec2, Vec3 } from './types.ts';
import { homographyDLT, idealCamera } from '@roundel/geometry';

export type TiltDirection = 'frontal' | 'left' | 'right' | 'up' | 'down';

export interface CoverageCell {
  row: number;
  col: number;
  /** Cell rectangle, px. */
  x0: number;
  y0: number;
  x1: number;
  y1: number;
  /** Views with at least 3 dots in this cell. */
  views: number;
  covered: boolean;
}

export interface ViewTilt {
  /** Angle between the sheet normal and the optical axis, degrees. */
  tiltDeg: number;
  /** Side of the image toward which the sheet recedes ('frontal' below `frontalDeg`). */
  direction: TiltDirection;
}

export interface Coverage {
  /** 3×3 cells, row-major from the top-left. */
  cells: CoverageCell[];
  /** Views per tilt class; a class counts when tilted at least `minTiltDeg` (frontal: below `frontalDeg`). */
  tilts: Record<TiltDirection, number>;
  views: ViewTilt[];
  /** Sentences telling the user what to capture next; empty when complete. */
  missing: string[];
  complete: boolean;
}

export interface CoverageOptions {
  /** Known or approximate camera; default: focal length 0.8 × the larger image side, principal point at the centre. */
  camera?: CameraModel;
  /** Tilts below this count as frontal, degrees; default 10. */
  frontalDeg: number;
  /** Tilts from this angle count for their direction, degrees; default 20. */
  minTiltDeg: number;
  /** Views wanted in total; default 10. */
  minViews: number;
}

const CELL_NAMES = [
  ['top-left', 'top', 'top-right'],
  ['left', 'centre', 'right'],
  ['bottom-left', 'bottom', 'bottom-right'],
];
const TILT_HINT: Record<TiltDirection, string> = {
  frontal: 'hold the sheet flat, facing the camera',
  left: 'tilt the sheet about 30° so its left side is farther from the camera',
  right: 'tilt the sheet about 30° so its right side is farther from the camera',
  up: 'tilt the sheet about 30° so its top is farther from the camera',
  down: 'tilt the sheet about 30° so its bottom is farther from the camera',
};

/**
 * Which parts of the image and which tilts the accepted views still miss. Tilts come from each view's plane-to-image
 * homography decomposed with the (approximate) camera, so it works before any calibration exists.
 */
export function calibrationCoverage(
  views: { imagePoints: Vec2[]; objectPoints: Vec3[] }[],
  width: number,
  height: number,
  options: Partial<CoverageOptions> = {},
): Coverage {
  const o: CoverageOptions = { frontalDeg: 10, minTiltDeg: 20, minViews: 10, ...options };
  const cam = o.camera ?? idealCamera(width, height, 0.8 * Math.max(width, height));
  const cells: CoverageCell[] = [];
  for (let r = 0; r < 3; r++)
    for (let c = 0; c < 3; c++) {
      cells.push({
        row: r,
        col: c,
        x0: (c * width) / 3,
        y0: (r * height) / 3,
        x1: ((c + 1) * width) / 3,
        y1: ((r + 1) * height) / 3,
        views: 0,
        covered: false,
      });
    }
  const tilts: Record<TiltDirection, number> = { frontal: 0, left: 0, right: 0, up: 0, down: 0 };
  const vt: ViewTilt[] = [];
  for (const v of views) {
    const counts = new Array<number>(9).fill(0);
    for (const [u, w] of v.imagePoints) {
      const c = Math.min(2, Math.max(0, Math.floor((3 * u) / width))),
        r = Math.min(2, Math.max(0, Math.floor((3 * w) / height)));
      counts[r * 3 + c]++;
    }
    counts.forEach((n, k) => {
      if (n >= 3) cells[k].views++;
    });
    const t = viewTilt(cam, v, o.frontalDeg);
    vt.push(t);
    if (t.direction === 'frontal') tilts.frontal++;
    else if (t.tiltDeg >= o.minTiltDeg) tilts[t.direction]++;
  }
  for (const c of cells) c.covered = c.views > 0;
  const missing: string[] = [];
  const uncovered = cells.filter((c) => !c.covered).map((c) => CELL_NAMES[c.row][c.col]);
  if (uncovered.length) missing.push(`show the sheet in the ${uncovered.join(', ')} of the image`);
  for (const d of ['frontal', 'left', 'right', 'up', 'down'] as TiltDirection[]) if (tilts[d] === 0) missing.push(TILT_HINT[d]);
  if (views.length < o.minViews) missing.push(`take ${o.minViews - views.length} more view${o.minViews - views.length === 1 ? '' : 's'}`);
  return { cells, tilts, views: vt, missing, complete: missing.length === 0 };
}

/** Tilt of one view from its homography and an approximate camera (distortion ignored). */
export function viewTilt(cam: CameraModel, v: { imagePoints: Vec2[]; objectPoints: Vec3[] }, frontalDeg = 10): ViewTilt {
  const img = v.imagePoints.map(([u, w]) => [(u - cam.cx) / cam.fx, (w - cam.cy) / cam.fy] as Vec2);
  const obj = v.objectPoints.map((p) => [p[0], p[1]] as Vec2);
  const H = homographyDLT(obj, img) as number[];
  const r1: Vec3 = [H[0], H[3], H[6]],
    r2: Vec3 = [H[1], H[4], H[7]];
  let n: Vec3 = [r1[1] * r2[2] - r1[2] * r2[1], r1[2] * r2[0] - r1[0] * r2[2], r1[0] * r2[1] - r1[1] * r2[0]];
  const len = Math.hypot(...n);
  n = [n[0] / len, n[1] / len, n[2] / len];
  if (n[2] < 0) n = [-n[0], -n[1], -n[2]]; // normal pointing away from the camera
  const tiltDeg = (Math.acos(Math.min(1, n[2])) * 180) / Math.PI;
  if (tiltDeg < frontalDeg) return { tiltDeg, direction: 'frontal' };
  // Depth grows toward (-n_x, -n_y) in the image.
  const dx = -n[0],
    dy = -n[1];
  const direction: TiltDirection = Math.abs(dx) >= Math.abs(dy) ? (dx < 0 ? 'left' : 'right') : dy < 0 ? 'up' : 'down';
  return { tiltDeg, direction };
}
