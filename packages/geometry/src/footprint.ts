// A camera's field of view on the floor: image border rays through its model and world pose, cut with z = 0.
import { undistortPixel } from './camera.ts';
import { transformDirection, type Pose3 } from './frames.ts';
import type { CameraModel, Vec3 } from './types.ts';

/** Furthest a ray that barely reaches the floor is drawn, metres from the camera. */
const MAX_RANGE_M = 30;

/**
 * Floor polygon (world x, y, metres) seen by the camera: `perEdge` samples along each image edge (the frame spans
 * [−0.5, w − 0.5] × [−0.5, h − 0.5]), so distortion bends the outline. Rays above the horizon are cut at MAX_RANGE_M.
 * The first four points of the result with perEdge = 1 are the image corners top-left, top-right, bottom-right, bottom-left.
 */
export function floorFootprint(cam: CameraModel, worldFromCamera: Pose3, perEdge = 1): [number, number][] {
  const w = cam.width - 0.5,
    h = cam.height - 0.5;
  const corners: [number, number][] = [
    [-0.5, -0.5],
    [w, -0.5],
    [w, h],
    [-0.5, h],
  ];
  const out: [number, number][] = [];
  const t = worldFromCamera.t;
  for (let k = 0; k < 4; k++) {
    const [u0, v0] = corners[k],
      [u1, v1] = corners[(k + 1) % 4];
    for (let i = 0; i < perEdge; i++) {
      const s = i / perEdge;
      const [x, y] = undistortPixel(cam, u0 + (u1 - u0) * s, v0 + (v1 - v0) * s);
      const d: Vec3 = transformDirection(worldFromCamera, [x, y, 1]);
      let lambda = d[2] < -1e-9 ? -t[2] / d[2] : Infinity;
      const len = Math.hypot(d[0], d[1], d[2]);
      if (!(lambda * len <= MAX_RANGE_M)) lambda = MAX_RANGE_M / len;
      out.push([t[0] + lambda * d[0], t[1] + lambda * d[1]]);
    }
  }
  return out;
}
