import type { Vec3 } from './types.ts';

/** Row-major 3x3 product a·b. */
export function mat3Mul(a: number[], b: number[]): number[] {
  const r = new Array<number>(9);
  for (let i = 0; i < 3; i++)
    for (let j = 0; j < 3; j++) r[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
  return r;
}

/** Rotation by `angleRad` about a unit axis (Rodrigues), row-major. */
export function axisAngle(axis: Vec3, angleRad: number): number[] {
  const n = Math.hypot(axis[0], axis[1], axis[2]);
  if (!(n > 0)) throw new Error('axisAngle: axis must be non-zero');
  const x = axis[0] / n,
    y = axis[1] / n,
    z = axis[2] / n;
  const c = Math.cos(angleRad),
    s = Math.sin(angleRad),
    t = 1 - c;
  return [
    t * x * x + c,
    t * x * y - s * z,
    t * x * z + s * y,
    t * x * y + s * z,
    t * y * y + c,
    t * y * z - s * x,
    t * x * z - s * y,
    t * y * z + s * x,
    t * z * z + c,
  ];
}

/**
 * R for a plane facing the camera (R = identity at zero angles: plane x = image right, y = image down),
 * first spun by `spinRad` about its own normal, then tilted by `tiltRad` about the in-image axis at
 * `tiltAxisAngleRad` from +x toward +y.
 */
export function rotationFromTiltYaw(tiltRad: number, tiltAxisAngleRad = 0, spinRad = 0): number[] {
  const spin = axisAngle([0, 0, 1], spinRad);
  const tilt = axisAngle([Math.cos(tiltAxisAngleRad), Math.sin(tiltAxisAngleRad), 0], tiltRad);
  return mat3Mul(tilt, spin);
}

/** Minimal rotation taking +z to the unit direction of `dir`. */
export function alignZ(dir: Vec3): number[] {
  const n = Math.hypot(dir[0], dir[1], dir[2]);
  if (!(n > 0)) throw new Error('alignZ: direction must be non-zero');
  const d: Vec3 = [dir[0] / n, dir[1] / n, dir[2] / n];
  const axis: Vec3 = [-d[1], d[0], 0]; // z × d
  const s = Math.hypot(axis[0], axis[1]);
  if (s < 1e-12) return d[2] > 0 ? [1, 0, 0, 0, 1, 0, 0, 0, 1] : [1, 0, 0, 0, -1, 0, 0, 0, -1];
  return axisAngle(axis, Math.atan2(s, d[2]));
}

/**
 * R for a plane at `position` whose normal lies along the line of sight (it faces the camera squarely
 * wherever it is in the image), then tilted/spun as in rotationFromTiltYaw.
 */
export function facingCamera(position: Vec3, tiltRad = 0, tiltAxisAngleRad = 0, spinRad = 0): number[] {
  return mat3Mul(alignZ(position), rotationFromTiltYaw(tiltRad, tiltAxisAngleRad, spinRad));
}

/** R for a plane at `position` facing `target` (column 2 = unit(position - target), as with R = identity facing the camera), spun by `spinRad`. */
export function lookAt(position: Vec3, target: Vec3, spinRad = 0): number[] {
  const d: Vec3 = [position[0] - target[0], position[1] - target[1], position[2] - target[2]];
  return mat3Mul(alignZ(d), axisAngle([0, 0, 1], spinRad));
}

/** Column `k` of a row-major 3x3 matrix. */
export function column(R: number[], k: number): Vec3 {
  return [R[k], R[3 + k], R[6 + k]];
}
