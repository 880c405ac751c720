// Forward model: the image ellipse of a 3D circle (the inverse of ellipseToPose), for tests and simulations.
import type { CameraModel, Ellipse, Vec2, Vec3 } from './types.ts';
import { projectPoint } from './camera.ts';
import { conicToEllipse, fitEllipse } from './conic.ts';
import { cross3, invert3, normalize3, transpose3 } from './linalg.ts';

/** Orthonormal in-plane axes (u1, u2) of a plane with the given normal, with u1 × u2 = normal. */
export function planeAxes(normal: Vec3): [Vec3, Vec3] {
  const n = normalize3(normal);
  const helper: Vec3 = Math.abs(n[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
  const u1 = normalize3(cross3(helper, n));
  const u2 = cross3(n, u1);
  return [u1, u2];
}

/**
 * Image ellipse (distorted pixels) of a circle with centre and normal in the camera frame and radius radiusM.
 * Exact without distortion; with distortion (or opts.fit), the least-squares ellipse through opts.samples (default 720)
 * projected edge points (the distorted image of a circle is not exactly an ellipse).
 */
export function projectCircle(
  cam: CameraModel,
  centre: Vec3,
  normal: Vec3,
  radiusM: number,
  opts: { samples?: number; fit?: boolean } = {},
): Ellipse {
  const [u1, u2] = planeAxes(normal);
  const samples = opts.samples ?? 720;
  const distorted = cam.k1 !== 0 || cam.k2 !== 0 || cam.k3 !== 0 || cam.p1 !== 0 || cam.p2 !== 0;
  if (distorted || opts.fit) {
    const pts: Vec2[] = [];
    for (let i = 0; i < samples; i++) {
      const t = (2 * Math.PI * i) / samples;
      const c = Math.cos(t) * radiusM;
      const s = Math.sin(t) * radiusM;
      pts.push(
        projectPoint(cam, [centre[0] + c * u1[0] + s * u2[0], centre[1] + c * u1[1] + s * u2[1], centre[2] + c * u1[2] + s * u2[2]]),
      );
    }
    return fitEllipse(pts);
  }
  // Pixel = K·[r·u1  r·u2  C]·(s, t, 1) maps the unit circle s² + t² = 1; its conic is H⁻ᵀ·diag(1, 1, −1)·H⁻¹.
  const M = [
    radiusM * u1[0],
    radiusM * u2[0],
    centre[0],
    radiusM * u1[1],
    radiusM * u2[1],
    centre[1],
    radiusM * u1[2],
    radiusM * u2[2],
    centre[2],
  ];
  const K = [cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1];
  const H = new Array<number>(9).fill(0);
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) H[i * 3 + j] += K[i * 3 + k] * M[k * 3 + j];
  const Hi = invert3(H);
  const HiT = transpose3(Hi);
  const C0 = [1, 0, 0, 0, 1, 0, 0, 0, -1];
  const tmp = new Array<number>(9).fill(0);
  const Q = new Array<number>(9).fill(0);
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) tmp[i * 3 + j] += HiT[i * 3 + k] * C0[k * 3 + j];
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) Q[i * 3 + j] += tmp[i * 3 + k] * Hi[k * 3 + j];
  return conicToEllipse(Q);
}
