// Turns the detector's ellipses into true-centre pixels and camera-frame positions, and maps markers onto a measured floor rectangle.
import {
  ellipseToPose,
  planeFromFourMarkers,
  projectPoint,
  undistortPixel,
  undistortPixelToPixel,
  type CameraModel,
  type Vec2,
  type Vec3,
} from '@roundel/geometry';
import { resolvePoseByCode, type Target } from '@roundel/detector';

export interface Located {
  /** Distorted-pixel projection of the true circle centre. */
  u: number;
  v: number;
  /** Camera frame, metres: x right, y down, z forward. */
  position: Vec3;
  normal: Vec3;
  stdM: Vec3;
  /** Coded targets: yaw of the code's zero phase in the marker plane, rad (see packages/detector/README-ids.md). */
  yawRad?: number;
  target: Target;
}

/**
 * Runs ellipse → pose for every detected target. A target whose ID code was read also lets the code's geometry
 * weigh in on the two-fold pose ambiguity (the detector's resolvePoseByCode) and gets its yaw in the marker plane.
 */
export function locateTargets(cam: CameraModel, targets: readonly Target[], outerDiameterM: number, innerDiameterM: number): Located[] {
  const codeCamera = { project: (p: Vec3) => projectPoint(cam, p), unproject: (u: number, v: number) => undistortPixel(cam, u, v) };
  return targets.map((t) => {
    const pose = ellipseToPose(cam, t.outer, outerDiameterM, { inner: t.inner, innerDiameterM });
    const out: Located = {
      u: pose.centrePx[0],
      v: pose.centrePx[1],
      position: pose.position,
      normal: pose.normal,
      stdM: pose.stdM,
      target: t,
    };
    if (typeof t.id === 'number') {
      const r = resolvePoseByCode(t, pose, pose.alternative, codeCamera, { discriminationPx: pose.discriminationPx });
      out.u = r.weight * pose.centrePx[0] + (1 - r.weight) * pose.alternative.centrePx[0];
      out.v = r.weight * pose.centrePx[1] + (1 - r.weight) * pose.alternative.centrePx[1];
      out.position = r.position;
      out.normal = r.normal;
      if (r.yawRad !== null && Number.isFinite(r.yawRad)) out.yawRad = r.yawRad;
    }
    return out;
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
