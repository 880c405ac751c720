// The camera, vector and ellipse types are geometry's (one definition); the scene imports types only from it, so
// its projection and undistortion stay an independent implementation that checks geometry's.
import type { CameraModel, Ellipse, Vec2, Vec3 } from '@roundel/geometry';
export type { CameraModel, Ellipse, Vec2, Vec3 };

export type PlanarKind = 'roundel' | 'ring' | 'disc' | 'holedSquare' | 'strokes' | 'circleGrid' | 'occluder' | 'paper' | 'checker';

/**
 * A planar object posed in the CAMERA frame. `R` is 3x3 row-major; its columns are the plane's x axis,
 * y axis and normal. With R = identity the plane faces the camera, plane x = image right, plane y = image down.
 */
/**
 * Identity code of a roundel: n bits, Manchester coded as 2n segments in a band inside the black ring; the band's
 * white segments are paper. Segment k covers plane angles [k, k+1)·2π/2n from the plane's x axis (toward +y),
 * rotated by `phaseRad`; bit k (LSB first) → segments 2k, 2k+1 = (black, white) for 1, (white, black) for 0.
 */
export interface RoundelCode {
  /** Bit count n, 3..16. */
  bits: number;
  /** Code value, 0..2^n − 1, any rotation (truth yaw refers to its canonical = minimal rotation). */
  value: number;
  /** Echoed as truth `id` (the scene does not number codes). */
  id?: number;
  /** Rotation of the code in the plane, rad (default 0). */
  phaseRad?: number;
  /** Band radii, m (default: [0.44, 0.56] of the ring width from the inner edge). */
  bandInnerM?: number;
  bandOuterM?: number;
}

export interface ScenePlanar {
  kind: PlanarKind;
  /** Centre of the object in the camera frame, metres. */
  position: Vec3;
  /** 3x3 row-major rotation; columns = plane x axis, plane y axis, plane normal (camera frame). */
  R: number[];
  /** Grey level of black ink for this object (overrides the scene's `ink`). */
  ink?: number;
  /** Grey level of white paper for this object (overrides the scene's `paper`). */
  paper?: number;
  /** roundel / ring: outer diameter of the black annulus, m (roundel default 0.122). disc: diameter. */
  outerDiameterM?: number;
  /** roundel / ring: inner diameter of the black annulus (= white disc), m (roundel default 0.050). */
  innerDiameterM?: number;
  /** roundel: side of the white paper square (default 1.3 x outer); ring / disc / holedSquare / strokes: optional paper square or margin (0 = none, transparent around the ink). */
  paperM?: number;
  /** roundel: optional identity code in the ring (absent = plain roundel, rendering unchanged). */
  code?: RoundelCode;
  /**
   * roundel / ring: the print bent over a cylinder of this radius, m, whose axis is the object's y axis (a sheet stuck
   * on a robot's round top): the print's arc length s across the bend is seen at x = r·sin(s / r) in the object's
   * plane (its depth change is not drawn), so the outer circle is squeezed across the bend more than the inner one.
   * Absent = flat.
   */
  bendRadiusM?: number;
  /** holedSquare: side of the black square, m (default 0.1). */
  sideM?: number;
  /** holedSquare: 'round' (default) or 'square' white hole. */
  holeShape?: 'round' | 'square';
  /** holedSquare: hole diameter or side, m (default 0.5 x sideM). */
  holeSizeM?: number;
  /** strokes: characters from "OCDeo80|-/ " (default "OCDeo80"). */
  text?: string;
  /** strokes: letter height, m (default 0.04). */
  letterHeightM?: number;
  /** strokes: stroke width, m (default 0.15 x letterHeightM). */
  strokeWidthM?: number;
  /** circleGrid: rows and columns of the OpenCV asymmetric circles grid (default 4 x 11). */
  rows?: number;
  cols?: number;
  /** circleGrid: OpenCV spacing s (dot (i, j) at ((2j + i%2) s, i s)), m (default 0.02). */
  spacingM?: number;
  /** circleGrid: dot diameter, m (default 0.5 x spacingM); must be < 1.41 x spacingM. */
  dotDiameterM?: number;
  /** circleGrid: white margin around the outermost dots, m (default spacingM). */
  marginM?: number;
  /** occluder / paper / checker: rectangle size, m (default 0.1 x 0.1). */
  widthM?: number;
  heightM?: number;
  /** occluder: grey level (default 70). paper: grey level (default = paper). */
  grey?: number;
  /** checker: square side, m (default 0.02). */
  squareM?: number;
}

export interface TruthMarker {
  /** Index of this roundel in `objects`. */
  index: number;
  /** Distorted pixel projection of the TRUE 3D circle centre. */
  centrePx: Vec2;
  /** Circle centre in the camera frame, m. */
  position: Vec3;
  /** Unit plane normal pointing from the marker toward the camera (normal . position < 0). */
  normal: Vec3;
  outerDiameterM: number;
  innerDiameterM: number;
  distanceM: number;
  /** Whole outer circle inside the frame (pixel centres 0..W-1, 0..H-1) and not occluded. */
  visible: boolean;
  /** Whole outer circle inside the frame. */
  inFrame: boolean;
  /** Fraction of sampled ring/boundary points hidden by a nearer object (0 = unoccluded). */
  occludedFraction: number;
  /** sqrt(area / pi) of the distorted projected outer circle, px. */
  outerRadiusPx: number;
  /** Moment ellipse of the distorted projected outer / inner circle regions (centroid ≠ centrePx under perspective). */
  outerEllipsePx: Ellipse;
  innerEllipsePx: Ellipse;
  /** Coded roundels only: `code.id` (null when not given). */
  id?: number | null;
  /** Coded roundels only: canonical (minimal-rotation) code value. */
  codeValue?: number;
  /** Coded roundels only: camera-frame unit vector in the marker plane toward the canonical code's zero phase (start of its bit 0). */
  zeroPhaseDirCam?: Vec3;
  /**
   * Coded roundels only: yaw of that direction in the marker plane, rad, in the frame x' = camera x projected
   * onto the plane (normalized), y' = x' × normal (normal toward the camera); identity R and phase 0 → 0.
   */
  yawRad?: number;
  /** Coded roundels only: image direction (atan2(dv, du) from centrePx) of the zero phase at the band's mid radius, rad. */
  imageYawRad?: number;
  /** Coded roundels only: distorted pixel of the zero phase at the band's mid radius. */
  zeroPhasePx?: Vec2;
}

export interface TruthCircleGrid {
  index: number;
  rows: number;
  cols: number;
  spacingM: number;
  dotDiameterM: number;
  /** OpenCV object points ((2j + i%2) s, i s, 0) in row-major order (i = row, j = col). */
  objectPointsM: Vec3[];
  /** Distorted pixel projections of the dot centres, same order. */
  imagePointsPx: Vec2[];
  /** Dot centres in the camera frame, m, same order. */
  pointsCam: Vec3[];
  /** All dots inside the frame. */
  inFrame: boolean;
}

export interface RenderedFrame {
  width: number;
  height: number;
  /** Row-major grey image, stride = width. */
  luma: Uint8Array;
  /** One entry per 'roundel' object, in object order. */
  truth: TruthMarker[];
  /** One entry per 'circleGrid' object. */
  grids: TruthCircleGrid[];
}
