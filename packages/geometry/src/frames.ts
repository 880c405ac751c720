// Rigid transforms between frames (camera, world) and Gaussian fusion of position estimates.
import type { Vec3 } from './types.ts';
import { add3, type Mat3, mul3, mulVec3, normalize3, transpose3 } from './linalg.ts';

/** Rigid transform: p_target = R·p_source + t; R row-major 3x3, t metres. Name poses by their frames, e.g. worldFromCamera. */
export interface Pose3 {
  R: Mat3;
  t: Vec3;
}

export function identityPose(): Pose3 {
  return { R: [1, 0, 0, 0, 1, 0, 0, 0, 1], t: [0, 0, 0] };
}

/** a∘b: applies b first, then a (aFromC = aFromB ∘ bFromC). */
export function composePose(a: Pose3, b: Pose3): Pose3 {
  return { R: mul3(a.R, b.R), t: add3(mulVec3(a.R, b.t), a.t) };
}

/** Inverse transform: bFromA from aFromB. */
export function invertPose(p: Pose3): Pose3 {
  const Rt = transpose3(p.R);
  const t = mulVec3(Rt, p.t);
  return { R: Rt, t: [-t[0], -t[1], -t[2]] };
}

export function transformPoint(p: Pose3, x: Vec3): Vec3 {
  return add3(mulVec3(p.R, x), p.t);
}

/** Rotates a direction (no translation). */
export function transformDirection(p: Pose3, v: Vec3): Vec3 {
  return mulVec3(p.R, v);
}

/** R = Rz(yaw)·Ry(pitch)·Rx(roll), radians (REP 103 fixed-axis roll, pitch, yaw). */
export function rotationFromYawPitchRoll(yaw: number, pitch: number, roll: number): Mat3 {
  const cy = Math.cos(yaw);
  const sy = Math.sin(yaw);
  const cp = Math.cos(pitch);
  const sp = Math.sin(pitch);
  const cr = Math.cos(roll);
  const sr = Math.sin(roll);
  return [
    cy * cp,
    cy * sp * sr - sy * cr,
    cy * sp * cr + sy * sr,
    sy * cp,
    sy * sp * sr + cy * cr,
    sy * sp * cr - cy * sr,
    -sp,
    cp * sr,
    cp * cr,
  ];
}

/** Yaw, pitch, roll (radians) of R = Rz(yaw)·Ry(pitch)·Rx(roll); pitch in [−π/2, π/2]. */
export function yawPitchRollFromRotation(R: Mat3): { yaw: number; pitch: number; roll: number } {
  const pitch = Math.asin(Math.max(-1, Math.min(1, -R[6])));
  if (Math.abs(R[6]) < 1 - 1e-12) return { yaw: Math.atan2(R[3], R[0]), pitch, roll: Math.atan2(R[7], R[8]) };
  return { yaw: Math.atan2(-R[1], R[4]), pitch, roll: 0 }; // gimbal lock: roll folded into yaw
}

/** Rotation by angleRad around axis (any length > 0), right-hand rule (Rodrigues). */
export function rotationFromAxisAngle(axis: Vec3, angleRad: number): Mat3 {
  const [x, y, z] = normalize3(axis);
  const c = Math.cos(angleRad);
  const s = Math.sin(angleRad);
  const C = 1 - c;
  return [
    c + x * x * C,
    x * y * C - z * s,
    x * z * C + y * s,
    y * x * C + z * s,
    c + y * y * C,
    y * z * C - x * s,
    z * x * C - y * s,
    z * y * C + x * s,
    c + z * z * C,
  ];
}

/** Rotation angle (radians, [0, π]) between two rotation matrices. */
export function rotationAngleBetween(A: Mat3, B: Mat3): number {
  const M = mul3(transpose3(A), B);
  return Math.acos(Math.max(-1, Math.min(1, (M[0] + M[4] + M[8] - 1) / 2)));
}

/** Diagonal of R·diag(v)·Rᵀ: per-axis variance of a diagonal Gaussian rotated by R (exact for axis-aligned R). */
export function rotateVariance(R: Mat3, v: Vec3): Vec3 {
  return [
    R[0] * R[0] * v[0] + R[1] * R[1] * v[1] + R[2] * R[2] * v[2],
    R[3] * R[3] * v[0] + R[4] * R[4] * v[1] + R[5] * R[5] * v[2],
    R[6] * R[6] * v[0] + R[7] * R[7] * v[1] + R[8] * R[8] * v[2],
  ];
}

/** Per-axis inverse-variance fusion of independent estimates: mean = Σ(x/σ²)/Σ(1/σ²), variance = 1/Σ(1/σ²). */
export function fuseGaussian(means: Vec3[], variances: Vec3[]): { mean: Vec3; variance: Vec3 } {
  if (!Array.isArray(means) || !Array.isArray(variances) || means.length !== variances.length) {
    throw new Error('fuseGaussian: means and variances must be arrays of the same length');
  }
  if (means.length === 0) throw new Error('fuseGaussian: need at least one estimate');
  const mean: Vec3 = [0, 0, 0];
  const variance: Vec3 = [0, 0, 0];
  for (let k = 0; k < 3; k++) {
    let wSum = 0;
    let acc = 0;
    for (let i = 0; i < means.length; i++) {
      const v = variances[i][k];
      if (!(v > 0) || !Number.isFinite(v)) throw new Error(`fuseGaussian: variances[${i}][${k}] must be a finite number > 0 (got ${v})`);
      if (!Number.isFinite(means[i][k])) throw new Error(`fuseGaussian: means[${i}][${k}] must be finite (got ${means[i][k]})`);
      wSum += 1 / v;
      acc += means[i][k] / v;
    }
    mean[k] = acc / wSum;
    variance[k] = 1 / wSum;
  }
  return { mean, variance };
}
