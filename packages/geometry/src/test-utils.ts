// Synthetic data for the tests: images of 3D circles and tilted normals.
import type { CameraModel, Ellipse, Vec3 } from './types.ts';
import { planeAxes, projectCircle } from './circle-image.ts';
import { normalize3 } from './linalg.ts';

export const cam720: CameraModel = {
  width: 1280,
  height: 720,
  fx: 1000,
  fy: 1000,
  cx: 639.5,
  cy: 359.5,
  k1: 0,
  k2: 0,
  p1: 0,
  p2: 0,
  k3: 0,
};

/** Exact image ellipse of a circle (the camera must have no distortion). */
export function projectCircleExact(cam: CameraModel, centre: Vec3, normal: Vec3, radiusM: number): Ellipse {
  return projectCircle({ ...cam, k1: 0, k2: 0, k3: 0, p1: 0, p2: 0 }, centre, normal, radiusM);
}

/** Least-squares ellipse through 720 projected (distorted) points of a circle. */
export function projectCircleFitted(cam: CameraModel, centre: Vec3, normal: Vec3, radiusM: number): Ellipse {
  return projectCircle(cam, centre, normal, radiusM, { fit: true });
}

/** A normal facing the camera, tilted by tiltRad from the line of sight, rotated by azimuthRad around it. */
export function tiltedNormal(centre: Vec3, tiltRad: number, azimuthRad: number): Vec3 {
  const toCam = normalize3([-centre[0], -centre[1], -centre[2]]);
  const [a, b] = planeAxes(toCam);
  const s = Math.sin(tiltRad);
  const c = Math.cos(tiltRad);
  return normalize3([
    c * toCam[0] + s * (Math.cos(azimuthRad) * a[0] + Math.sin(azimuthRad) * b[0]),
    c * toCam[1] + s * (Math.cos(azimuthRad) * a[1] + Math.sin(azimuthRad) * b[1]),
    c * toCam[2] + s * (Math.cos(azimuthRad) * a[2] + Math.sin(azimuthRad) * b[2]),
  ]);
}
