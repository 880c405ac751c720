/** Point or vector in 2D: image pixels, normalized image coordinates or floor metres, depending on the function. */
export type Vec2 = [number, number];
/** Point or vector in 3D, metres unless stated otherwise. */
export type Vec3 = [number, number, number];

/**
 * OpenCV pinhole camera with 5-coefficient distortion (k1, k2, p1, p2, k3).
 * Pixels: origin top-left, u right, v down; the centre of pixel column i is at u = i.
 */
export interface CameraModel {
  width: number;
  height: number;
  fx: number;
  fy: number;
  cx: number;
  cy: number;
  k1: number;
  k2: number;
  p1: number;
  p2: number;
  k3: number;
}

/** Ellipse in pixels: centre (cx, cy), semi-axes a >= b > 0, angle of the a axis in radians from +u toward +v, in (-pi/2, pi/2]. */
export interface Ellipse {
  cx: number;
  cy: number;
  a: number;
  b: number;
  angle: number;
}
