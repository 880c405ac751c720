// Turns the detector's ellipses into true-centre pixels and camera-frame positions, and maps markers onto a measured floor rectangle.
import {
  applyHomography,
  ellipseToPose,
  homographyDLT,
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
 * Floor coordinates of every marker from the four outermost ones spanning a W × H rectangle: the marker maximising
 * −u+v is (0,0), +u+v is (W,0), −u−v is (0,H) and +u−v is (W,H). The homography is fitted on undistorted pixels.
 * Returns a reason string when the image does not have four distinct reference markers.
 */
export function floorCoordinates(cam: CameraModel, located: readonly Located[], widthM: number, heightM: number): Vec2[] | string {
  if (located.length < 4) return `--plane needs at least 4 markers in the image, found ${located.length}`;
  const pts = located.map((l) => undistortPixelToPixel(cam, l.u, l.v));
  const pick = (su: number, sv: number) => {
    let best = 0;
    for (let i = 1; i < pts.length; i++) if (su * pts[i][0] + sv * pts[i][1] > su * pts[best][0] + sv * pts[best][1]) best = i;
    return best;
  };
  const refs = [pick(-1, 1), pick(1, 1), pick(-1, -1), pick(1, -1)];
  if (new Set(refs).size < 4) return '--plane: the four outermost markers are not distinct (markers must span a quadrilateral)';
  const floor: Vec2[] = [
    [0, 0],
    [widthM, 0],
    [0, heightM],
    [widthM, heightM],
  ];
  const H = homographyDLT(
    refs.map((i) => pts[i]),
    floor,
  );
  return pts.map((p) => applyHomography(H, p));
}
