import type { CameraModel, Vec2, Vec3 } from './types.ts';
import { distortToPixel, rodrigues } from './camera-math.ts';

const SAMPLES = 96;

/**
 * Perspective (and lens) bias of dot centroids: for each planar dot of radius `radiusM` centred at an object point,
 * the area centroid of its distorted image minus the distorted image of its centre, px, and the image area of each dot, px². Subtract it from a measured
 * centroid to get the projected centre. The boundary is sampled at 96 points and the polygon centroid taken.
 */
export function circleCentreBias(
  cam: CameraModel,
  rvec: Vec3,
  tvec: Vec3,
  objectPoints: Vec3[],
  radiusM: number,
): { bias: Vec2[]; areaPx: number[] } {
  const R = rodrigues(rvec);
  const proj = (X: number, Y: number, Z: number): Vec2 => {
    const x = R[0] * X + R[1] * Y + R[2] * Z + tvec[0];
    const y = R[3] * X + R[4] * Y + R[5] * Z + tvec[1];
    const z = R[6] * X + R[7] * Y + R[8] * Z + tvec[2];
    return distortToPixel(cam, x / z, y / z);
  };
  const bias: Vec2[] = [],
    areaPx: number[] = [];
  for (const [X, Y, Z] of objectPoints) {
    const c = proj(X, Y, Z);
    let A = 0,
      sx = 0,
      sy = 0;
    let prev = proj(X + radiusM, Y, Z);
    for (let k = 1; k <= SAMPLES; k++) {
      const t = (2 * Math.PI * k) / SAMPLES;
      const p = proj(X + radiusM * Math.cos(t), Y + radiusM * Math.sin(t), Z);
      const ax = prev[0] - c[0],
        ay = prev[1] - c[1],
        bx = p[0] - c[0],
        by = p[1] - c[1];
      const cr = ax * by - bx * ay;
      A += cr;
      sx += (ax + bx) * cr;
      sy += (ay + by) * cr;
      prev = p;
    }
    bias.push(A !== 0 ? [sx / (3 * A), sy / (3 * A)] : [0, 0]);
    areaPx.push(Math.abs(A) / 2);
  }
  return { bias, areaPx };
}
