import type { CameraModel, Vec2, Vec3 } from './types.ts';

/** Projects object points with a camera and a view pose (Rodrigues rvec, tvec), OpenCV model, px. */
export function projectWithPose(cam: CameraModel, rvec: Vec3, tvec: Vec3, objectPoints: Vec3[]): Vec2[] {
  const R = rodrigues(rvec);
  return objectPoints.map(([X, Y, Z]) => {
    const x = R[0] * X + R[1] * Y + R[2] * Z + tvec[0];
    const y = R[3] * X + R[4] * Y + R[5] * Z + tvec[1];
    const z = R[6] * X + R[7] * Y + R[8] * Z + tvec[2];
    return distortToPixel(cam, x / z, y / z);
  });
}

export function distortToPixel(cam: CameraModel, x: number, y: number): Vec2 {
  const r2 = x * x + y * y;
  const radial = 1 + r2 * (cam.k1 + r2 * (cam.k2 + r2 * cam.k3));
  const xd = x * radial + 2 * cam.p1 * x * y + cam.p2 * (r2 + 2 * x * x);
  const yd = y * radial + cam.p1 * (r2 + 2 * y * y) + 2 * cam.p2 * x * y;
  return [cam.fx * xd + cam.cx, cam.fy * yd + cam.cy];
}

/** Rodrigues vector → 3x3 row-major rotation. */
export function rodrigues(r: Vec3): number[] {
  const th = Math.hypot(r[0], r[1], r[2]);
  if (th < 1e-12) return [1, 0, 0, 0, 1, 0, 0, 0, 1];
  const x = r[0] / th,
    y = r[1] / th,
    z = r[2] / th,
    c = Math.cos(th),
    s = Math.sin(th),
    t = 1 - c;
  return [
    t * x * x + c,
    t * x * y - s * z,
    t * x * z + s * y,
    t * x * y + s * z,
    t * y * y + c,
    t * y * z - s * x,
    t * x * z - s * y,
    t * y * z + s * x,
    t * z * z + c,
  ];
}
