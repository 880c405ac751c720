// A camera's outline on the floor: its lens (calibration, else the default camera) and its world pose.
import { defaultCameraModel, floorFootprint, type CameraModel, type Pose3 } from '@roundel/geometry';
import type { CameraInfo } from '@roundel/protocol';

/** A camera's lens: its calibration, else a default pinhole at its resolution. */
export function modelOf(c: CameraInfo): CameraModel {
  const res = c.resolution ?? c.calibration ?? { width: 1280, height: 720 };
  return c.calibration ?? defaultCameraModel(res.width, res.height);
}

/** Floor outline (sampled along the edges when the lens distorts) and the four image-corner points of a camera at `pose`. */
export function outline(model: CameraModel, pose: Pose3): { footprint: [number, number][]; corners: [number, number][] } {
  const distorted = model.k1 !== 0 || model.k2 !== 0 || model.k3 !== 0 || model.p1 !== 0 || model.p2 !== 0;
  const footprint = floorFootprint(model, pose, distorted ? 12 : 1);
  return { footprint, corners: distorted ? floorFootprint(model, pose, 1) : footprint };
}
