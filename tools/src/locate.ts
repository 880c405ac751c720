// Turns the detector's ellipses into true-centre pixels and camera-frame positions, and maps markers onto a measured floor rectangle.
import {
  ellipseToPose,
  planeFromFourMarkers,
  undistortPixelToPixel,
  type CameraModel,
  type Vec2,
  type Vec3,
} from '@roundel/geometry';
import type { Target } from '@roundel/detector';

export interface Located {
  /** Distorted-pixel projection of the true circle centre. */
  u: number;
  v: number;
  /** Camera frame, metres: x right, y down, z forward. */
  position: Vec3;
  normal: Vec3;
  stdM: Vec3;
  target: Target;
}

/** Runs ellipse → pose for every detected target. */
export function locateTargets(cam: CameraModel, targets: readonly Target[], outerDiameterM: number, innerDiameterM: number): Located[] {
  return targets.map((t) => {
    const pose = ellipseToPose(cam, t.outer, outerDiameterM, { inner: t.inner, innerDiameterM });
    return { u: pose.centrePx[0], v: pose.centrePx[1], position: pose.position, normal: pose.normal, stdM: pose.stdM, target: t };
  });
}

/**
 * Floor coordinates of every marker from the four outermost ones spanning a W × H rectangle (geometry's
 * planeFromFourMarkers: −u+v is (0,0), +u+v is (W,0), −u−v is (0,H), +u−v is (W,H)), fitted on undistorted pixels.
 * Returns a reason string when the image does not have four distinct reference markers.
 */
export function floorCoordinates(cam: CameraModel, located: readonly Located[], widthM: number, heightM: number): Vec2[] | string {
  if (located.length < 4) return `--plane needs at least 4 markers in the image, found ${located.length}`;
  const pts = located.map((l) => undistortPixelToPixel(cam, l.u, l.v));
  let plane;
  try {
    plane = planeFromFourMarkers(pts, widthM, heightM);
  } catch {
    return '--plane: the four outermost markers are not distinct (markers must span a quadrilateral)';
  }
  return pts.map(plane.toFloor);
}
