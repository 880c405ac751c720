// Floor frames of downward cameras (automatic registration): planar poses, their Pose3 form, and a detection's
// floor point in its camera's own floor frame (x = image u, y = −image v).
import type { CameraModel, Detections } from '@roundel/protocol';
import { type Pose3, undistortPixel } from '@roundel/geometry';
import { DOWNWARD_R } from './grid.ts';

import type { Vec2 } from '@roundel/geometry';
export type { Vec2 };

/** Planar pose of a camera's floor frame in the origin camera's floor (grid) frame: p = R(theta)·q + [tx, ty]. */
export interface FloorPose {
  theta: number;
  tx: number;
  ty: number;
}

export function rot(theta: number, q: Vec2): Vec2 {
  const c = Math.cos(theta),
    s = Math.sin(theta);
  return [c * q[0] - s * q[1], s * q[0] + c * q[1]];
}

export function apply(p: FloorPose, q: Vec2): Vec2 {
  const r = rot(p.theta, q);
  return [r[0] + p.tx, r[1] + p.ty];
}

/** a ∘ b: first b, then a. */
export function compose(a: FloorPose, b: FloorPose): FloorPose {
  const t = apply(a, [b.tx, b.ty]);
  return { theta: wrap(a.theta + b.theta), tx: t[0], ty: t[1] };
}

export function wrap(a: number): number {
  return Math.atan2(Math.sin(a), Math.cos(a));
}

export function invert(p: FloorPose): FloorPose {
  const t = rot(-p.theta, [p.tx, p.ty]);
  return { theta: -p.theta, tx: -t[0], ty: -t[1] };
}

/** FloorPose of a downward `grid ← camera` Pose3 (yaw about the vertical). */
export function floorPoseOf(p: Pose3): FloorPose {
  // R = Rz(theta) · diag(1, −1, −1): first column = (cos, sin, 0).
  return { theta: Math.atan2(p.R[3], p.R[0]), tx: p.t[0], ty: p.t[1] };
}

/** Pose3 `grid ← camera` of a camera looking straight down from `heightM` with floor pose `p`. */
export function pose3Of(p: FloorPose, heightM: number): Pose3 {
  const c = Math.cos(p.theta),
    s = Math.sin(p.theta);
  const Rz = [c, -s, 0, s, c, 0, 0, 0, 1];
  const R = new Array<number>(9);
  for (let i = 0; i < 3; i++)
    for (let j = 0; j < 3; j++) {
      let v = 0;
      for (let k = 0; k < 3; k++) v += Rz[i * 3 + k] * DOWNWARD_R[k * 3 + j];
      R[i * 3 + j] = v;
    }
  return { R, t: [p.tx, p.ty, heightM] };
}

/** Floor point of a detection in the camera's floor frame (origin below the camera, x = image u, y = −image v): the bearing of positionCam (or of the pixel, with a model) cut with the floor `heightM` below. */
export function floorPointOfDetection(
  t: Detections['targets'][number],
  heightM: number,
  model?: CameraModel,
): { q: Vec2; varM2: number } | null {
  let dir: [number, number, number] | null = null;
  if (t.positionCam && t.positionCam[2] > 0) dir = [t.positionCam[0], t.positionCam[1], t.positionCam[2]];
  else if (model) {
    const [x, y] = undistortPixel(model, t.u, t.v);
    dir = [x, y, 1];
  }
  if (!dir) return null;
  const k = heightM / dir[2];
  const q: Vec2 = [dir[0] * k, -dir[1] * k];
  // Bearing error only (the range is replaced by the known height): lateral std scaled to the floor.
  let varM2 = 1e-6;
  if (t.stdM && t.positionCam) {
    const d = Math.hypot(dir[0], dir[1], dir[2]);
    const lat = Math.min(t.stdM[0], t.stdM[1]);
    const s = lat * (heightM / dir[2]) * (d / dir[2]);
    varM2 = Math.max(s * s, 1e-10);
  }
  return { q, varM2 };
}
